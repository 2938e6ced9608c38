"""What the command line tells a user (neurosim.cli, neurosim.docs, neurosim.engine, neurosim.run):
did-you-mean for `neurosim groups`, shape errors in the file's terms at the link's line,
`neurosim groups run`, the record's pose shape, laps_trained only when something is trained, and
Run.execute() returning its metrics."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from neurosim.loader import load_network
from neurosim.run import Run
from neurosim.runspec import BasinParams, PhaseParams, ReportParams, RunParams, SnapshotParams

WORLD = Path(__file__).resolve().parents[1] / "robots" / "worlds" / "arena_loop.yaml"
# internal data a message must not print: dicts, lists of shapes, reprs of objects
INTERNAL = re.compile(r"\{'|\[\(|<neurosim|object at 0x")


# -- neurosim groups NAME -------------------------------------------------------------------------
@pytest.mark.parametrize("typo, meant", [("neural_feld", "neural_field"), ("one_to_al", "one_to_all"),
                                         ("arena_2d", "arena2d"), ("rn", "run")])
def test_groups_with_a_near_miss_says_did_you_mean(cli, typo, meant):
    status, out, err = cli("groups", typo)
    assert status == 2 and out == ""
    assert err.startswith(f"command line: error: no group type, link kind or device named {typo!r}")
    assert f"; did you mean {meant!r}" in err


def test_groups_run_describes_the_run_section_from_its_declarations(cli):
    status, out, err = cli("groups", "run")
    assert status == 0, err
    assert out.startswith("run: The ``run:`` section")
    lines = out.splitlines()
    for model, indent in ((RunParams, "    "), (PhaseParams, "      "), (ReportParams, "      "),
                          (SnapshotParams, "      "), (BasinParams, "      ")):
        for name, f in model.model_fields.items():
            assert any(ln.startswith(f"{indent}{f.alias or name}") and f.description in ln for ln in lines), name
    assert "    phases: successive phases (a list; each item:)" in lines
    assert "      reduce ('last' | 'mean' | 'max' | 'sum', default 'last'): how ticks are summarised" in lines
    # the run directory's record.npz, keys and shapes
    text = " ".join(out.split())
    assert "``group.output``" in text and "``(T, B, *output shape)``" in text and "``(T, B, 3)``" in text


def test_groups_lists_where_the_run_section_is_described(cli):
    status, out, _ = cli("groups")
    assert status == 0 and out.rstrip().endswith("the run: section and record.npz: `neurosim groups run`")


# -- shape errors ---------------------------------------------------------------------------------
def test_link_shape_error_points_at_the_link_in_the_files_terms(cli, write):
    net = write("""
    name: shapes
    groups:
      a: {type: constant, size: 3}
      f: {type: neural_field, size: 5}
    links:
      - {from: a, to: f}
    """)
    status, out, err = cli("check", net)
    assert status == 2 and out == ""
    assert err == (f"{net}:6:5: error: the one_to_one link from a.out (3,) to port 'input' of f (neural_field) "
                   "does not fit: one_to_one needs equal shapes, source (3,) vs port (5,)\n")
    assert "'kind'" not in err and not INTERNAL.search(err)


def test_link_into_a_second_port_is_located_at_its_own_line(cli, write):
    net = write("""
    name: shapes
    groups:
      a: {type: constant, size: 3}
      c: {type: constant, size: 4}
      b: {type: lms, size: 3}
    links:
      - {from: a, to: b, kind: one_to_all}
      - {from: c, to: b, port: desired}
    """)
    status, _, err = cli("check", net)
    assert status == 2
    assert err.startswith(f"{net}:8:5: error: the one_to_one link from c.out (4,) to port 'desired' of b (lms)")
    assert not INTERNAL.search(err)


def test_group_shape_error_names_each_link_what_it_gives_and_its_line(cli, write):
    net = write("""
    name: shapes
    groups:
      a: {type: constant, size: 3}
      c: {type: constant, size: 4}
      b: {type: leaky_integrator}
    links:
      - {from: a, to: b}
      - {from: c, to: b}
    """)
    status, _, err = cli("check", net)
    assert status == 2
    assert err == (f"{net}:5:3: error: 'b': group 'b' (leaky_integrator): the links summed into one port must "
                   "all deliver the same shape; its links: a.out gives (3,) to port 'input' (line 7), "
                   "c.out gives (4,) to port 'input' (line 8)\n")
    assert "inputs" not in err and not INTERNAL.search(err)


# -- run directory --------------------------------------------------------------------------------
def _vehicle(write, learnable: bool) -> Path:
    """A robot that only turns to heading 90 degrees: no trainer; optionally a learnable link."""
    extra_groups = "  x: {type: constant, value: [1, 2]}\n  l: {type: tst_learner, size: 3}\n" if learnable else ""
    extra_links = "  - {from: x, to: l, kind: one_to_all, learn: true}\n" if learnable else ""
    return write(f"""
name: vehicle
devices:
  world: {{type: arena2d, file: {WORLD}}}
groups:
  goal: {{type: constant, value: 90.0}}
  wheels: {{type: heading_actuator, device: world}}
{extra_groups}links:
  - {{from: goal, to: wheels}}
{extra_links}record: [goal]
run:
  phases:
    - {{name: drive, steps: 12, evaluate: true}}
""")


def test_record_pose_has_the_batch_axis_like_every_record(write, tmp_path):
    out = tmp_path / "run"
    m = Run(load_network(_vehicle(write, False)), out=out, quiet=True).execute()
    assert m["ticks"] == 12
    with np.load(out / "record.npz", allow_pickle=False) as rec:
        assert rec["goal.out"].shape == (12, 1, 1)
        assert rec["pose"].shape == (12, 1, 3)
        assert rec["t"].shape == (12,)
        # the robot starts at (200, 80) heading 0 and turns by at most 15 degrees a tick towards 90
        assert rec["pose"][0, 0, 2] == pytest.approx(15.0)
        assert rec["pose"][-1, 0, 2] == pytest.approx(90.0)


def test_no_laps_trained_without_anything_to_train(write, tmp_path, cli):
    status, out, err = cli("run", _vehicle(write, False), "--out", tmp_path / "a", "--quiet")
    assert status == 0, err
    m = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert "laps_tested" in m and "laps_trained" not in m
    assert "laps_trained = " not in out and "laps_tested = " in out
    status, out, err = cli("run", _vehicle(write, True), "--out", tmp_path / "b", "--quiet")
    assert status == 0, err
    m = json.loads((tmp_path / "b" / "metrics.json").read_text())
    assert "laps_trained" in m and "laps_trained = " in out


def test_execute_returns_the_metrics_it_wrote(write, tmp_path):
    out = tmp_path / "run"
    m = Run(load_network(_vehicle(write, False)), out=out, quiet=True).execute()
    assert m == json.loads((out / "metrics.json").read_text())
    assert m["status"] == "finished" and m["phases"][0]["name"] == "drive"


def test_check_lists_the_record_keys_with_their_shapes(cli, write):
    net = write("""
    name: rec
    groups:
      a: {type: constant, size: 3}
      p: {type: population_code, size: 8, sigma: 0.2}
    links:
      - {from: a, to: p, kind: modulation}
    record: [a, p]
    """)
    status, out, err = cli("check", net)
    assert status == 0, err
    assert "record.npz (each (T, B, *shape); `neurosim groups run`): a.out (3,), p.out (8,)" in out.splitlines()
