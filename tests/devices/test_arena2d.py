import json
import textwrap
import zlib

import numpy as np
import pytest

from neurosim.devices.arena2d import Arena2D
from neurosim.engine import Engine
from neurosim.errors import NetworkError
from neurosim.network import load_network
from neurosim.route import Route

WORLD = """\
type: arena2d
size: [400, 400]
landmarks: [[200, 100], [100, 200], [0, 0], [117.32050807568878, 110]]
route:
  closed: true
  points: [[100, 100], [300, 100], [300, 300], [100, 300]]
start: [100, 100, 30]
robot: {speed: 2.0, max_turn: 15.0}
perception: {azimuth_noise: 0.0, max_range: null, fov: 360.0}
"""


def make(tmp_path, text=WORLD, **replace):
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new)
    (tmp_path / "w.yaml").write_text(text)
    return Arena2D("world", Arena2D.Params(file="w.yaml"), str(tmp_path))


def test_azimuths_by_hand(tmp_path):
    # robot at (100, 100): (200,100) is due +x -> 0; (100,200) -> 90; (0,0) -> atan2(-100,-100) = 225;
    # (100 + 10 sqrt3, 110) -> atan(10 / 10 sqrt3) = 30
    dev = make(tmp_path)
    obs = dev.sense()
    assert obs["azimuth"].shape == (1, 4) and obs["visible"].shape == (1, 4)
    assert obs["azimuth"][0] == pytest.approx([0, 90, 225, 30])
    assert obs["visible"][0].tolist() == [1, 1, 1, 1]
    assert obs["heading"] == pytest.approx([30])
    assert dev.pose() == pytest.approx(np.array([[100, 100, 30]]))
    assert dev.summary() == {"size": [400, 400], "landmarks": dev.landmarks.tolist(),
                             "route_points": [[100, 100], [300, 100], [300, 300], [100, 300]], "closed": True}


def test_fov_and_range(tmp_path):
    # heading 30, fov 90: visible if the azimuth is within 30 +- 45: 0 (rel -30) and 30 (rel 0) yes,
    # 90 (rel 60) and 225 (rel -165) no. Range 100.5: distances 100, 100, 141.4, 20 -> the third is out.
    dev = make(tmp_path, **{"fov: 360.0": "fov: 90", "max_range: null": "max_range: 100.5"})
    assert dev.sense()["visible"][0].tolist() == [1, 0, 0, 1]
    dev = make(tmp_path, **{"max_range: null": "max_range: 100.5"})
    assert dev.sense()["visible"][0].tolist() == [1, 1, 0, 1]


def test_turn_limited_then_move(tmp_path):
    dev = make(tmp_path)
    # from heading 0 towards 90: turn by max_turn 15, then 2 forward: (2 cos 15, 2 sin 15) = (1.93185, 0.51764)
    # towards 350: the short way is -10 -> heading 350, (2 cos 10, -2 sin 10) = (1.96962, -0.34730)
    # towards 190: -170 the short way -> turn -15, heading 345
    dev.reset(0, 3, poses=np.zeros((3, 3)))
    dev.act({"heading": np.array([90.0, 350.0, 190.0])})
    dev.advance(1.0)
    assert dev.pose() == pytest.approx(np.array([[1.93185, 0.51764, 15], [1.96962, -0.34730, 350],
                                                 [2 * np.cos(np.radians(15)), -2 * np.sin(np.radians(15)), 345]]),
                                       abs=1e-5)
    # the command is held: the second tick reaches 30 (robot 0)
    dev.advance(1.0)
    assert dev.pose()[0, 2] == pytest.approx(30)
    # across north: from 355 towards 10 is +15 -> 10; dt = 0.5 halves the turn and the step
    dev.reset(0, 2, poses=np.array([[0, 0, 355], [0, 0, 0]]))
    dev.act({"heading": np.array([10.0, 90.0])})
    dev.advance(0.5)
    assert dev.pose()[:, 2] == pytest.approx([2.5, 7.5])
    assert dev.pose()[1, :2] == pytest.approx([np.cos(np.radians(7.5)), np.sin(np.radians(7.5))])


