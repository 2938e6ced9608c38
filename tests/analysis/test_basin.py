"""The basin analysis's settling check (``unsettled``) and the run-on of unsettled starts (``settle``),
on hand-made windows and a scripted robot whose positions are known tick by tick; the run directory
it is given (``learned_target``): its inputs.json, an incomplete run, a world it cannot measure."""
import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from neurosim.analysis import basin
from neurosim.analysis.basin import free_mask, settle, unsettled, window_distance
from neurosim.cli import main


def test_window_distance_by_hand():
    # {(0,0)} against {(3,4), (6,8)}: from a, nearest 5; from b, 5 and 10 -> mean 7.5; (5 + 7.5) / 2
    assert window_distance(np.array([[0.0, 0.0]]), np.array([[3.0, 4.0], [6.0, 8.0]])) == pytest.approx(6.25)


def test_unsettled_compares_the_two_halves_of_a_window():
    windows = np.array([
        [[0, 0], [1, 0], [0, 0], [1, 0]],        # a cycle of period 2: both halves {(0,0), (1,0)}: distance 0
        [[0, 0], [0, 0], [10, 0], [10, 0]],      # on its way: halves {(0,0)} and {(10,0)}: distance 10
    ], dtype=float)
    assert unsettled(windows, 5.0).tolist() == [False, True]
    assert unsettled(windows, 20.0).tolist() == [False, False]   # 10 < 20: settled at that tolerance
    assert unsettled(windows[:, :1], 5.0).tolist() == [False, False]   # one point a window: no halves


class Scripted:
    """Engine and device at once, a start's path set by its start's x: x = 0 drifts 0.01 px a tick,
    x = 1 runs 1 px a tick up to x = 25. Counts the robot-ticks it is stepped."""

    robot_ticks = 0

    def reset(self, batch, poses):
        self.n, self.kind = 0, np.asarray(poses)[:, 0]

    def step(self):
        self.n += 1
        self.robot_ticks += len(self.kind)

    def pose(self):
        x = np.where(self.kind == 0, 0.01 * self.n, min(self.n, 25))
        return np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)


def test_settle_runs_unsettled_starts_on_until_they_settle():
    eng, poses = Scripted(), np.array([[0.0, 0, 0], [1.0, 0, 0]])
    # steps 20, window 10: ticks 11..20 kept, every 5th -> ticks 11 and 16
    w = settle(eng, eng, poses, steps=20, window=10)
    assert w[:, :, 0] == pytest.approx(np.array([[0.11, 0.16], [11, 16]])) and eng.n == 20
    # start 1's halves 11 | 16 are 5 apart (> 1): run on 10 ticks -> ticks 21, 26: x 21 | 25, 4 apart,
    # still unsettled; 10 more -> ticks 31, 36: 25 | 25, settled, and the run stops there (40 ticks,
    # not 20 + 5 x 10). Start 0's halves are 0.05 apart: settled, its first window is kept.
    w = settle(eng, eng, poses, steps=20, window=10, extend=5, tol=1.0)
    assert w[:, :, 0] == pytest.approx(np.array([[0.11, 0.16], [25, 25]])) and eng.n == 40
    # at most `extend` windows: with 1, start 1 keeps the window of ticks 21..30
    w = settle(eng, eng, poses, steps=20, window=10, extend=1, tol=1.0)
    assert w[:, :, 0] == pytest.approx(np.array([[0.11, 0.16], [21, 25]])) and eng.n == 30


