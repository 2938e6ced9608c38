"""`neurosim experiment teachers` on the 2-D network: one short run per strategy, the summary files,
and the basin grid (and its run-on, ``extend``) taken from the file's ``run.basin`` unless a flag
gives it."""
from __future__ import annotations

import json
from pathlib import Path

from neurosim.cli import main

ROOT = Path(__file__).resolve().parents[1]
NET = ROOT / "scripts" / "perac_2d.yaml"


def test_teachers_experiment_short(tmp_path, capsys):
    out = tmp_path / "exp"
    status = main(["experiment", "teachers", str(NET), "--seeds", "1", "--strategies", "none,proscriptive",
                   "--laps", "0.2", "--jobs", "1", "--quiet", "--out", str(out),
                   "--set", "run.basin={grid: 2, headings: 1, steps: 400, extend: 1}", "--basin-steps", "60"])
    assert status == 0
    capsys.readouterr()
    results = json.loads((out / "results.json").read_text())
    assert [r["strategy"] for r in sorted(results["runs"], key=lambda r: r["strategy"])] == ["none", "proscriptive"]
    assert all(r["ok"] for r in results["runs"])
    for s in ("none", "proscriptive"):
        b = json.loads((out / s / "seed_0" / "basin.json").read_text())
        assert (b["grid"], b["headings"], b["steps"], b["starts"], b["extend"]) == (2, 1, 60, 4, 1)
        assert results["strategies"][s]["unsettled"]["values"] == [b["unsettled"]]
    for s in ("none", "proscriptive"):                         # 0 or 1 per run (metrics.json's left_arena)
        values = results["strategies"][s]["left_arena"]["values"]
        assert len(values) == 1 and values[0] in (0.0, 1.0)
    table = (out / "results.md").read_text()
    assert "| proscriptive |" in table and "| none |" in table and "| left |" in table
    assert (out / "fig4.png").stat().st_size > 0


def test_teachers_experiment_basin_extend_flag(tmp_path, capsys):
    """``--basin-extend`` overrides the file's ``run.basin.extend`` (as ``--extend`` does for ``basin``)."""
    out = tmp_path / "exp"
    assert main(["experiment", "teachers", str(NET), "--seeds", "1", "--strategies", "none", "--laps", "0.1",
                 "--jobs", "1", "--quiet", "--out", str(out), "--set",
                 "run.basin={grid: 1, headings: 1, steps: 40, extend: 3}", "--basin-extend", "0"]) == 0
    capsys.readouterr()
    assert json.loads((out / "none" / "seed_0" / "basin.json").read_text())["extend"] == 0


def test_mistakes_name_the_experiments_own_options(tmp_path, capsys):
    for args, start in ((["--strategies", "bogus"], "--strategies: error: 'strategy': group 'teacher'"),
                        (["--strategies", "none,none"], "--strategies: error: two tasks would share the run directory"),
                        (["--world", str(tmp_path / "nonexist.yaml")], "--world: error: ")):
        assert main(["experiment", "teachers", str(NET), "--out", str(tmp_path / "exp"), *args]) == 2
        assert capsys.readouterr().err.startswith(start)


def test_a_world_of_another_kind_is_refused_before_anything_runs(tmp_path, capsys):
    room, out = ROOT / "robots" / "worlds" / "room_small.yaml", tmp_path / "exp"
    assert main(["experiment", "teachers", str(NET), "--world", str(room), "--seeds", "1", "--out", str(out)]) == 2
    assert capsys.readouterr().err.startswith(f"{room}:3:1: error: 'type': this device reads 'arena2d' worlds")
    assert not out.exists()                     # no cluster started, nothing written


def test_a_basin_in_the_file_that_would_never_end_is_refused(capsys):
    for value in ("{steps: 99999999999}", "{extend: 1000000}", "{grid: 100000}"):
        assert main(["check", str(NET), "--set", f"run.basin={value}"]) == 2
        assert "input should be less than or equal to" in capsys.readouterr().err


def test_teachers_refuses_an_out_holding_a_sweeps_results(tmp_path, capsys):
    from neurosim.cli import main as cli_main

    out = tmp_path / "sw"
    out.mkdir()
    data = {"file": "x", "grid": {}, "points": [], "tasks": []}           # an older sweep's, no "command"
    (out / "results.json").write_text(json.dumps(data))
    assert cli_main(["experiment", "teachers", str(NET), "--seeds", "1", "--strategies", "none", "--laps", "0.1",
                     "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"--out: error: {out / 'results.json'} holds `neurosim sweep`'s results" in err
    assert json.loads((out / "results.json").read_text()) == data and sorted(p.name for p in out.iterdir()) == \
        ["results.json"]


def test_teachers_rerun_with_other_laps_or_basin_is_refused(tmp_path, capsys):
    out = tmp_path / "exp"
    args = ["experiment", "teachers", str(NET), "--seeds", "1", "--strategies", "none", "--jobs", "1", "--quiet",
            "--basin-grid", "1", "--basin-headings", "1", "--basin-steps", "10", "--out", str(out)]
    assert main(args + ["--laps", "0.1"]) == 0
    before = (out / "results.md").read_text()
    capsys.readouterr()
    assert main(args + ["--laps", "4"]) == 2
    assert "seed_0 holds a run made with other settings (laps 0.1, not 4.0)" in capsys.readouterr().err
    assert main(args + ["--laps", "0.1", "--basin-steps", "20"]) == 2
    assert "basin 1×1×10×" in capsys.readouterr().err
    assert (out / "results.md").read_text() == before
