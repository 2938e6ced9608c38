"""The pybullet device: wheel kinematics, heading control, determinism, the panorama's geometry,
world-file errors, batches and resets."""
from __future__ import annotations

import sys
import textwrap

import numpy as np
import pytest

from neurosim.devices.pybullet_robot import PyBulletRobot
from neurosim.errors import NetworkError
from neurosim.wrap import wrap180

R, TRACK = 0.06, 0.26            # robots/koala.yaml: wheel radius, axle track (m)

# An outdoor test world: no walls, one thin tall cylinder 2 m to the left of the start (the robot
# at (10, 10) facing +x, the cylinder at (10, 12): relative azimuth +90 degrees). A small camera.
MARKER = "  - {shape: cylinder, position: [10.0, 12.0], size: [0.3, 0.3, 3.0], texture_seed: 2}\n"
MARKER_WORLD = """\
type: pybullet
room: {size: [20.0, 20.0], texture_seed: 1}
outdoor: true
objects:
%s
route: {closed: true, points: [[5.0, 5.0], [15.0, 5.0], [15.0, 15.0], [5.0, 15.0]]}
start: [10.0, 10.0, 0.0]
camera: {width: 360, height: 48, views: 6, every: 1}
""".replace("%s\n", "%s")


def make(tmp_path, text: str, name: str = "w.yaml") -> PyBulletRobot:
    (tmp_path / name).write_text(textwrap.dedent(text))
    return PyBulletRobot("robot", PyBulletRobot.Params(file=name), str(tmp_path))


@pytest.fixture
def small_room():
    """The shipped small room (world files are found in robots/worlds/ by name), a small camera."""
    dev = PyBulletRobot("robot", PyBulletRobot.Params(file="room_small.yaml"), ".")
    dev.world.camera.width, dev.world.camera.height = 360, 48
    from neurosim.devices.pybullet_robot.panorama import Panorama
    dev.camera = Panorama(360, 48, 6, 4.0)
    yield dev
    dev.close()


def run_ticks(dev, commands, n, dt=0.1):
    poses = []
    for _ in range(n):
        dev.act(commands)
        dev.advance(dt)
        poses.append(dev.pose())
    return np.array(poses)


# -- motion ---------------------------------------------------------------------------------------------
def test_wheels_straight_and_turn_in_place(small_room):
    dev = small_room
    dev.reset(0, 1, poses=np.array([[1.5, 1.2, 0.0]]))
    # both wheels at 0.4 / 0.06 = 6.667 rad/s -> 0.4 m/s straight ahead (+x). After a short
    # acceleration (< 0.2 s), 1 s (ticks 5 -> 15) moves 0.4 m, no turn, no sideways drift.
    p = run_ticks(dev, {"wheels": [[0.4 / R, 0.4 / R]]}, 15)
    assert p[14, 0, 0] - p[4, 0, 0] == pytest.approx(0.4, abs=0.01)
    assert abs(p[14, 0, 1] - 1.2) < 0.005 and abs(((p[14, 0, 2] + 180) % 360) - 180) < 0.5
    # turning on the spot at 60 deg/s: omega = 1.0472 rad/s, right wheel +omega*track/2/r =
    # +2.269 rad/s, left -2.269 rad/s; 1 s in steady state turns 60 degrees counter-clockwise.
    dev.reset(0, 1, poses=np.array([[1.5, 1.2, 0.0]]))
    w = np.radians(60) * TRACK / 2 / R
    p = run_ticks(dev, {"wheels": [[-w, w]]}, 15)
    assert (p[14, 0, 2] - p[4, 0, 2]) == pytest.approx(60.0, abs=1.5)
    # the axle middle stays put, but for a little wheel slip (the centre of mass, 4 cm behind the
    # axle, needs a centripetal force): under 3 cm in 1.5 s
    assert np.hypot(p[14, 0, 0] - 1.5, p[14, 0, 1] - 1.2) < 0.03
    np.testing.assert_allclose(dev.twist_to_wheels([0.4], [60.0]), [[0.4 / R - w, 0.4 / R + w]])


def test_heading_command_turns_at_max_turn_then_settles(small_room):
    dev = small_room
    dev.reset(0, 1, poses=np.array([[1.5, 1.2, 0.0]]))
    # error 90 deg, gain 3/s -> 270 deg/s saturates at max_turn = 60 deg/s; from tick 3 to 13
    # (1 s, the error still > 20 deg so still saturated) the heading grows by 60 deg.
    p = run_ticks(dev, {"heading": [90.0]}, 40)
    assert p[12, 0, 2] - p[2, 0, 2] == pytest.approx(60.0, abs=2.0)
    assert abs(p[39, 0, 2] - 90.0) < 1.0                                  # settled after 4 s
    # forward at speed 0.4 m/s meanwhile: the path length over the last second is 0.4 m
    assert np.hypot(*(p[39, 0, :2] - p[29, 0, :2])) == pytest.approx(0.4, abs=0.01)