def test_no_command_goes_straight_and_leaves_the_arena(tmp_path):
    dev = make(tmp_path)
    dev.reset(0, 2, poses=np.array([[399, 200, 0], [200, 200, 90]]))
    assert dev.inside().tolist() == [True, True]
    dev.advance(1.0)
    assert dev.pose() == pytest.approx(np.array([[401, 200, 0], [200, 202, 90]]))
    assert dev.inside().tolist() == [False, True]
    dev.act({"heading": np.array([np.nan, 90.0])})     # NaN: keep going straight
    dev.advance(1.0)
    assert dev.pose()[0] == pytest.approx([403, 200, 0])


def test_laps_closed_route(tmp_path):
    # square 200 x 200 from (100,100), 800 long; heading 0, 90, 180, 270 for 100 ticks each at 2 per tick
    # (max_turn 90 so each corner is turned in one tick) drives exactly along it.
    dev = make(tmp_path, **{"max_turn: 15.0": "max_turn: 90", "start: [100, 100, 30]": "start: [100, 100, 0]"})
    laps = []
    for k in range(5):
        dev.act({"heading": np.array([90.0 * (k % 4)])})
        for _ in range(100):
            dev.advance(1.0)
        laps.append(dev.laps()[0])
    # 0.25 per side; the fifth side crosses the closing point at (100, 100)
    assert laps == pytest.approx([0.25, 0.5, 0.75, 1.0, 1.25])
    assert dev.pose()[0] == pytest.approx([300, 100, 0])
    # backwards (up the last side, x = 100, across the closing point) is negative progress
    dev.reset(0, 1)
    dev.act({"heading": np.array([90.0])})
    for _ in range(50):
        dev.advance(1.0)
    assert dev.laps() == pytest.approx([-100 / 800], abs=1e-9)
    assert isinstance(dev.route(), Route) and dev.route() is dev.route()


def test_laps_open_route(tmp_path):
    # open route (0,0) -> (100,0) -> (100,100), 200 long; 50 ticks at 0 deg, 50 at 90: its end -> 1.0;
    # going on past the end, the projection stays at the end.
    dev = make(tmp_path, **{"closed: true": "closed: false",
                            "[[100, 100], [300, 100], [300, 300], [100, 300]]": "[[0, 0], [100, 0], [100, 100]]",
                            "start: [100, 100, 30]": "start: [0, 0, 0]", "max_turn: 15.0": "max_turn: 90"})
    for _ in range(50):
        dev.advance(1.0)
    assert dev.laps() == pytest.approx([0.5])
    dev.act({"heading": np.array([90.0])})
    for _ in range(60):
        dev.advance(1.0)
    assert dev.laps() == pytest.approx([1.0])


def test_batch_of_three(tmp_path):
    dev = make(tmp_path)
    poses = np.array([[100, 100, 30], [200, 200, 0], [0, 100, 270]])
    dev.reset(1, 3, poses=poses)
    obs = dev.sense()
    assert obs["azimuth"].shape == (3, 4)
    # robot 1 at (200,200): (200,100) -> 270, (100,200) -> 180, (0,0) -> 225, (117.32, 110) -> atan2(-90, -82.68)
    # robot 2 at (0,100): (200,100) -> 0, (100,200) -> 45, (0,0) -> 270, (117.32, 110) -> atan2(10, 117.32)
    az1 = 180 + np.degrees(np.arctan2(90, 200 - 117.32050807568878))
    az2 = np.degrees(np.arctan2(10, 117.32050807568878))
    assert obs["azimuth"] == pytest.approx(np.array([[0, 90, 225, 30], [270, 180, 225, az1], [0, 45, 270, az2]]))
    assert obs["heading"] == pytest.approx([30, 0, 270])
    dev.act({"heading": np.array([30.0, 10.0, 270.0])})
    dev.advance(1.0)
    c30, s30 = np.cos(np.radians(30)), np.sin(np.radians(30))
    c10, s10 = np.cos(np.radians(10)), np.sin(np.radians(10))
    assert dev.pose() == pytest.approx(np.array([[100 + 2 * c30, 100 + 2 * s30, 30], [200 + 2 * c10, 200 + 2 * s10, 10],
                                                 [0, 98, 270]]))
    assert dev.laps().shape == (3,)


