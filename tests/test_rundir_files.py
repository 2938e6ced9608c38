"""A run directory reads the files of its network's signals and link inits from wherever it is loaded:
``basin``, ``field``, ``replay`` and ``check`` on it (its network.yaml names them absolutely), and
keeps a copy of each that ``basin``, ``field`` and ``replay`` read (inputs.json)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from neurosim.cli import main
from neurosim.fileio import sha256

ROOT = Path(__file__).resolve().parents[1]
WORLD = ROOT / "robots" / "worlds" / "arena_loop.yaml"
#: what each network adds to perac_2d: a signal read from a file, or a link's weights from one
EXTRA = {"signal": ("  extra: {type: signal, file: data/extra.csv}\n", ""),
         "init": ("  extra: {type: signal, waveform: sine}\n  sink: {type: neural_field, size: 2}\n",
                  "  - {from: extra, to: sink, kind: one_to_all, init: {file: data/w.npy}}\n")}


def _network(folder: Path, kind: str) -> Path:
    """perac_2d, its world named absolutely, with ``EXTRA[kind]`` and its file under ``folder/data/``."""
    (folder / "data").mkdir(parents=True)
    (folder / "data" / "extra.csv").write_text("0.5\n1.0\n0.25\n")
    np.save(folder / "data" / "w.npy", np.array([[0.5], [-0.5]]))
    group, link = EXTRA[kind]
    text = (ROOT / "scripts" / "perac_2d.yaml").read_text().replace("../robots/worlds/arena_loop.yaml", str(WORLD))
    text = text.replace("\ngroups:\n", "\ngroups:\n" + group, 1).replace("\nlinks:\n", "\nlinks:\n" + link, 1)
    (folder / "net.yaml").write_text(text)
    return folder / "net.yaml"


@pytest.mark.parametrize("kind", sorted(EXTRA))
def test_analyses_and_replay_of_a_run_read_its_network_s_files(tmp_path, capsys, kind):
    net = _network(tmp_path / "project", kind)
    run = tmp_path / "run"
    assert main(["run", str(net), "--serve", "--port", "0", "--steps", "20", "--quiet", "--out", str(run)]) == 0
    assert str(tmp_path / "project" / "data") in (run / "network.yaml").read_text()
    capsys.readouterr()
    assert main(["check", str(run / "network.yaml")]) == 0
    assert main(["basin", str(run), "--grid", "2", "--headings", "1", "--steps", "3"]) == 0
    assert main(["field", str(run), "--ticks", "2"]) == 0
    assert "warning" not in capsys.readouterr().err               # the weights' network hash matches
    assert main(["replay", str(run), "--quiet"]) == 0              # the same record
    assert "identical to the live session's" in capsys.readouterr().out


@pytest.mark.parametrize("kind", sorted(EXTRA))
def test_a_run_keeps_a_copy_of_its_network_s_files_and_reads_it_when_they_change(tmp_path, capsys, kind):
    net = _network(tmp_path / "project", kind)
    run = tmp_path / "run"
    assert main(["run", str(net), "--serve", "--port", "0", "--steps", "20", "--quiet", "--out", str(run)]) == 0
    key, name = {"signal": ("groups.extra.file", "extra.csv"), "init": ("links.0.init.file", "w.npy")}[kind]
    entry, = json.loads((run / "inputs.json").read_text())[key]
    original = tmp_path / "project" / "data" / name
    assert entry["copy"] == f"inputs/{key}/{name}" and entry["original"] == str(original)
    assert (run / entry["copy"]).read_bytes() == original.read_bytes() and entry["sha256"] == sha256(original)
    # the original changes (another number of rows or weights of another shape would not even load)
    if kind == "signal":
        original.write_text("9.0\n")
    else:
        np.save(original, np.zeros((3, 3)))
    capsys.readouterr()
    assert main(["basin", str(run), "--grid", "2", "--headings", "1", "--steps", "3"]) == 0
    assert main(["replay", str(run), "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert "identical to the live session's" in out
    assert f"warning: {original} (the file of {key}) has changed since the run; using the run's copy" in err
    original.unlink()
    assert main(["field", str(run), "--ticks", "2"]) == 0
    assert f"warning: {original} (the file of {key}) is gone" in capsys.readouterr().err
    (run / entry["copy"]).write_bytes(b"0.0\n")                      # the run's own copy modified: refused
    assert main(["basin", str(run), "--grid", "2", "--headings", "1", "--steps", "3"]) == 2
    assert "is missing or was modified" in capsys.readouterr().err


def test_data_files_are_named_by_the_set_key_that_names_them(tmp_path):
    from neurosim.rundir import data_files
    f = tmp_path / "s.csv"
    f.write_text("1\n")
    data = {"groups": {"a": {"type": "signal", "file": str(f)}, "b": {"type": "signal", "file": str(tmp_path / "no")},
                       "c": {"type": "neurons"}},
            "links": [{"from": "a", "to": "c"}, {"from": "a", "to": "c", "init": {"file": str(f)}}],
            "run": {"phases": [{"name": "x"}, {"name": "y", "set": {"a": {"file": str(f)}, "c": {"size": 2}}}]}}
    assert data_files(data) == {"groups.a.file": str(f), "links.1.init.file": str(f),
                                "run.phases.1.set.a.file": str(f)}


def test_a_ros2_run_keeps_a_copy_of_its_world_and_robot_files(tmp_path):
    """The ros2 device reads a world file (its `world` parameter) and its robot file: a run copies
    them as it copies a simulated robot's, and an analysis reads the copy through `world`."""
    from neurosim.engine import Engine
    from neurosim.loader import load_network
    from neurosim.rundir import HEADER, copy_inputs, input_overrides
    spec = load_network(ROOT / "scripts" / "perac_nav_ros.yaml")
    eng = Engine(spec)                       # the device connects at the first tick, not here
    try:
        (tmp_path / "network.yaml").write_text(f"{HEADER}{spec.digest()}\n" + spec.resolved_yaml())
        record = copy_inputs(tmp_path, eng)
    finally:
        eng.close()
    assert [f["role"] for f in record["robot"]] == ["world", "robot"]
    assert record["robot"][1]["copy"] == "inputs/robot/koala.yaml"
    copy = tmp_path / "inputs" / "robot" / "worlds" / "room_10x7.yaml"
    assert input_overrides(tmp_path) == [f"devices.robot.world={json.dumps(str(copy))}"]
    assert load_network(tmp_path / "network.yaml", input_overrides(tmp_path)).devices["robot"][1].world == str(copy)