def test_follows_the_route_and_counts_laps(small_room):
    dev = small_room
    dev.reset(0, 1)
    route = dev.route()
    for _ in range(320):                                   # 32 s at 0.4 m/s: 12.8 m > one lap (11.1 m)
        xy = dev.pose()[:, :2]
        target = route.point_at(route.project(xy)[1] + 0.6)
        d = target - xy
        dev.act({"heading": np.degrees(np.arctan2(d[:, 1], d[:, 0]))})
        dev.advance(0.1)
        assert route.distance(dev.pose()[:, :2])[0] < 0.3
    # progress is the projected arc length, unwrapped at the closing point: one lap plus the arc
    # length of the final projection (the start is the first route point, s = 0)
    s_end = route.project(dev.pose()[:, :2])[1][0]
    assert dev.laps()[0] == pytest.approx(1.0 + s_end / route.length, abs=1e-9) and dev.laps()[0] > 1.0


def test_same_seed_same_trajectory(small_room):
    headings = np.random.default_rng(5).uniform(0, 360, 25)
    other = PyBulletRobot("robot", PyBulletRobot.Params(file="room_small.yaml"), ".")
    try:
        runs = []
        for dev in (small_room, other, small_room):        # two devices, and a reset of the first
            dev.reset(7, 1)
            runs.append(np.array([run_ticks(dev, {"heading": [h]}, 1)[0] for h in headings]))
        assert np.array_equal(runs[0], runs[1]) and np.array_equal(runs[0], runs[2])
    finally:
        other.close()


# -- the panorama ---------------------------------------------------------------------------------------
def test_object_at_plus_90_degrees_is_at_three_quarters(tmp_path):
    dev = make(tmp_path, MARKER_WORLD % MARKER)
    empty = make(tmp_path, MARKER_WORLD.replace("objects:\n%s", ""), "empty.yaml")
    try:
        dev.reset(0, 1)
        empty.reset(0, 1)
        pano, ref = dev.sense()["panorama"][0], empty.sense()["panorama"][0]
        assert pano.shape == (48, 360) and pano.dtype == np.float32 and 0 <= pano.min() and pano.max() <= 1
        cols = np.flatnonzero(np.abs(pano - ref).max(axis=0) > 0.05)
        # column c looks at (c + 0.5) * 360 / W - 180 degrees; +90 -> c = 0.75 W - 0.5 = 269.5. The
        # cylinder (0.3 m wide at 2 m) spans 2 atan(0.075) = 8.6 degrees = 8.6 columns.
        assert 4 <= len(cols) <= 13
        assert cols.mean() == pytest.approx(269.5, abs=1.0)
    finally:
        dev.close()
        empty.close()