def test_noise_is_seeded(tmp_path):
    dev = make(tmp_path, **{"azimuth_noise: 0.0": "azimuth_noise: 2.0"})
    dev.reset(7, 2000)
    a = dev.sense()["azimuth"]
    dev.reset(7, 2000)
    assert np.array_equal(dev.sense()["azimuth"], a)
    dev.reset(8, 2000)
    assert not np.array_equal(dev.sense()["azimuth"], a)
    err = (a - np.array([0, 90, 225, 30]) + 180) % 360 - 180
    assert abs(err.mean()) < 0.05 and err.std() == pytest.approx(2.0, rel=0.05)
    assert np.all((a >= 0) & (a < 360))


def test_given_starts_have_noise_of_their_own(tmp_path):
    # a start's noise does not depend on the other starts of the batch (the basin grid in chunks);
    # without given starts, the batch draws from the device's one stream, as before
    dev = make(tmp_path, **{"azimuth_noise: 0.0": "azimuth_noise: 2.0"})
    poses = np.array([[100.0, 100, 30], [120, 100, 0], [100, 100, 90]])   # the 1st and 3rd see the same
    dev.reset(7, 3, poses)
    together = [dev.sense()["azimuth"] for _ in range(3)]
    dev.reset(7, 1, poses[1:2])
    alone = [dev.sense()["azimuth"] for _ in range(3)]
    for a, b in zip(together, alone):
        assert np.array_equal(a[1:2], b)
    assert not np.array_equal(together[0][0], together[0][2])      # same place, streams of their own
    dev.reset(7, 1)
    rng = np.random.default_rng(np.random.SeedSequence([7, zlib.crc32(b"world")]))
    clean = np.array([0, 90, 225, 30])
    assert np.allclose(dev.sense()["azimuth"], (clean + rng.normal(0.0, 2.0, (1, 4))) % 360.0)


def test_loop_written_back_to_its_first_point(tmp_path):
    dev = make(tmp_path, **{"[300, 300], [100, 300]]": "[300, 300], [100, 300], [100, 100]]"})
    assert dev.route().length == pytest.approx(800)


