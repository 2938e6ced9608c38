"""The main job's network (scripts/perac_nav.yaml) end to end on PyBullet, shortened to a few
seconds: 60 training ticks and 40 autonomous ones in the small room with a small camera.

Checks the run directory (metrics keys, figures, a weights file loadable without pickle) and that
the same seed gives the same trajectory.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pybullet")

from neurosim.cli import main  # noqa: E402
from tests.conftest import small_world

ROOT = Path(__file__).resolve().parents[1]
NET = ROOT / "scripts" / "perac_nav.yaml"


def short_run(tmp_path: Path, world: Path, out: str) -> Path:
    phases = [{"name": "train", "steps": 60},
              {"name": "test", "steps": 40, "learning": False, "evaluate": True,
               "set": {"teacher": {"strategy": "none"}}}]
    args = ["run", str(NET), "--quiet", "--out", str(tmp_path / out),
            "--set", f"devices.robot.file={json.dumps(str(world))}",
            "--set", "groups.poi.margin=4",
            "--set", f"run.phases={json.dumps(phases)}"]
    assert main(args) == 0
    return tmp_path / out


def test_perac_nav_short_run(tmp_path, capsys):
    world = small_world(tmp_path)
    a = short_run(tmp_path, world, "a")
    assert "outputs in" in capsys.readouterr().out
    m = json.loads((a / "metrics.json").read_text())
    assert m["status"] == "finished" and m["ticks"] == 100
    for key in ("e_t", "e_p", "max_deviation", "max_deviation_widths", "landmarks", "places",
                "realtime_factor", "perception_hz", "perception_hz_wall", "teacher_active_fraction"):
        assert key in m, key
    assert m["perception_hz"] == pytest.approx(1.0 / (2 * 0.1))       # every 2 ticks of 0.1 s: 5 renders/s
    assert m["max_deviation_widths"] == pytest.approx(m["max_deviation"] / 0.30, abs=1e-3)
    assert m["landmarks"] > 0 and m["places"] >= 1
    for f in ("trajectory.png", "panorama.png", "network.yaml", "record.npz"):
        assert (a / f).stat().st_size > 0, f
    with np.load(a / "weights.npz", allow_pickle=False) as w:
        assert any(k.startswith("link:") for k in w.files)
        assert all(w[k].dtype != object for k in w.files)
    # the same seed gives the same trajectory
    b = short_run(tmp_path, world, "b")
    with np.load(a / "record.npz", allow_pickle=False) as ra, np.load(b / "record.npz", allow_pickle=False) as rb:
        assert ra["pose"].shape == (100, 1, 3)
        np.testing.assert_array_equal(ra["pose"], rb["pose"])
