"""scripts/demo_field.yaml: the field tracks the sweeping angle, LMS learns the +90 degree mapping."""
from pathlib import Path

import numpy as np

from neurosim.engine import Engine
from neurosim.network import load_network

DEMO = Path(__file__).resolve().parents[1] / "scripts" / "demo_field.yaml"


def wrapped(d):
    return (np.asarray(d) + 180.0) % 360.0 - 180.0


def test_demo_field_tracks_the_angle_and_lms_learns():
    spec = load_network(DEMO)
    assert spec.run.steps == 2000
    assert [g for g, _, _ in spec.record] == ["angle", "field_angle", "assoc", "assoc_angle"]
    eng = Engine(spec)
    rows = []
    eng.run(400, lambda e: rows.append([e.output(r)[0, 0] for r in ("angle", "field_angle", "assoc_angle")]))
    angle, field, assoc = np.array(rows).T
    # 0.5 degree per tick: after the bump has formed it follows, a few degrees behind
    np.testing.assert_allclose(angle[:3], [0.0, 0.5, 1.0])
    lag = wrapped(field - angle)[100:]
    assert np.all(np.abs(lag) < 10.0), (lag.min(), lag.max())
    # LMS starts from zero weights and, learning online, gives the angle + 90 degrees
    link = eng.links[4]  # code -> assoc
    assert link.learnable and link.W.shape == (36, 36) and np.any(link.W != 0)
    err = np.abs(wrapped(assoc - (angle + 90.0)))
    assert err[0] == 90.0            # nothing learnt: the decoder of an all-zero code says 0
    assert err[-50:].max() < 5.0