@pytest.mark.parametrize("old, new, line, key, words", [
    ("start:", "strat:", 7, "strat", "did you mean 'start'"),
    ("speed: 2.0", "sped: 2.0", 8, "robot.sped", "did you mean 'speed'"),
    ("max_turn: 15.0", "max_turn: fast", 8, "robot.max_turn", "valid number"),
    ("[300, 100]", "[300, abc]", 6, "route.points.1.1", "valid number"),
    ("fov: 360.0", "fov: 400", 9, "perception.fov", "less than or equal to 360"),
    ("max_turn: 15.0", "max_turn: 0", 8, "robot.max_turn", "greater than 0"),
    ("size: [400, 400]", "size: [400, -1]", 2, "size.1", "greater than 0"),
    ("[[100, 100], [300, 100], [300, 300], [100, 300]]", "[[100, 100]]", 6, "route.points", "at least 2"),
    ("  points: [[100, 100], [300, 100], [300, 300], [100, 300]]\n", "", 4, "route.points", "required"),
    ("[[100, 100], [300, 100], [300, 300], [100, 300]]", "[[100, 100], [100, 100]]", 6, "route.points.1", "equal"),
    # the repeated point named, not the whole list (a loop written back to its first point twice)
    ("[[100, 100], [300, 100], [300, 300], [100, 300]]", "[[100, 100], [300, 100], [300, 100], [300, 300]]", 6,
     "route.points.2", "route.points.2 [300, 100] repeats the point before it"),
    ("[[100, 100], [300, 100], [300, 300], [100, 300]]", "[[100, 100], [300, 100], [100, 100], [100, 100]]", 6,
     "route.points.3", "route.points.3 [100, 100] repeats the point before it"),
    # numbers a world cannot hold (NaN azimuths, laps of NaN, a robot across the arena in a tick)
    ("speed: 2.0", "speed: 1.0e+300", 8, "robot.speed", "less than or equal to 1000000"),
    ("speed: 2.0", "speed: 1.0e+6", 8, "robot.speed", "would cross the arena (400 wide) in a tick"),
    ("size: [400, 400]", "size: [1.0e+308, 400]", 2, "size.0", "less than or equal to 1000000"),
    ("[200, 100], [100, 200]", "[1.0e+308, 100], [100, 200]", 3, "landmarks.0.0", "less than or equal to 1000000"),
    ("azimuth_noise: 0.0", "azimuth_noise: 1.0e+308", 9, "perception.azimuth_noise", "less than or equal to 180"),
    ("[[100, 100], [300, 100], [300, 300], [100, 300]]", "[[0, 0], [1.0e+308, 0], [-1.0e+308, 0]]", 6,
     "route.points.1.0", "less than or equal to 1000000"),
    # what pybullet worlds check against the room: the route and the start in the arena
    ("[300, 300], [100, 300]]", "[3000, 300], [100, 300]]", 6, "route.points.2",
     "route.points.2 [3000, 300] is outside the arena [0, 400] x [0, 400]"),
    ("start: [100, 100, 30]", "start: [-1.0e+6, 1.0e+6, 30]", 7, "start", "start [-1e+06, 1e+06] is outside the arena"),
    ("start: [100, 100, 30]", "start: [100, 100, 1.0e+300]", 7, "start.2", "less than or equal to 360"),
])
def test_world_file_errors(tmp_path, old, new, line, key, words):
    with pytest.raises(NetworkError) as err:
        make(tmp_path, **{old: new})
    e = err.value
    assert e.loc.file.endswith("w.yaml") and e.loc.line == line, str(e)
    assert e.key == key and words in str(e), str(e)


def test_missing_landmarks(tmp_path):
    with pytest.raises(NetworkError) as err:
        make(tmp_path, WORLD.replace("landmarks: [[200, 100], [100, 200], [0, 0], [117.32050807568878, 110]]\n", ""))
    assert err.value.key == "landmarks" and "required" in str(err.value) and err.value.loc.line == 1


def test_start_defaults_to_the_route(tmp_path):
    dev = make(tmp_path, WORLD.replace("start: [100, 100, 30]\n", "").replace("[[100, 100], [300, 100]", "[[100, 100], [100, 300]"))
    assert dev.pose() == pytest.approx(np.array([[100, 100, 90]]))


def test_through_a_network_file(tmp_path):
    (tmp_path / "worlds").mkdir()
    (tmp_path / "worlds" / "w.yaml").write_text(WORLD)
    net = tmp_path / "net.yaml"
    net.write_text(textwrap.dedent("""\
        devices:
          world: {type: arena2d, file: worlds/w.yaml}
        groups:
          c: {type: constant, value: 1.0}
    """))
    eng = Engine(load_network(net), batch=2, learning=False)
    dev = eng.devices["world"]
    assert isinstance(dev, Arena2D)
    eng.run(10)     # no command: straight on at heading 30, 2 per tick
    x = 100 + 20 * np.cos(np.radians(30))
    assert dev.pose() == pytest.approx(np.array([[x, 110, 30]] * 2))
    net.write_text(net.read_text().replace("file:", "fiel:"))
    with pytest.raises(NetworkError) as err:
        load_network(net)
    assert err.value.key == "fiel" and err.value.loc.line == 2 and "did you mean 'file'" in str(err.value)


