"""A run directory reads the files of its network's signals and link inits from wherever it is loaded:
``basin``, ``field``, ``replay`` and ``check`` on it (its network.yaml names them absolutely)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from neurosim.cli import main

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