@pytest.mark.parametrize("overhead, robot_ticks", [(0, 240), (32, 400)])
def test_a_run_on_takes_the_cheaper_path_with_the_same_windows(monkeypatch, overhead, robot_ticks):
    # 9 settled starts and 1 unsettled, which settles after two run-ons. Counting robot-ticks alone
    # (TICK_OVERHEAD 0): going on with all 10 costs 10 x 10 a window, running start 9 alone again
    # 30: alone; it is then the one start the engine holds, and going on with it costs 10 against 40
    # to run it again from its start: it goes on. 20 x 10 + 30 + 10 = 240 robot-ticks instead of
    # 400. With a tick's fixed cost of 32 starts, 10 x (10 + 32) < 30 x (1 + 32): all go on, twice
    # (400). Either way start 9 ends with the window of ticks 31 and 36 (25 | 25).
    import neurosim.analysis.basin as basin
    monkeypatch.setattr(basin, "TICK_OVERHEAD", overhead)
    poses = np.array([[0.0, 0, 0]] * 9 + [[1.0, 0, 0]])
    eng = Scripted()
    w = settle(eng, eng, poses, steps=20, window=10, extend=5, tol=1.0)
    assert w[:, :, 0] == pytest.approx(np.array([[0.11, 0.16]] * 9 + [[25, 25]]))
    assert eng.robot_ticks == robot_ticks


# -- the run directory it is given ------------------------------------------------------------------
ROOT = Path(__file__).resolve().parents[2]
NET2D = ROOT / "scripts" / "perac_2d.yaml"
BASIN = ("--grid", 2, "--headings", 1, "--steps", 4, "--quiet")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A 5-tick run of perac_2d (a run directory to analyse; copy it to change it)."""
    out = tmp_path_factory.mktemp("basin") / "run"
    assert main(["run", str(NET2D), "--steps", "5", "--quiet", "--out", str(out)]) == 0
    return out


def point_route_world(tmp_path: Path) -> Path:
    """arena_loop.yaml with a route of length 0, its points all the same."""
    text = (ROOT / "robots" / "worlds" / "arena_loop.yaml").read_text()
    path = tmp_path / "point.yaml"
    path.write_text(re.sub(r"(?m)^  points: .*$", "  points: [[50, 50], [50, 50], [50, 50]]", text))
    return path


@pytest.mark.parametrize("text, message", [
    ("[]", "inputs.json: error: expected an object with a list of files per device, got a list"),
    ('{"world": 5}', "inputs.json: error: 'world': expected a list of files, each with the strings role, copy"),
    ('{"world": [{"role": "world", "copy": "../../etc/passwd", "original": "/etc/passwd", "sha256": "0"}]}',
     "inputs.json: error: 'world': the copy '../../etc/passwd' is not under the run's inputs/"),
    ('{"world": ', "inputs.json:1:11: error: not JSON: Expecting value"),
    ("[" * 5000 + "]" * 5000, "inputs.json: error: not a run's JSON: nested too deep"),
    (None, "inputs.json: error: cannot read it: not a regular file"),
], ids=["a list", "a number of files", "a copy outside", "cut", "nested too deep", "a FIFO"])
def test_a_bad_inputs_json_is_an_error_naming_it(run_dir, tmp_path, cli, text, message):
    run = shutil.copytree(run_dir, tmp_path / "run")
    if text is None:
        (run / "inputs.json").unlink()
        os.mkfifo(run / "inputs.json")                       # reading it would wait for a writer
    else:
        (run / "inputs.json").write_text(text)
    status, _, err = cli("basin", run, *BASIN)
    assert status == 2 and message in err, err


def test_an_incomplete_run_is_analysed_with_a_warning(run_dir, tmp_path, cli):
    run = shutil.copytree(run_dir, tmp_path / "run")
    (run / "metrics.json").unlink()
    status, _, err = cli("basin", run, *BASIN)
    assert status == 0 and f"warning: {run} has no metrics.json: an incomplete run" in err, err
    (run / "metrics.json").write_text("garbage")
    status, _, err = cli("basin", run, *BASIN)
    assert status == 0 and f"warning: {run / 'metrics.json'}:1:1: not JSON: Expecting value: the run may be " \
                           "incomplete" in err, err


def test_a_ctrl_c_while_basin_json_is_written_still_writes_basin_png(run_dir, tmp_path, cli, monkeypatch):
    """basin.json and basin.png are one result: a Ctrl-C between them (here, as basin.json is written)
    acts once both are written, not leaving an earlier analysis's basin.png beside the new basin.json."""
    import signal

    run = shutil.copytree(run_dir, tmp_path / "run")
    assert cli("basin", run, *BASIN)[0] == 0
    (run / "basin.png").write_bytes(b"an earlier analysis's figure")
    real = basin.write_text

    def write_and_interrupt(path, text):
        os.kill(os.getpid(), signal.SIGINT)
        return real(path, text)
    monkeypatch.setattr(basin, "write_text", write_and_interrupt)
    status, _, err = cli("basin", run, *BASIN)
    assert status == 130 and "interrupted" in err, err
    assert (run / "basin.png").read_bytes().startswith(b"\x89PNG")        # the new figure, with the new JSON
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handler is back