def test_default_worlds_load_and_start_on_their_route():
    # (how fast the arena steps is measured in benchmarks/, not here: a timed test fails on a busy machine)
    from pathlib import Path
    worlds = Path(__file__).resolve().parents[2] / "robots" / "worlds"
    for name in ("arena_loop.yaml", "arena_square.yaml", "arena_open.yaml"):
        dev = Arena2D("w", Arena2D.Params(file=name), str(worlds))
        s = dev.route().project(dev.pose()[:, :2])[0]
        assert s == pytest.approx([0.0]) and np.all(dev.inside())       # starts on its route
    dev = Arena2D("w", Arena2D.Params(file="arena_loop.yaml"), str(worlds))
    for _ in range(2000):
        dev.invalidate()
        dev.observe()
        dev.act({"heading": np.array([45.0])})
        dev.advance(1.0)
    assert np.isfinite(dev.pose()).all()


def test_egocentric_azimuths_by_hand(tmp_path):
    # at (100, 100) heading 30 the absolute azimuths are 0, 90, 225, 30 (test_azimuths_by_hand);
    # relative to the heading, in [-180, 180) with left positive: -30, 60, 195 - 360 = -165, 0
    dev = make(tmp_path)
    assert dev.sense()["azimuth_ego"][0] == pytest.approx([-30, 60, -165, 0])
    dev.reset(0, 2, poses=np.array([[100, 100, 30], [100, 100, 270]]))
    # heading 270: 0 - 270 = -270 -> 90; 90 - 270 = -180 (the [-180, 180) end); 225 - 270 = -45
    assert dev.sense()["azimuth_ego"][1, :3] == pytest.approx([90, -180, -45])


def test_twist_command(tmp_path):
    # turn rate 5 deg/tick at 3 px/tick: heading 5 then (3 cos 5, 3 sin 5); a rate of 20 is bounded
    # by max_turn 15; linear alone turns by 0; angular alone moves at robot.speed 2
    dev = make(tmp_path)
    dev.reset(0, 3, poses=np.zeros((3, 3)))
    dev.act({"angular": np.array([5.0, 20.0, 0.0]), "linear": np.array([3.0, 1.0, 2.0])})
    dev.advance(1.0)
    c5, s5 = np.cos(np.radians(5)), np.sin(np.radians(5))
    c15, s15 = np.cos(np.radians(15)), np.sin(np.radians(15))
    assert dev.pose() == pytest.approx(np.array([[3 * c5, 3 * s5, 5], [c15, s15, 15], [2, 0, 0]]), abs=1e-9)
    dev.reset(0, 1, poses=np.zeros((1, 3)))
    dev.act({"angular": np.array([-10.0])})         # dt 0.5: -5 degrees, then 0.5 * 2 = 1 px
    dev.advance(0.5)
    assert dev.pose()[0] == pytest.approx([np.cos(np.radians(5)), -np.sin(np.radians(5)), 355])


def test_wheel_command(tmp_path):
    # axle 20 (the default): wheels [1, 3] -> forward (1 + 3) / 2 = 2, turn (3 - 1) / 20 = 0.1 rad
    # = 5.72958 deg; [-1, 1] turns on the spot; [0, 10] asks 0.5 rad = 28.6 deg, bounded to 15, at 5
    dev = make(tmp_path)
    dev.reset(0, 3, poses=np.zeros((3, 3)))
    dev.act({"wheels": np.array([[1.0, 3.0], [-1.0, 1.0], [0.0, 10.0]])})
    dev.advance(1.0)
    t = np.degrees(0.1)
    expected = [[2 * np.cos(np.radians(t)), 2 * np.sin(np.radians(t)), t], [0, 0, t],
                [5 * np.cos(np.radians(15)), 5 * np.sin(np.radians(15)), 15]]
    assert dev.pose() == pytest.approx(np.array(expected), abs=1e-9)
    dev.advance(1.0)                                  # held: robot 1 has turned 2 x 5.72958
    assert dev.pose()[1] == pytest.approx([0, 0, 2 * t])
    dev.act({"heading": np.array([0.0, 0.0, 0.0])})   # a heading command replaces the wheels
    dev.advance(1.0)
    assert dev.pose()[1, 2] == pytest.approx(0.0)


