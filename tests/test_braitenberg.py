"""scripts/braitenberg.yaml: two direction sensors crossed to two wheels make the vehicle drive at
the light; uncrossed, the same vehicle turns away from it."""
from pathlib import Path

import numpy as np

from neurosim.engine import Engine
from neurosim.network import load_network

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "braitenberg.yaml"
LIGHT = np.array([200.0, 200.0])           # robots/worlds/arena_light.yaml


def distances(overrides=(), steps=200):
    eng = Engine(load_network(SCRIPT, overrides))
    dev = eng.devices["world"]
    d, ego = [], []
    for _ in range(steps):
        eng.step()
        d.append(np.hypot(*(dev.pose()[0, :2] - LIGHT)))
        ego.append(dev.sense()["azimuth_ego"][0, 0])
    return np.array(d), np.array(ego)


def test_crossed_wires_drive_at_the_light():
    d, ego = distances()
    # the start (40, 60) is 212.6 px from the light, 41 degrees to the left; the vehicle turns
    # towards it (about 0.1 degree per tick and degree of bearing) and drives at 1 + 2 * 0.75 =
    # 2.5 px/tick when the light is straight ahead: it reaches the light in about 212.6 / 2.5 = 85
    # ticks (a little faster while the light is to the side: one wheel then turns at up to 3)
    assert d[0] > 205
    assert abs(ego[40]) < 2.0                        # facing the light after the turn
    hit = int(np.argmax(d < 5.0))
    assert d[hit] < 5.0 and 80 <= hit <= 110
    assert np.all(np.diff(d[:hit]) < 0)              # closer every tick until then


def test_uncrossed_wires_turn_away_from_the_light():
    d, ego = distances(["links.2.init.matrix=[[2.0, 0.0], [0.0, 2.0]]"])
    assert d.min() > 200                             # never closer than the start ...
    assert d[-1] > 300 and abs(ego[-1]) > 150        # ... and going away, the light behind
