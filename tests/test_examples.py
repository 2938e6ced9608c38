"""scripts/examples/: networks written from the user documentation alone (docs/groups.md,
`neurosim groups TYPE`), each checked for the behaviour its header promises, with numbers."""
from pathlib import Path

import numpy as np
import pytest

from neurosim.engine import Engine
from neurosim.network import load_network
from neurosim.run import Run

EXAMPLES = Path(__file__).resolve().parents[1] / "scripts" / "examples"


def record(name, tmp_path, overrides=()):
    """Run the example's own run: section (its phases and set:) and load its record.npz."""
    out = tmp_path / name
    Run(load_network(EXAMPLES / f"{name}.yaml", list(overrides)), out, quiet=True).execute()
    return np.load(out / "record.npz")


def wrapped(a):
    return (np.asarray(a) + 180.0) % 360.0 - 180.0


@pytest.mark.parametrize("name", sorted(p.stem for p in EXAMPLES.glob("*.yaml")))
def test_every_example_loads_and_has_a_header(name):
    text = (EXAMPLES / f"{name}.yaml").read_text()
    assert text.startswith("# ")                       # what it shows
    Engine(load_network(EXAMPLES / f"{name}.yaml"))    # checks and builds


def test_field_memory_holds_the_cue(tmp_path):
    r = record("field_memory", tmp_path)
    f, decoded = r["memory.f"][:, 0], r["decoded.out"][:, 0, 0]
    cue = 9                                            # neuron 9 prefers 90 degrees
    assert f[:20].max() < 0.01                         # silent before the cue (ticks 20-29)
    # the bump persists: 50 and 200 ticks after the cue ended, still at the cue's place
    assert f[80, cue] > 0.9 and f[229, cue] > 0.9
    assert abs(wrapped(decoded[80] - 90.0)) < 5.0 and abs(wrapped(decoded[249] - 90.0)) < 10.0
    assert (f[80] > 0.5).sum() <= 7                    # one bump, not the whole ring
    assert f[150:170, 27].max() < 0.05                 # the distractor at 270 degrees is ignored
    # the phase `forget` (tick 250) sets w_exc 1.0: the bump no longer holds itself and fades
    assert f[-1].max() < 0.05


def test_field_memory_needs_its_lateral_excitation(tmp_path):
    r = record("field_memory", tmp_path, ["groups.memory.w_exc=1.0"])
    f = r["memory.f"][:, 0]
    assert f[25, 9] > 0.3                              # the cue still makes a bump ...
    assert f[80].max() < 0.05                          # ... that does not outlast it


def homing(steps=400, overrides=()):
    eng = Engine(load_network(EXAMPLES / "homing.yaml", list(overrides)))
    dev = eng.devices["world"]
    poses = []
    for _ in range(steps):
        eng.step()
        poses.append(dev.pose()[0].copy())
    poses = np.array(poses)
    return poses, np.hypot(poses[:, 0] - 300.0, poses[:, 1] - 320.0)   # the doorway's middle


def test_homing_reaches_the_doorway_and_stops():
    poses, d = homing()
    assert d[0] > 340                                  # starts 354 px away
    # the goal is 47 degrees to the left: the vehicle first turns on the spot (speed 0 while the
    # beacons are off its axis), then gets closer every tick
    assert np.all(d[:4] == d[0]) and np.all(np.diff(d[4:200]) < 0)
    assert d[-1] < 35                                  # stops in front of the doorway ...
    assert np.abs(poses[-1, :2] - poses[260, :2]).max() < 0.5    # ... and stays there (ticks 260-400)
    assert poses[-1, 1] < 320                          # on the near side, not through the beacons
    _, blind = homing(100, ["links.6.init.matrix=[[0.0, 0.0]]"])   # steering cut: never gets there
    assert blind.min() > 300


def avoidance(overrides=()):
    eng = Engine(load_network(EXAMPLES / "avoidance.yaml", list(overrides)))
    dev = eng.devices["world"]
    posts = np.asarray(dev.landmarks)
    poses = []
    for _ in range(300):
        eng.step()
        poses.append(dev.pose()[0].copy())
    poses = np.array(poses)
    gaps = np.hypot(poses[:, None, 0] - posts[:, 0], poses[:, None, 1] - posts[:, 1]).min(axis=1)
    return poses, gaps


def test_avoidance_crosses_the_corridor():
    poses, gaps = avoidance()
    assert poses[:, 0].max() > 580                     # reaches the far end (x 20 -> 580)
    assert 150 < poses[:, 1].min() and poses[:, 1].max() < 250   # between the walls (120, 280)
    assert gaps.min() > 25                             # never nearer than 25 px to any post
    blind, blind_gaps = avoidance(["links.6.weight=0.0"])         # wires cut: straight along y 200
    assert np.all(blind[:, 1] == 200.0) and blind_gaps.min() <= 10.0 + 1e-9   # 10 px from posts 0, 2


def test_conditioning_acquires_and_extinguishes(tmp_path):
    r = record("conditioning", tmp_path)
    v = r["response.out"][:, 0, 0]
    tone = [v[40 * i:40 * i + 20].mean() for i in range(20)]          # trials: 0-9 food, 10-19 none
    light = [v[40 * i + 20:40 * i + 40].mean() for i in range(20)]
    # first tone trial by hand: V_k = 1 - 0.98^k on its k-th tick, mean 1 - (1 - 0.98^20) / 0.4
    assert tone[0] == pytest.approx(1 - (1 - 0.98 ** 20) / 0.4, abs=1e-9)
    assert all(np.diff(tone[:10]) > 0) and tone[4] > 0.8 and tone[9] > 0.95   # acquisition
    assert max(light) == 0.0                           # the unpaired light: no response
    assert all(np.diff(tone[10:]) < 0) and tone[19] < 0.05                # extinction (set: food 0)
    assert r["us.out"][400:, 0, 0].max() == 0.0


def test_interprediction_novelty_then_progress(tmp_path):
    r = record("interprediction", tmp_path)
    err = r["SPpPFError.out"][:, 0].sum(-1)
    nov, prog = r["PF_Novelty.out"][:, 0, 0], r["PF_Progress.out"][:, 0, 0]
    assert err[500:600].mean() < 0.3 * err[:100].mean()       # SP learnt from PF
    assert err[600:650].mean() > 4 * err[500:600].mean()      # the world changes at tick 600
    assert nov[600:650].mean() > 5 * nov[500:600].mean()      # novelty
    assert prog[650:750].mean() > 3 * prog[500:600].mean()    # then progress while it relearns
    assert err[900:].mean() < 0.4 * err[600:650].mean()       # relearnt


def test_fusion_field_beats_one_sensor(tmp_path):
    r = record("fusion", tmp_path)
    est, one = r["estimate.out"][50:, 0, 0], r["one_compass.out"][50:, 0, 0]
    assert np.abs(wrapped(one - 60.0)).mean() > 15            # one compass: noise 30 degrees std
    assert np.abs(wrapped(est - 60.0)).mean() < 6             # the field: a few degrees
    assert np.abs(wrapped(est - 60.0)).max() < 20
    assert r["facing_ne.out"][50:, 0, 0].min() == 1.0         # 60 degrees is in the 30-80 sector
    again = record("fusion", tmp_path / "again")
    assert np.array_equal(again["estimate.out"], r["estimate.out"])   # seeded noise: bit for bit
    south = record("fusion", tmp_path / "south", ["groups.heading.value=200.0"])
    assert south["facing_ne.out"][50:, 0, 0].max() == 0.0