def test_given_starts_noise_is_drawn_in_blocks_as_tick_by_tick(tmp_path, monkeypatch):
    # the starts' noise is drawn K ticks at a time; tick k of a block is the draw normal(0, sd, L)
    # the start's generator would give at tick k, so blocks of 1 tick (the draw per tick, as
    # before) and of several ticks give the same azimuths, bit for bit, across block ends
    dev = make(tmp_path, **{"azimuth_noise: 0.0": "azimuth_noise: 2.0"})
    poses = np.array([[100.0, 100, 30], [120, 100, 0], [150, 220, 90]])

    def ticks(block_bytes):
        monkeypatch.setattr(Arena2D, "NOISE_BLOCK_BYTES", block_bytes)
        dev.reset(7, 3, poses)
        out = []
        for _ in range(7):
            out.append(dev.sense()["azimuth"])
            dev.act({"heading": np.array([10.0, 20.0, 30.0])})
            dev.advance(1.0)
        return np.array(out)

    per_tick = ticks(1)                        # K = 1: one draw of 4 values per start per tick
    assert dev._noise.shape == (3, 1, 4)
    blocks = ticks(8 * 4 * 3 * 3)              # K = 3 ticks: blocks end after ticks 3 and 6
    assert dev._noise.shape == (3, 3, 4)
    assert np.array_equal(per_tick, blocks)
    # and those are each start's own stream: start 1's first two draws, by hand from its seed
    rng = np.random.default_rng(np.random.SeedSequence([7, zlib.crc32(b"world"), zlib.crc32(poses[1].tobytes())]))
    noise = rng.normal(0.0, 2.0, (2, 4))
    clean = np.degrees(np.arctan2(np.array([100, 200, 0, 110]) - 100.0, np.array([200, 100, 0, 117.32050807568878]) - 120.0))
    np.testing.assert_allclose(blocks[0, 1], (clean + noise[0]) % 360.0)


def test_run_counts_the_ticks_outside_the_arena(tmp_path):
    from neurosim.run import Run
    # a 10 x 10 arena; no command: the robot goes straight on from (4, 5) at heading 0, 2 per tick,
    # and its pose is logged after each tick: x = 6, 8 (train), 10, 12, 14 (test). 10 is on the
    # border (inside): 2 ticks outside, both in the evaluated phase.
    (tmp_path / "w.yaml").write_text(WORLD.replace("[400, 400]", "[10, 10]")
                                     .replace("[[100, 100], [300, 100], [300, 300], [100, 300]]",
                                              "[[2, 2], [8, 2], [8, 8], [2, 8]]")
                                     .replace("start: [100, 100, 30]", "start: [4, 5, 0]"))
    net = tmp_path / "net.yaml"
    net.write_text(textwrap.dedent("""\
        devices:
          world: {type: arena2d, file: w.yaml}
        groups:
          c: {type: constant, value: 1.0}
        run:
          device: world
          phases:
            - {name: train, steps: 2}
            - {name: test, steps: 3, learning: false, evaluate: true}
    """))
    m = Run(load_network(net), out=tmp_path / "run", quiet=True).execute()
    assert [p["outside_ticks"] for p in m["phases"]] == [0, 2]
    assert (m["outside_ticks"], m["outside_ticks_eval"], m["left_arena"]) == (2, 2, 1.0)
    json_m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert json_m["left_arena"] == 1.0