def test_turning_shifts_the_panorama(small_room):
    dev = small_room
    W = 360
    panos = {}
    for k in (0, 7, -12):                    # turn by k columns = k * 360 / W degrees
        dev.reset(0, 1, poses=np.array([[2.0, 2.0, 30.0 + k * 360.0 / W]]))
        panos[k] = dev.sense()["panorama"][0]
    base = panos[0] - panos[0].mean()
    for k in (7, -12):
        # turning left by d degrees moves everything d degrees to the right of the heading, i.e.
        # to lower columns: pano_k[:, c] = pano_0[:, c + k]. Circular cross-correlation peaks at -k.
        f = np.fft.ifft(np.fft.fft(panos[k] - panos[k].mean(), axis=1) * np.conj(np.fft.fft(base, axis=1)), axis=1)
        corr = f.real.sum(axis=0)
        shift = int(np.argmax(corr))
        assert (shift + W // 2) % W - W // 2 == -k
        assert np.abs(np.roll(panos[0], -k, axis=1) - panos[k]).mean() < 0.02


def stitch_straightforward(cam, views):
    """Panorama.stitch as first written: concatenate the RGB channels, grey, remap, scale."""
    import cv2
    strip = np.ascontiguousarray(np.concatenate([v[..., :3] for v in views], axis=1))
    grey = cv2.cvtColor(strip, cv2.COLOR_RGB2GRAY)
    out = cv2.remap(grey, cam.map_x, cam.map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return out.astype(np.float32) * np.float32(1.0 / 255.0)


def test_stitch_in_place_is_the_straightforward_stitch(small_room):
    """The buffered stitch (views converted straight into a kept strip, remap and scaling into kept
    buffers) gives bit for bit the panorama of the straightforward one, on rendered views of the
    small room at a few poses and on random views (every grey level, odd sizes), into ``out`` or not."""
    import math
    dev = small_room
    cam = dev.camera
    dev.reset(0, 1)
    pb, cid = dev.pb, dev.cid
    proj = pb.computeProjectionMatrixFOV(fov=cam.fov_v, aspect=cam.aspect, nearVal=0.05, farVal=30.0,
                                         physicsClientId=cid)
    for x, y, h in [(1.5, 1.2, 0.0), (2.0, 2.0, 123.0), (0.6, 2.4, -71.5)]:
        views = []
        for centre in cam.centres:
            a = math.radians(h + centre)
            view = pb.computeViewMatrix([x, y, 0.3], [x + math.cos(a), y + math.sin(a), 0.3], [0, 0, 1],
                                        physicsClientId=cid)
            img = pb.getCameraImage(cam.view_w, cam.view_h, view, proj, renderer=pb.ER_TINY_RENDERER,
                                    flags=pb.ER_NO_SEGMENTATION_MASK, shadow=0, physicsClientId=cid)
            views.append(np.reshape(np.asarray(img[2], np.uint8), (cam.view_h, cam.view_w, 4)))
        ref = stitch_straightforward(cam, views)
        assert ref.std() > 0.02                             # a real image, not a blank one
        out = np.full((cam.height, cam.width), np.nan, np.float32)
        assert cam.stitch(views, out=out) is out and np.array_equal(out, ref)
        assert np.array_equal(cam.stitch(views), ref)
    from neurosim.devices.pybullet_robot.panorama import Panorama
    odd = Panorama(101, 17, 5, 7.0)
    rng = np.random.default_rng(0)
    for channels in (4, 3):
        views = [rng.integers(0, 256, (odd.view_h, odd.view_w, channels), dtype=np.uint8) for _ in range(5)]
        assert np.array_equal(odd.stitch(views), stitch_straightforward(odd, views))
    with pytest.raises(ValueError, match="view 0"):
        odd.stitch([np.zeros((odd.view_h, odd.view_w + 1, 4), np.uint8)] * 5)


def test_render_workers_give_the_same_panoramas(small_room):
    """Views rendered by worker processes (render_pool) are the views rendered here: a batch of 3
    robots (18 views, shared 6 / 6 / 6 between this process and 2 workers) gives bit for bit the
    panoramas of the same batch rendered in this process alone; close() ends the workers."""
    from neurosim.devices.pybullet_robot import PyBulletRobot
    from neurosim.devices.pybullet_robot.panorama import Panorama
    par = PyBulletRobot("robot", PyBulletRobot.Params(file="room_small.yaml", render_workers=2), ".")
    par.camera = Panorama(360, 48, 6, 4.0)
    try:
        poses = np.array([[1.5, 1.2, 0.0], [2.0, 2.0, 123.0], [0.6, 2.4, -71.5]])
        for dev in (small_room, par):
            dev.reset(0, 3, poses=poses)
        alone, shared = small_room.sense()["panorama"], par.sense()["panorama"]
        assert len(par._pool) == 2 and shared.shape == (3, 48, 360)
        assert np.array_equal(alone, shared)
        assert not np.array_equal(shared[0], shared[1])          # three different views, not one copied
        procs = par._pool.procs
    finally:
        par.close()
    assert par._pool is None and all(p.poll() is not None for p in procs)


def test_compass_noise_is_seeded(tmp_path):
    dev = make(tmp_path, (MARKER_WORLD % "") + "robot: {compass_noise: 2.0}\n")
    try:
        headings = []
        for seed in (3, 3, 4):
            dev.reset(seed, 2)
            headings.append(np.array([dev.sense()["heading"] for _ in range(5)]))
        assert np.array_equal(headings[0], headings[1]) and not np.array_equal(headings[0], headings[2])
        err = (headings[0] + 180) % 360 - 180                   # the true heading is 0
        assert 0 < np.abs(err).max() < 10 and np.all((headings[0] >= 0) & (headings[0] < 360))
    finally:
        dev.close()


def _noisy_robot(tmp_path, noise: float) -> PyBulletRobot:
    """The MARKER world with robots/koala.yaml whose wheels slip by ``wheel_noise``."""
    from neurosim.devices.pybullet_robot.schema import ROBOTS_DIR
    koala = (ROBOTS_DIR / "koala.yaml").read_text()
    (tmp_path / "slippy.yaml").write_text(koala + f"wheel_noise: {noise}\n")
    return make(tmp_path, (MARKER_WORLD % "") + "robot: {file: slippy.yaml}\n")


def test_wheel_noise_scales_each_wheel_each_tick(tmp_path, monkeypatch):
    import zlib
    dev = _noisy_robot(tmp_path, 0.1)
    try:
        dev.reset(3, 2)
        sent = []
        real = dev.pb.setJointMotorControlArray
        monkeypatch.setattr(dev.pb, "setJointMotorControlArray",
                            lambda body, joints, mode, targetVelocities, **kw: (
                                sent.append(targetVelocities), real(body, joints, mode, targetVelocities=targetVelocities, **kw)))
        v = 0.4 / R
        for _ in range(3):
            dev.act({"wheels": [[v, v], [v, v]]})
            dev.advance(0.1)
        # per tick: act sends the last tick's factors, advance draws new ones (B, 2) and sends them;
        # the factors are 1 + N(0, 0.1) from the device's generator, seeded by (seed, crc32(name))
        rng = np.random.default_rng(np.random.SeedSequence([3, zlib.crc32(b"robot")]))
        slips = [1.0 + rng.normal(0.0, 0.1, (2, 2)) for _ in range(3)]
        got = np.array(sent).reshape(3, 2, 2, 2)[:, 1]          # tick, (act, advance), robot, wheel
        np.testing.assert_allclose(got, [v * s for s in slips], rtol=1e-12)
    finally:
        dev.close()


def test_wheel_noise_makes_a_straight_run_drift_and_is_seeded(tmp_path):
    dev = _noisy_robot(tmp_path, 0.2)
    try:
        ends = []
        for seed in (5, 5, 6):
            dev.reset(seed, 1)
            ends.append(run_ticks(dev, {"wheels": [[0.4 / R, 0.4 / R]]}, 30)[-1, 0])
        assert np.array_equal(ends[0], ends[1]) and not np.array_equal(ends[0], ends[2])
        # 20 % slip of each wheel, drawn every 0.1 s: a turn rate of 0.4 x 0.2 sqrt(2) / 0.26 =
        # 0.44 rad/s (25 deg/s) rms each tick, about 25 x sqrt(30) x 0.1 = 14 deg of heading after 3 s
        headings = [abs(wrap180(e[2])) for e in ends]
        assert max(headings) > 1.0 and max(headings) < 60.0
    finally:
        dev.close()


def test_given_starts_draw_their_noise_whatever_the_batch(tmp_path):
    """The basin's starts (given poses) slip and misread the compass each from a generator of its
    own: start b draws the same alone as beside start a (chunks of a grid give the grid's noise)."""
    dev = _noisy_robot(tmp_path, 0.1)
    dev.world.robot.compass_noise = 2.0
    a, b = [12.0, 8.0, 90.0], [8.0, 12.0, 0.0]
    try:
        draws = []
        for poses in ([a, b], [b]):
            dev.reset(4, len(poses), poses=np.array(poses))
            dev.act({"wheels": np.full((len(poses), 2), 0.4 / R)})
            dev.advance(0.1)
            draws.append((dev._slip[-1].copy(), dev.sense()["heading"][-1] - dev.pose()[-1, 2]))
        assert np.array_equal(draws[0][0], draws[1][0]) and draws[0][1] == draws[1][1]
        assert not np.array_equal(draws[0][0], [1.0, 1.0]) and draws[0][1] != 0.0
    finally:
        dev.close()


def test_render_every_and_heading(small_room):
    dev = small_room
    dev.world.camera.every = 3
    dev.reset(0, 1)
    calls = []
    render = dev.render
    dev.render = lambda: calls.append(1) or render()
    for _ in range(7):
        dev.invalidate()
        obs = dev.observe()
        dev.advance(0.1)
    assert len(calls) == 3                                  # ticks 0, 3, 6
    assert obs["heading"].shape == (1,) and 0 <= obs["heading"][0] < 360


# -- world files ----------------------------------------------------------------------------------------
def test_unknown_nested_key_has_line_and_did_you_mean(tmp_path):
    text = """\
    type: pybullet
    room:
      size: [10.0, 7.0]
      wal_height: 2.5
    route: {points: [[1, 1], [5, 1]]}
    """
    with pytest.raises(NetworkError) as e:
        make(tmp_path, text)
    assert e.value.loc.line == 4 and e.value.key == "room.wal_height"
    assert "did you mean 'wall_height'" in e.value.message and e.value.loc.file.endswith("w.yaml")


def test_unknown_key_in_an_object(tmp_path):
    text = """\
    type: pybullet
    room: {size: [10.0, 7.0]}
    objects:
      - {shape: box, position: [2, 2], size: [1, 1, 1]}
      - shape: box
        position: [3, 3]
        sise: [1, 1, 1]
    route: {points: [[1, 1], [5, 1]]}
    """
    with pytest.raises(NetworkError) as e:
        make(tmp_path, text)
    assert e.value.loc.line == 7 and e.value.key == "objects.1.sise" and "did you mean 'size'" in e.value.message


BAD_BASE = """\
type: pybullet
room: {size: [10.0, 7.0]}
route: {points: [[1, 1], [5, 1]]}
camera:
  width: 720
  height: 48
"""


def test_on_footprint_of_a_turned_box_and_a_trees_trunk_by_hand():
    from neurosim.devices.pybullet_robot.schema import ObjectSpec, _on_footprint
    box = ObjectSpec(shape="box", position=(1.2, 1.1), size=(1.0, 1.0, 1.0), yaw=45.0)
    # 0.6 east of the centre: in the box's frame (0.424, -0.424), within 0.5 when turned, not when square
    assert _on_footprint(box, 1.8, 1.1) and not _on_footprint(box.model_copy(update={"yaw": 0.0}), 1.8, 1.1)
    tree = ObjectSpec(shape="tree", position=(0.0, 0.0), size=(4.0, 4.0, 6.0))   # trunk radius 0.3
    assert _on_footprint(tree, 0.29, 0.0) and not _on_footprint(tree, 0.31, 0.0)


@pytest.mark.parametrize("change, line, key, words", [
    (("height: 48", "height: -4"), 6, "camera.height", "greater than"),
    (("[5, 1]", "[12, 1]"), 3, "route.points.1", "outside the room"),
    (("type: pybullet", "type: arena2d"), 1, "type", "reads 'pybullet' worlds"),
    # a world of another kind is named as such, not by its first key this kind does not know
    (("type: pybullet", "type: arena2d\nsize: [400, 400]"), 1, "type", "reads 'pybullet' worlds"),
    (("camera:", "objects:\n  - {shape: cylinder, position: [2, 2], size: [1, 2, 1]}\ncamera:"), 5, "objects.0",
     "is round"),
    (("room:", "objets: []\nroom:"), 2, "objets", "did you mean 'objects'"),
    (("height: 48", "height: 48\n  near: 10.0\n  far: 0.01"), 4, "camera", "near (10) must be less than far (0.01)"),
    (("height: 48", "height: 48\n  near: 40.0"), 1, None, "camera.near (40) must be less than camera.far (by default 30"),
    (("camera:", "objects:\n  - {shape: box, position: [400.6, -3000.4], size: [1, 2, 1]}\ncamera:"), 5,
     "objects.0.position", "objects.0.position [400.6, -3000.4] is outside the room [0, 10] x [0, 7]"),
    (("room: {size: [10.0, 7.0]}", "room: {size: [1.0e+300, 7.0]}"), 2, "room.size.0", "less than or equal to 10000"),
    # a start inside an object (the route's first point without start:): a box turned 45 degrees, a cylinder
    (("camera:", "objects:\n  - {shape: box, position: [1.5, 1.1], size: [1, 1, 1], yaw: 45}\ncamera:"), 3,
     "route.points.0", "route.points.0 [1, 1] is inside objects.0 (a box at [1.5, 1.1])"),
    (("camera:", "start: [5, 5, 0]\nobjects:\n  - {shape: cylinder, position: [5.4, 5], size: [1, 1, 1]}\ncamera:"),
     4, "start", "start [5, 5] is inside objects.0 (a cylinder at [5.4, 5])"),
    # a physics step of 1e-300 s would make a tick of 1e299 steps, a run that never ends
    (("camera:", "physics: {time_step: 1.0e-300}\ncamera:"), 4, "physics.time_step", "greater than or equal to 0.0001"),
    # a heading of 1e300 was wrapped to whatever heading its last digits made
    (("camera:", "start: [5, 5, -1.0e+300]\ncamera:"), 4, "start.2", "greater than or equal to -360"),
    # a seed of 240 digits named a texture's cache file: OSError, file name too long (exit 1, no line)
    (("[10.0, 7.0]}", "[10.0, 7.0], texture_seed: " + "9" * 240 + "}"), 2, "room.texture_seed", "less than 576460752303423488"),
    (("camera:", "objects:\n  - {shape: box, position: [5, 5], size: [1, 1, 1], texture_seed: 576460752303423488}\n"
                 "camera:"), 5, "objects.0.texture_seed", "less than 576460752303423488"),
])
def test_bad_values_give_the_line(tmp_path, change, line, key, words):
    with pytest.raises(NetworkError) as e:
        make(tmp_path, BAD_BASE.replace(*change))
    assert (e.value.loc.line, e.value.key) == (line, key) and words in e.value.message


# -- batches and resets ---------------------------------------------------------------------------------
def test_batch_robots_neither_collide_nor_see_each_other(small_room, monkeypatch):
    dev = small_room
    start = np.array([[1.3, 1.5, 0.0]])
    dev.reset(0, 1, poses=start)
    alone_pano = dev.sense()["panorama"][0]
    alone = run_ticks(dev, {"heading": [20.0]}, 12)
    # two robots at the same place (they would collide), then one 1.5 m in front of the other
    dev.reset(0, 2, poses=np.repeat(start, 2, axis=0))
    both = run_ticks(dev, {"heading": [20.0, 20.0]}, 12)
    assert np.array_equal(both[:, 0], alone[:, 0]) and np.array_equal(both[:, 1], alone[:, 0])
    dev.reset(0, 2, poses=np.array([[1.3, 1.5, 0.0], [2.8, 1.5, 0.0]]))
    dev.body.set_visible(dev.robots[1], True)                   # even a visible robot is hidden from cameras
    pano = dev.sense()["panorama"]
    assert np.array_equal(pano[0], alone_pano)
    # control: were robot 1 not hidden, robot 0 would see it straight ahead (columns ~ W/2 = 180)
    dev.body.set_visible(dev.robots[1], True)
    monkeypatch.setattr(dev.body, "set_visible", lambda body, visible: None)
    seen = np.flatnonzero(np.abs(dev.render()[0] - alone_pano).max(axis=0) > 0.05)
    assert len(seen) > 0 and np.all(np.abs(seen - 179.5) < 10)


def test_reset_moves_bodies_without_rebuilding(small_room):
    dev = small_room
    dev.reset(0, 2)
    pb = dev.pb
    n, robots = pb.getNumBodies(physicsClientId=dev.cid), list(dev.robots)
    run_ticks(dev, {"heading": [90.0, 180.0]}, 5)
    dev.reset(1, 2, poses=np.array([[2.0, 2.0, 45.0], [3.0, 3.0, 90.0]]))
    assert pb.getNumBodies(physicsClientId=dev.cid) == n and dev.robots == robots
    np.testing.assert_allclose(dev.pose(), [[2.0, 2.0, 45.0], [3.0, 3.0, 90.0]], atol=1e-9)
    assert np.all(dev.laps() == 0)
    dev.reset(0, 1)                                         # a smaller batch drops robots, keeps the world
    assert pb.getNumBodies(physicsClientId=dev.cid) == n - 1 == dev.world_bodies + 1
    dev.reset(0, 3)                                         # a larger one adds robots
    assert pb.getNumBodies(physicsClientId=dev.cid) == dev.world_bodies + 3
    assert run_ticks(dev, {}, 2).shape == (2, 3, 3) and dev.sense()["panorama"].shape == (3, 48, 360)


def test_summary_route_and_pose_before_reset():
    dev = PyBulletRobot("robot", PyBulletRobot.Params(file="room_10x7.yaml"), ".")
    assert dev.cid is None                                  # nothing built until the first reset
    s = dev.summary()
    assert s["size"] == [10.0, 7.0] and s["robot_width"] == 0.30 and s["outdoor"] is False and s["closed"]
    assert s["objects"][0] == {"shape": "box", "position": [4.6, 3.4], "size": [1.6, 0.8, 0.75], "yaw": 0.0}
    assert dev.route().length > 15 and dev.pose().shape == (1, 3)
    assert dev.route().distance(dev.pose()[:, :2])[0] < 1e-9
    dev.close()


def test_missing_world_and_bad_robot_files(tmp_path):
    with pytest.raises(NetworkError) as e:
        PyBulletRobot("robot", PyBulletRobot.Params(file="room_smal.yaml"), str(tmp_path))
    assert e.value.key == "file" and "did you mean 'room_small.yaml'" in e.value.message
    # robot.file is looked up in the world's parent folder (robots/) first
    (tmp_path / "worlds").mkdir()
    (tmp_path / "bot.yaml").write_text("type: differential_drive\nwidth: 0.3\nlength: 0.3\nbody_height: 0.1\n"
                                       "wheel_radius: 0.05\naxle_track: 0.25\ncaster_radius: 0.02\ncaster_x: -0.1\n"
                                       "mass: 2.0\ncamera_hieght: 0.4\n")
    (tmp_path / "worlds" / "w.yaml").write_text(BAD_BASE + "robot:\n  file: bot.yaml\n")
    with pytest.raises(NetworkError) as e:
        PyBulletRobot("robot", PyBulletRobot.Params(file="worlds/w.yaml"), str(tmp_path))
    assert e.value.loc.file.endswith("bot.yaml") and e.value.loc.line == 10 and "camera_height" in e.value.message
    (tmp_path / "bot.yaml").write_text("type: differential_drive\nwidth: 1.0e+300\nlength: 0.3\nbody_height: 0.1\n"
                                       "wheel_radius: 0.05\naxle_track: 0.25\ncaster_radius: 0.02\ncaster_x: -0.1\n"
                                       "mass: 2.0\ncamera_height: 0.4\n")
    with pytest.raises(NetworkError) as e:
        PyBulletRobot("robot", PyBulletRobot.Params(file="worlds/w.yaml"), str(tmp_path))
    assert e.value.loc.line == 2 and e.value.key == "width" and "less than or equal to 10" in e.value.message
    (tmp_path / "bot.yaml").write_text("type: differential_drive\nwidth: 0.3\nlength: 0.3\nbody_height: 0.1\n"
                                       "wheel_radius: 0.05\naxle_track: 0.25\ncaster_radius: 0.02\ncaster_x: -0.1\n"
                                       "mass: 2.0\ncamera_height: 0.4\ncolor: [0.5, 0.5, 5, -1]\n")   # was taken
    with pytest.raises(NetworkError) as e:
        PyBulletRobot("robot", PyBulletRobot.Params(file="worlds/w.yaml"), str(tmp_path))
    assert (e.value.loc.line, e.value.key) == (11, "color.2") and "less than or equal to 1" in e.value.message
    (tmp_path / "worlds" / "w.yaml").write_text(BAD_BASE + "robot:\n  file: nobot.yaml\n")
    with pytest.raises(NetworkError) as e:
        PyBulletRobot("robot", PyBulletRobot.Params(file="worlds/w.yaml"), str(tmp_path))
    assert e.value.loc.line == 8 and e.value.key == "robot.file"


def test_egocentric_azimuths_of_the_objects(tmp_path):
    # the marker at (10, 12) from (10, 10) facing +x: +90 (left); a second object at (8, 10) is
    # behind (+-180: the settled pose decides the side); turned to heading 90 they are at 0 and +90
    dev = make(tmp_path, MARKER_WORLD % (MARKER + "  - {shape: box, position: [8.0, 10.0], size: [0.3, 0.3, 1.0]}\n"))
    try:
        dev.reset(0, 2, poses=np.array([[10.0, 10.0, 0.0], [10.0, 10.0, 90.0]]))
        ego = dev.object_azimuths()
        assert ego.shape == (2, 2)
        off = wrap180(ego - np.array([[90.0, 180.0], [0.0, 90.0]]))
        assert np.abs(off).max() < 0.05                      # the pose settles on the ground
        assert dev.sense()["azimuth_ego"] == pytest.approx(ego)
    finally:
        dev.close()


def test_turn_actuator_command_angular_only(small_room):
    # what turn_actuator sends without its speed port: {"angular": deg/s}, forward at robot.speed
    # (0.4 m/s for room_small): 1 s in steady state (ticks 5 -> 15) turns 40 degrees and, on a
    # circle of radius 0.4 / radians(40) = 0.573 m, advances a chord of 2 r sin(20 deg) = 0.392 m
    dev = small_room
    dev.reset(0, 1, poses=np.array([[1.5, 1.2, 0.0]]))
    p = run_ticks(dev, {"angular": np.array([40.0])}, 15)
    assert (p[14, 0, 2] - p[4, 0, 2]) == pytest.approx(40.0, abs=1.5)
    assert np.hypot(*(p[14, 0, :2] - p[4, 0, :2])) == pytest.approx(0.392, abs=0.015)


def test_render_workers_leave_the_network_hash_alone():
    """render_workers says how the panoramas are made, not what they are: weights trained with any
    number of workers load without a warning (the hash ignores it); another device key counts."""
    from neurosim.network import load_network
    from neurosim.weights import network_hash
    from pathlib import Path
    net = str(Path(__file__).resolve().parents[2] / "scripts" / "perac_nav.yaml")
    base = network_hash(load_network(net, ["devices.robot.render_workers=0"]))
    assert network_hash(load_network(net, ["devices.robot.render_workers=3"])) == base
    assert network_hash(load_network(net, [])) == base
    assert network_hash(load_network(net, ["devices.robot.gui=true"])) != base


CORRIDOR = """\
type: pybullet
room: {size: [20.0, 4.0], wall_height: 2.5, texture_seed: 1%s}
route: {closed: true, points: [[2.0, 2.0], [18.0, 2.0], [18.0, 3.0], [2.0, 3.0]]}
start: [2.0, 2.0, 0.0]
camera: {width: 360, height: 48, views: 6, every: 1}
"""


def test_a_ceiling_closes_the_room_above_the_far_wall(tmp_path):
    # the robot faces +x, the east wall 18 m ahead; the camera is 0.5 m up (koala.yaml), so the
    # wall's top edge is at elevation atan(2.0 / 18) = 6.3 deg, and the top row (elevation
    # atan(23.5 / (360 / 2 pi)) = 22.3 deg) looks 2.0 / tan(22.3 deg) = 4.9 m ahead at the walls'
    # height: past them without a ceiling (the empty background), at the ceiling with one
    open_ = make(tmp_path, CORRIDOR % "", "open.yaml")
    closed = make(tmp_path, CORRIDOR % ", ceiling: true", "closed.yaml")
    try:
        open_.reset(0, 1)
        closed.reset(0, 1)
        up_open, up_closed = (d.sense()["panorama"][0][0, 175:185] for d in (open_, closed))   # straight ahead
        assert np.all(up_open > 0.99)                     # the empty background is white
        assert np.all(up_closed < 0.9)
        low_open, low_closed = (d.sense()["panorama"][0][30:, :] for d in (open_, closed))
        assert np.array_equal(low_open, low_closed)       # below the horizon nothing changes
    finally:
        open_.close()
        closed.close()
    bad = CORRIDOR.replace("texture_seed: 1%s}", "texture_seed: 1, ceiling: true}\noutdoor: true")
    with pytest.raises(NetworkError, match="ceiling"):
        make(tmp_path, bad, "bad.yaml")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="X displays")
def test_gui_without_a_display_that_opens_is_an_error(monkeypatch):
    """Without DISPLAY, or with one that cannot be opened, gui: true is refused before PyBullet, which
    would print its own lines and exit the process."""
    import ctypes.util

    monkeypatch.delenv("DISPLAY", raising=False)
    dev = PyBulletRobot("robot", PyBulletRobot.Params(file="room_small.yaml", gui=True), ".")
    with pytest.raises(NetworkError, match="DISPLAY is not set"):
        dev.reset(0)
    if ctypes.util.find_library("X11") is None:
        pytest.skip("no libX11 to open a display with")
    monkeypatch.setenv("DISPLAY", ":987")                    # no X server there
    with pytest.raises(NetworkError, match="DISPLAY=:987 cannot be opened") as e:
        dev.reset(0)
    assert e.value.key == "gui"


def test_a_cached_texture_that_is_not_a_whole_png_is_drawn_again(tmp_path, monkeypatch):
    """A cached texture overwritten or cut short was handed to PyBullet, which printed 'Unsupported
    texture image format' and rendered the surface without it: other panoramas, other results."""
    import cv2

    from neurosim.devices.pybullet_robot import textures
    monkeypatch.setenv("NEUROSIM_CACHE", str(tmp_path))
    path = textures.texture_file("wall", 3, 40, 20)
    good = path.read_bytes()
    for bad in (b"garbage\n", good[: len(good) // 2], b""):
        path.write_bytes(bad)
        assert textures.texture_file("wall", 3, 40, 20) == path and path.read_bytes() == good
    assert cv2.imread(str(path)).shape == (20, 40, 3)
    mtime = path.stat().st_mtime_ns
    textures.texture_file("wall", 3, 40, 20)                    # a whole file is read as it is
    assert path.stat().st_mtime_ns == mtime


@pytest.mark.parametrize("start, clear, what", [
    ("[3.401, 2.4, 90]", False, "is 0.001 m from objects.0 (a box at [3, 2.4])"),   # 1 mm beside its east edge
    ("[3.0, 2.701, 90]", False, "is 0.001 m from objects.0 (a box at [3, 2.4])"),   # its chassis backs into it
    ("[0.1, 2.4, 0]", False, "is 0.1 m from a wall of the room"),
    ("[3.651, 2.4, 90]", True, None),                                              # 0.251 m > the koala's 0.25
])
def test_a_start_the_robots_body_would_overlap_is_refused(tmp_path, start, clear, what):
    """The start was checked as a point: 1 mm outside a box's edge the koala's chassis (0.25 m from its
    axle's middle to a corner) started inside the box, and physics threw it out on the first tick,
    turned by 90 to 180 degrees."""
    text = f"""\
    type: pybullet
    room: {{size: [6.0, 5.0]}}
    objects:
      - {{shape: box, position: [3.0, 2.4], size: [0.8, 0.6, 0.9]}}
    route: {{closed: true, points: [[1.2, 1.2], [4.8, 1.2], [4.8, 3.8], [1.2, 3.8]]}}
    start: {start}
    camera: {{width: 360, height: 48, views: 6, every: 1}}
    """
    if clear:
        dev = make(tmp_path, text)
        dev.reset(0)
        heading = dev.pose()[0, 2]
        run_ticks(dev, {"wheels": [[0.0, 0.0]]}, 5)
        assert abs(wrap180(dev.pose()[0, 2] - heading)) < 1.0      # not thrown round
        dev.close()
        return
    with pytest.raises(NetworkError) as e:
        make(tmp_path, text)
    assert (e.value.loc.line, e.value.key) == (6, "start") and what in e.value.message, e.value.message
    assert "it would start inside it" in e.value.message


def test_a_tick_of_more_than_a_million_physics_steps_is_refused(capsys):
    """dt: 1e300 was a tick of 2.4e302 physics steps: the run never ended, and a SIGTERM (which waits
    for the tick's end) did not stop it. Refused when the network is built, at the device's line."""
    from pathlib import Path

    from neurosim.cli import main
    net = Path(__file__).resolve().parents[2] / "scripts" / "perac_nav.yaml"
    assert main(["check", str(net), "--set", "dt=1e300"]) == 2
    err = capsys.readouterr().err
    assert "perac_nav.yaml:15:3: error: 'dt': device 'robot': dt 1e+300 s is 2.4e+302 physics steps of " \
           "0.00416667 s (its world's physics.time_step) a tick: at most 1e+06" in err, err
    assert main(["check", str(net), "--set", "dt=4000"]) == 0          # 960,000 steps: long ticks, allowed