def test_free_mask_drops_starts_within_an_objects_circle_by_hand():
    # a 2 x 2 box at (5, 5): its bounding circle has radius sqrt(2) = 1.414, plus half the 0.3 m robot
    summary = {"robot_width": 0.3, "objects": [{"position": [5.0, 5.0], "size": [2.0, 2.0, 1.0]}]}
    poses = np.array([[5.0, 5.0, 0], [6.5, 5.0, 0], [6.6, 5.0, 0], [5.0, 3.4, 0], [9.0, 9.0, 0]])
    # distances 0, 1.5 (< 1.564), 1.6 (> 1.564), 1.6, 5.66
    assert free_mask(poses, summary).tolist() == [False, False, True, True, True]
    assert free_mask(poses, {}).all()


def test_a_grid_whose_every_start_is_inside_an_object_exits_2(run_dir, cli, monkeypatch):
    monkeypatch.setattr(basin, "free_mask", lambda poses, summary: np.zeros(len(poses), dtype=bool))
    status, out, err = cli("basin", run_dir, *BASIN)
    assert status == 2 and "'--grid': every start of the 2 x 2 grid lies inside an object of the world" in err, err
    assert "Traceback" not in err


def test_a_target_that_does_not_exist(tmp_path, cli):
    status, _, err = cli("basin", tmp_path / "nothere", *BASIN)
    assert status == 2 and f"error: no such run directory or network file: {tmp_path / 'nothere'}" in err, err


def test_a_route_of_no_length_is_refused_in_the_world_file(run_dir, tmp_path, cli):
    world = point_route_world(tmp_path)
    status, _, err = cli("basin", run_dir, "--world", world, *BASIN)
    assert status == 2 and f"{world}:29:22: error: 'route.points.1': route.points.1 [50, 50] repeats the point " \
                           "before it: a route has no two equal consecutive points" in err, err


def test_a_network_yaml_edited_since_the_run_is_analysed_with_a_warning(run_dir, tmp_path, cli):
    run = shutil.copytree(run_dir, tmp_path / "run")
    status, _, err = cli("basin", run, *BASIN)
    assert status == 0 and "was edited since the run" not in err, err
    text = (run / "network.yaml").read_text()
    (run / "network.yaml").write_text(text.replace("seed: ", "seed: 1", 1))   # another seed, same hash line
    status, _, err = cli("basin", run, *BASIN)
    assert status == 0 and f"warning: {run / 'network.yaml'} was edited since the run (its first line says " in err, err


def test_a_basin_of_one_tick_classifies_each_start_on_its_one_position(run_dir, tmp_path, cli):
    """--steps 1: the default window (half the steps) was 0 ticks, an empty window whose distances
    raised a numpy ValueError traceback; it is the start's one position."""
    status, _, err = cli("basin", run_dir, "--grid", "2", "--headings", "1", "--steps", "1", "--out", tmp_path)
    assert status == 0 and "Traceback" not in err, err
    data = json.loads((tmp_path / "basin.json").read_text())
    assert data["window"] == 1 and data["starts"] == 4 and sum(data["counts"].values()) == 4
    assert (tmp_path / "basin.png").read_bytes().startswith(b"\x89PNG")
