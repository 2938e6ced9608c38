"""Hostile inputs, one kind of mistake each (docs/reliability.md): numbers (NaN, infinity, quoted
or boolean integers, sizes too large to allocate, bad flags), text (not UTF-8, control
characters, alias bombs), weights files, output paths, run directories' copies of their worlds.
Each must give ``file:line:col: error:`` (or the option's name) and exit status 2, no traceback.
"""
from __future__ import annotations

import io
import contextlib
import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from neurosim import limits
from neurosim.cli import main
from neurosim.errors import NetworkError
from neurosim.loader import load_network
from neurosim.run import Run

ROOT = Path(__file__).resolve().parents[1]
NET2D = ROOT / "scripts" / "perac_2d.yaml"
NETNAV = ROOT / "scripts" / "perac_nav.yaml"
WORLD = ROOT / "robots" / "worlds" / "arena_loop.yaml"

SMALL = """\
name: small
groups:
  a: {type: constant, value: [1, 2]}
  b: {type: neurons, size: 2}
  c: {type: neurons, size: 3}
links:
  - {from: a, to: b}
  - {from: b, to: c, kind: one_to_all, init: {dist: normal, std: 0.1}}
"""


def run_cli(*args):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main([str(a) for a in args])
        except SystemExit as exc:
            status = exc.code
    return status, out.getvalue(), err.getvalue()


def write(tmp_path, text, name="net.yaml", encoding="utf-8"):
    p = tmp_path / name
    p.write_bytes(text.encode(encoding) if isinstance(text, str) else text)
    return p


def error_of(tmp_path, text, **kw):
    with pytest.raises(NetworkError) as info:
        load_network(write(tmp_path, text, **kw))
    return info.value


# -- numbers ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("old, new, key, line", [
    ("size: 2}", "size: .nan}", "size", 4),                        # an integer parameter
    ("std: 0.1}", "std: .inf}", "init.std", 8),                     # a link's init
    ("value: [1, 2]", "value: [1, -.inf]", "value.1", 3),            # an item of a list
])
def test_nan_and_infinity_are_refused_where_they_are(tmp_path, old, new, key, line):
    e = error_of(tmp_path, SMALL.replace(old, new))
    assert (e.key, e.loc.line) == (key, line), str(e)


@pytest.mark.parametrize("dt", [".nan", ".inf", "-.inf"])
def test_dt_must_be_finite(tmp_path, dt):
    e = error_of(tmp_path, f"dt: {dt}\n" + SMALL)
    assert (e.key, e.loc.line) == ("dt", 1)


def test_world_file_nan_is_refused_with_the_world_files_line(tmp_path):
    world = write(tmp_path, WORLD.read_text().replace("size: [", "size: [.nan, ", 1).replace(", 400]", "]", 1),
                  "world.yaml")
    status, _, err = run_cli("check", NET2D, "--world", world)
    assert status == 2 and err.startswith(f"{world}:3:") and "finite number" in err, err


@pytest.mark.parametrize("value, expected", [('"2"', "valid integer"), ("true", "valid integer"),
                                             ("2.0", "valid integer")])
def test_an_integer_is_an_integer(tmp_path, value, expected):
    """A quoted number, a boolean or a float is not an integer (as the JSON Schema says)."""
    e = error_of(tmp_path, SMALL.replace("b: {type: neurons, size: 2}", f"b: {{type: neurons, size: {value}}}"))
    assert (e.key, e.loc.line, e.loc.col) == ("size", 4, 22) and expected in e.message, str(e)


def test_size_true_points_at_the_groups_own_key(tmp_path):
    """Not at the link whose shapes would not fit 20 lines later, as when `true` was taken for 1."""
    e = error_of(tmp_path, SMALL.replace("c: {type: neurons, size: 3}", "c: {type: neurons, size: true}"))
    assert (e.key, e.loc.line) == ("size", 5)


def test_a_quoted_number_is_not_a_number_nor_yes_a_boolean(tmp_path):
    assert "valid number" in error_of(tmp_path, SMALL.replace("std: 0.1", 'std: "0.1"')).message
    e = error_of(tmp_path, SMALL.replace("init: {dist: normal, std: 0.1}", "learn: 'yes'"))
    assert e.key == "learn" and "valid boolean" in e.message


# values within the old ranges whose arithmetic overflowed (a traceback at build or at tick 0)
@pytest.mark.parametrize("text, key", [
    ("f: {type: neural_field, size: 4, sigma_exc: 1e200}", "sigma_exc"),       # ring_kernel: sigma ** 2
    ("f: {type: neural_field, size: 4, sigma_inh: 1e200}", "sigma_inh"),
    ("c: {type: population_code, size: 5, sigma: 1e200}", "sigma"),
    ("t: {type: teacher, strategy: human_model, reaction_jitter: 9223372036854775808}", "reaction_jitter"),
    ("t: {type: teacher, strategy: human_model, reaction_ticks: 9223372036854775808}", "reaction_ticks"),
    ("t: {type: teacher, strategy: human_model, demo_ticks: 9223372036854775808}", "demo_ticks"),
    ("t: {type: teacher, strategy: human_model, observe_ticks: 9223372036854775808}", "observe_ticks"),
    ("v: {type: log_polar_views, radius: 1e308}", "radius"),                   # int(np.ceil(radius + ...))
    ("v: {type: log_polar_views, smooth: 1e308}", "smooth"),                   # cv2.GaussianBlur
    ("v: {type: log_polar_views, size: [1, 100000]}", "size"),                 # cv2.remap: < SHRT_MAX
    ("p: {type: points_of_interest, radius: 1e200}", "radius"),                # radius ** 2
    ("n: {type: neurons, size: 5}\nlinks:\n  - {from: a, to: n, kind: one_to_neighborhood, sigma: 1e308}",
     "sigma"),                                                                 # math.ceil(3 * sigma)
])
def test_a_huge_parameter_is_refused_at_its_key(tmp_path, text, key):
    net = write(tmp_path, f"groups:\n  a: {{type: constant, size: 5}}\n  {text}\n")
    status, _, err = run_cli("check", net)
    line = 3 + text.count("\n")
    assert status == 2 and err.startswith(f"{net}:{line}:") and f"'{key}'" in err and "Traceback" not in err, err


def test_the_shipped_networks_and_worlds_still_load():
    for net in sorted((ROOT / "scripts").glob("*.yaml")):
        load_network(net)
    from neurosim.devices.arena2d import read_world as read_2d
    from neurosim.devices.pybullet_robot.schema import read_world as read_pb
    for world in sorted((ROOT / "robots" / "worlds").glob("*.yaml")):
        (read_pb if "type: pybullet" in world.read_text() else read_2d)(world)


def test_a_network_too_large_to_allocate_is_refused_at_its_line(tmp_path):
    for size, line, expected in ((10 ** 9, 8, "its weights (1000000000, 2) would take 14.9 GB"),
                                 (3 * 10 ** 8, 8, "its weights (300000000, 2) would take 4.5 GB")):
        with pytest.raises(NetworkError) as info:
            load_network_and_build(write(tmp_path, SMALL.replace("size: 3}", f"size: {size}}}")))
        e = info.value
        assert e.loc.line == line and expected in e.message and "limit of 4.0 GB" in e.message, str(e)
    net = write(tmp_path, SMALL.replace("  c: {", "  s: {type: signal, waveform: sine, size: 600000000}\n  c: {"))
    status, _, err = run_cli("check", net)                          # s's outputs: 600e6 x 8 B = 4.5 GB
    assert status == 2 and err.startswith(f"{net}:5:") and "the largest part: group 's'" in err, err


def test_delay_buffers_count_in_the_memory(tmp_path):
    """A delay of k ticks holds k copies of its source's output: 10^8 was OOM-killed, 10^5 was
    counted as nothing by `check`."""
    from neurosim.engine import Engine

    def delayed(k):
        return write(tmp_path, SMALL.replace("- {from: a, to: b}", f"- {{from: a, to: b, delay: {k}}}"))
    with pytest.raises(NetworkError) as info:
        load_network_and_build(delayed(10 ** 8))
    e = info.value
    assert e.loc.line == 7 and "the largest part: a.out->b.input" in e.message and "limit of 4.0 GB" in e.message, str(e)
    one, many = (Engine(load_network(delayed(k))).memory() for k in (1, 1001))
    assert many - one >= 1000 * (2 * 8 + 100)          # 1000 more arrays (1, 2), with their headers


def test_the_memory_limit_can_be_raised_or_lowered(tmp_path, monkeypatch):
    net = write(tmp_path, SMALL.replace("size: 3}", "size: 1000}"))   # W (1000, 2): 16000 B
    monkeypatch.setenv(limits.ENV, "10K")
    with pytest.raises(NetworkError, match=r"would take 15.6 KB, more than the limit of 10.0 KB"):
        load_network_and_build(net)
    status, out, err = run_cli("--max-memory", "1M", "check", net)
    assert status == 0 and "(limit 1.0 MB, --max-memory)" in out, err
    status, _, err = run_cli("--max-memory", "lots", "check", net)
    assert status == 2 and "--max-memory: not a size: 'lots'" in err
    assert [limits.parse_size(s) for s in ("2G", "512M", "1000", "1.5K")] == [2 << 30, 512 << 20, 1000, 1536]
    for bad in ("banana", "-5", "0"):                       # was ignored (the default 4 GB) without a word
        monkeypatch.setenv(limits.ENV, bad)
        status, _, err = run_cli("check", net)
        assert status == 2 and err.startswith(f"{limits.ENV}: error: not a size: '{bad}'"), err
    monkeypatch.setenv(limits.ENV, "99999999999999999999999999T")   # setrlimit's OverflowError, before
    status, _, err = run_cli("check", net)
    assert status == 2 and "is more than this system can address (at most 4194304T)" in err, err


def load_network_and_build(path):
    from neurosim.engine import Engine
    Engine(load_network(path)).close()


@pytest.mark.parametrize("flag, value, expected", [
    ("--steps", "-5", "an integer >= 0"), ("--steps", "1.5", "an integer >= 0"), ("--laps", "nan", "finite"),
    ("--laps", "inf", "finite"), ("--laps", "-1", ">= 0"), ("--seed", "-1", "an integer >= 0"),
])
def test_bad_flags_exit_2_with_the_flag_named(tmp_path, flag, value, expected):
    status, _, err = run_cli("run", write(tmp_path, SMALL), flag, value, "--out", tmp_path / "run")
    assert status == 2 and f"argument {flag}: expected" in err and expected in err, err
    assert not (tmp_path / "run").exists()


def test_bad_field_arguments_exit_2(tmp_path):
    for flag, value in (("--offsets", "1,x"), ("--offsets", "0"), ("--offsets", "nan"), ("--spacing", "-1"),
                        ("--ticks", "0")):
        status, _, err = run_cli("field", tmp_path, flag, value)
        assert status == 2 and f"argument {flag}: expected" in err, (flag, value, err)
    status, _, err = run_cli("field", tmp_path)                       # not a run directory
    assert status == 2 and "network.yaml is missing" in err and "Traceback" not in err


def test_bad_basin_and_experiment_counts_exit_2(tmp_path):
    assert run_cli("basin", tmp_path, "--grid", "0")[0] == 2
    assert run_cli("experiment", "teachers", NET2D, "--out", tmp_path, "--seeds", "-3")[0] == 2


# -- text -------------------------------------------------------------------------------------------
def test_a_file_that_is_not_utf8_names_its_line_and_byte(tmp_path):
    e = error_of(tmp_path, SMALL.replace("name: small", "name: sm\xe9ll"), encoding="latin-1")
    assert (e.loc.line, e.loc.col) == (1, 9) and "not UTF-8" in e.message and "0xe9" in e.message


def test_a_control_character_names_its_line(tmp_path):
    e = error_of(tmp_path, SMALL.replace("b: {type", "b: {\x07type"))
    assert (e.loc.line, e.loc.col) == (4, 7) and "U+0007" in e.message


def test_an_alias_bomb_is_refused_quickly(tmp_path):
    bomb = "description: &z\n" + "".join(
        f"  - &{c} [{', '.join([f'*{p}'] * 9) if p else ', '.join(['lol'] * 9)}]\n"
        for p, c in zip([None, "a", "b", "c", "d", "e", "f", "g"], "abcdefgh"))
    t0 = time.perf_counter()
    e = error_of(tmp_path, bomb + SMALL)
    assert time.perf_counter() - t0 < 2.0
    assert "alias bomb" in e.message and e.loc.line > 1


def test_a_recursive_alias_is_refused(tmp_path):
    assert "recursive" in error_of(tmp_path, "description: &a [1, *a]\n" + SMALL).message


def test_a_signal_file_with_nan_or_strings_is_refused(tmp_path):
    np.save(tmp_path / "sig.npy", np.array([1.0, np.nan]))
    np.save(tmp_path / "txt.npy", np.array(["a", "b"]))
    for name, expected in (("sig.npy", "NaN"), ("txt.npy", "cannot read signal file")):
        net = write(tmp_path, f"groups:\n  s: {{type: signal, file: {name}}}\n")
        status, _, err = run_cli("check", net)
        assert status == 2 and err.startswith(f"{net}:2:") and expected in err, err


# -- files that are not files -----------------------------------------------------------------------
@contextlib.contextmanager
def within(seconds: int):
    """Fail (rather than hang the suite) when the block blocks longer than ``seconds``."""
    def alarm(*_):
        raise TimeoutError(f"blocked more than {seconds} s")
    previous = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def test_a_device_a_fifo_or_a_huge_file_is_refused_before_it_is_read(tmp_path, trained):
    """/dev/zero was read until the OOM killer came, a FIFO blocked for ever (as a network file, a
    weights file, a signal or init file); an 8 MB limit on YAML text, the memory limit on data."""
    fifo = tmp_path / "f.yaml"
    os.mkfifo(fifo)
    huge = tmp_path / "huge.yaml"
    with open(huge, "wb") as f:
        f.truncate(9 * 1024 ** 2)                                    # sparse: nothing is written
    with within(20):
        for path, expected in (("/dev/zero", "not a regular file"), (fifo, "not a regular file"),
                               (tmp_path, "not a regular file"), (huge, "the file has 9.0 MB, more than the 8.0 MB allowed for a YAML file")):
            status, _, err = run_cli("check", path)
            assert status == 2 and err.startswith(f"{path}: error: cannot read file: {expected}"), err
        net, _ = trained
        for path in ("/dev/zero", fifo):
            status, _, err = run_cli("run", net, "--load", path, "--out", tmp_path / "run", "--quiet")
            assert status == 2 and err.startswith(f"{path}: error:") and "not a regular file" in err, err
            assert not (tmp_path / "run").exists()
            for group in (f"s: {{type: signal, file: {path}}}",
                          f"s: {{type: constant, value: [1.0]}}\n  a: {{type: neurons, size: 1}}\n"
                          f"links:\n  - {{from: s, to: a, kind: one_to_all, init: {{file: {path}}}}}"):
                status, _, err = run_cli("check", write(tmp_path, f"groups:\n  {group}\n"))
                assert status == 2 and "not a regular file" in err and "Traceback" not in err, err


@pytest.mark.skipif(not os.access("/proc/kmsg", os.R_OK), reason="/proc/kmsg is not readable here")
def test_a_regular_file_that_waits_for_data_is_refused(tmp_path):
    """/proc/kmsg is a regular file of size 0 whose read waits for the next kernel message: `check`
    hung on it, directly or as an include."""
    with within(20):
        status, _, err = run_cli("check", "/proc/kmsg")
        assert status == 2 and err.startswith("/proc/kmsg: error: cannot read file: the file waits for data"), err
        net = write(tmp_path, "include:\n  - {file: /proc/kmsg, prefix: k}\ngroups: {}\n")
        status, _, err = run_cli("check", net)
        assert status == 2 and "the file waits for data" in err and "Traceback" not in err, err


# -- weights files ----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    d = tmp_path_factory.mktemp("trained")
    net = write(d, SMALL)
    Run(load_network(net), out=d / "run", steps=3, quiet=True).execute()
    return net, d / "run" / "weights.npz"


def _bad_weights(kind: str, good: Path, tmp_path: Path) -> Path:
    raw = good.read_bytes()
    with np.load(good) as f:
        state = {k: f[k] for k in f.files}
    p = tmp_path / f"{kind}.npz"
    if kind == "truncated":
        p.write_bytes(raw[: len(raw) // 2])
    elif kind == "crc":
        i = raw.index(b"\x93NUMPY") + 130               # inside the first array's data (after its header)
        p.write_bytes(raw[:i] + bytes([raw[i] ^ 0xFF]) + raw[i + 1:])
    elif kind == "npy":
        p = tmp_path / "w.npy"
        np.save(p, next(v for k, v in state.items() if k.startswith("link:")))
    elif kind == "strings":
        np.savez(p, **{k: v.astype(str) if k.startswith("link:") else v for k, v in state.items()})
    elif kind == "nan":
        np.savez(p, **{k: v * np.nan if k.startswith("link:") else v for k, v in state.items()})
    elif kind == "longdouble":                          # finite as a long double, infinite as a float64
        np.savez(p, **{k: v.astype(np.longdouble) + np.longdouble("1e4000") if k.startswith("link:") else v
                       for k, v in state.items()})
    elif kind == "names":
        np.savez(p, **{k.replace("link:", "lnk:"): v for k, v in state.items()})
    elif kind == "shapes":
        np.savez(p, **{k: v[:1] if k.startswith("link:") else v for k, v in state.items()})
    elif kind == "empty":
        p.write_bytes(b"")
    return p


@pytest.mark.parametrize("kind, expected", [
    ("truncated", "truncated or corrupt"), ("crc", "Bad CRC-32"), ("npy", "a single .npy array"),
    ("strings", "weights must be numbers"), ("nan", "NaN"), ("longdouble", "NaN or infinite values (as 64-bit"),
    ("names", "do not fit this network"),
    ("shapes", "has shape (1, 2), expected (3, 2)"), ("empty", "truncated or corrupt"),
])
def test_a_bad_weights_file_exits_2_naming_it(trained, tmp_path, kind, expected):
    net, good = trained
    bad = _bad_weights(kind, good, tmp_path)
    status, _, err = run_cli("run", net, "--load", bad, "--out", tmp_path / "run", "--quiet")
    assert status == 2 and err.startswith(f"{bad}: error:") and expected in err, err
    assert not (tmp_path / "run").exists()                                   # nothing written


def test_weights_say_what_they_were_trained_on_and_warn_on_another_world(tmp_path, capsys):
    world = write(tmp_path, WORLD.read_text(), "world.yaml")
    out = tmp_path / "run"
    assert run_cli("run", NET2D, "--world", world, "--steps", "5", "--quiet", "--out", out)[0] == 0
    with np.load(out / "weights.npz", allow_pickle=False) as f:
        assert str(f["meta:device:world:world"]) == json.loads((out / "inputs.json").read_text())["world"][0]["sha256"]
    moved = WORLD.read_text().replace("[190, 0]", "[200, 0]")                  # the same landmarks, one moved
    assert moved != WORLD.read_text()
    world.write_text(moved)
    status, _, err = run_cli("run", NET2D, "--world", world, "--steps", "2", "--quiet", "--load",
                             out / "weights.npz", "--out", tmp_path / "again")
    assert status == 0 and "warning:" in err and "trained on another world file" in err, err
    assert "the same shapes, another world" in err                           # the layout changed
    world.write_text(WORLD.read_text() + "# a comment\n")                    # the same layout
    status, _, err = run_cli("run", NET2D, "--world", world, "--steps", "2", "--quiet", "--load",
                             out / "weights.npz", "--out", tmp_path / "third")
    assert status == 0 and "the same layout" in err, err


# -- run directories and other commands --------------------------------------------------------------
def test_every_file_of_a_run_directory_is_0644_and_no_temporary_is_left(tmp_path):
    out = tmp_path / "run"
    assert run_cli("run", NET2D, "--steps", "5", "--quiet", "--out", out)[0] == 0
    files = [p for p in out.rglob("*") if p.is_file()]
    assert {p.name for p in files} >= {"weights.npz", "record.npz", "metrics.json", "network.yaml",
                                       "trajectory.png", "inputs.json", "arena_loop.yaml"}
    assert all(stat.S_IMODE(p.stat().st_mode) == 0o644 for p in files)
    assert not [p for p in files if ".tmp" in p.name]


def test_basin_uses_the_runs_copy_of_its_world_and_warns_when_the_original_changed(tmp_path):
    world = write(tmp_path, WORLD.read_text(), "world.yaml")
    out = tmp_path / "run"
    assert run_cli("run", NET2D, "--world", world, "--steps", "5", "--quiet", "--out", out)[0] == 0
    world.write_text(WORLD.read_text().replace("size: [", "size: [9", 1))   # the arena is now much wider
    status, _, err = run_cli("basin", out, "--grid", "2", "--headings", "1", "--steps", "4")
    assert status == 0 and "has changed since the run; using the run's copy" in err, err
    basin = json.loads((out / "basin.json").read_text())
    assert basin["starts"] == 4
    (out / "inputs" / "world" / "worlds" / "world.yaml").write_text("type: arena2d\n")
    status, _, err = run_cli("basin", out, "--grid", "2", "--headings", "1", "--steps", "4")
    assert status == 2 and "was modified" in err


def _robot_run(tmp_path, robot_file: str) -> Path:
    """A 5-tick PyBullet run (scripts/perac_nav.yaml, the small room) whose world, in worlds/, names
    ``robot_file``; the run directory."""
    pytest.importorskip("pybullet")
    from tests.conftest import small_world
    world = tmp_path / "worlds" / "w.yaml"
    world.parent.mkdir()
    world.write_text(small_world(tmp_path).read_text().replace("file: koala.yaml", f"file: {robot_file}"))
    out = tmp_path / "run"
    assert run_cli("run", NETNAV, "--world", world, "--steps", "5", "--quiet", "--out", out)[0] == 0
    return out


ANALYSES = [("basin", "--grid", "2", "--headings", "1", "--steps", "3"), ("field", "--ticks", "1", "--offsets", "0.1")]


@pytest.mark.parametrize("analysis", ANALYSES, ids=["basin", "field"])
def test_a_runs_robot_file_in_a_subfolder_is_read_from_its_copy(tmp_path, analysis):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "k2.yaml").write_text((ROOT / "robots" / "koala.yaml").read_text())
    out = _robot_run(tmp_path, "sub/k2.yaml")
    status, _, err = run_cli(analysis[0], out, *analysis[1:])
    assert status == 0 and "warning" not in err, err


@pytest.mark.parametrize("analysis", ANALYSES, ids=["basin", "field"])
def test_a_runs_absolute_robot_file_changed_since_is_read_from_its_copy(tmp_path, analysis):
    robot = tmp_path / "elsewhere" / "k2.yaml"
    robot.parent.mkdir()
    robot.write_text((ROOT / "robots" / "koala.yaml").read_text())
    out = _robot_run(tmp_path, str(robot))
    robot.write_text(robot.read_text() + "bogus_key: 1\n")          # the original no longer loads
    status, _, err = run_cli(analysis[0], out, *analysis[1:])
    assert status == 0 and "has changed since the run; using the run's copy" in err, err
    files = json.loads((out / "inputs.json").read_text())["robot"]
    copy = out / next(f["copy"] for f in files if f["role"] == "robot")
    copy.write_text(copy.read_text() + "# modified\n")
    status, _, err = run_cli(analysis[0], out, *analysis[1:])
    assert status == 2 and "was modified" in err and "Traceback" not in err, err


def test_a_robot_file_given_to_the_device_that_is_not_there_exits_2(tmp_path):
    pytest.importorskip("pybullet")
    status, _, err = run_cli("run", NETNAV, "--set", f"devices.robot.robot_file={tmp_path / 'no.yaml'}",
                             "--steps", "1", "--quiet", "--out", tmp_path / "run")
    assert status == 2 and f"'robot_file': device 'robot': robot file not found ({tmp_path / 'no.yaml'})" in err, err


@pytest.mark.parametrize("args", [
    ("schema", "-o", "{f}/schema.json"), ("graph", str(NET2D), "-o", "{f}/net.dot"),
    ("run", str(NET2D), "--steps", "1", "--out", "{f}/run"),
])
def test_an_output_under_a_regular_file_exits_2(tmp_path, args):
    f = tmp_path / "file"
    f.write_text("")
    status, _, err = run_cli(*[a.format(f=f) for a in args])
    assert status == 2 and f"{f} is a file, not a directory" in err, err


@pytest.mark.parametrize("args", [
    ("schema", "-o", "{link}/schema.json"), ("run", str(NET2D), "--steps", "1", "--out", "{link}"),
    ("run", str(NET2D), "--steps", "1", "--out", "{link}/run"),
])
def test_an_output_through_a_dangling_link_exits_2_naming_it(tmp_path, args):
    """Before: "File exists" (exit 2 for --out, 1 for -o), which names neither the link nor its target."""
    link = tmp_path / "link"
    link.symlink_to(tmp_path / "gone")
    status, _, err = run_cli(*[a.format(link=link) for a in args])
    assert status == 2 and f"{link} is a symbolic link to {tmp_path / 'gone'}, which does not exist" in err, err
    assert not (tmp_path / "gone").exists()


def test_an_existing_output_directory_where_no_file_can_be_made_exits_2_before_anything_runs(tmp_path, monkeypatch):
    """A read-only file system (here: a directory where making a file fails, as root can write anywhere
    else), /proc: refused at --out, not once the run has ticked or the basin been computed (before: the
    run ran and then failed at every file; basin failed naming its temporary file)."""
    from neurosim import fileio

    out = tmp_path / "readonly"
    out.mkdir()
    real = fileio._can_create
    monkeypatch.setattr(fileio, "_can_create", lambda d: Path(d) != out and real(d))
    status, _, err = run_cli("run", NET2D, "--steps", "3", "--quiet", "--out", out)
    assert status == 2 and err == f"--out: error: cannot write into the run directory {out}: it is not writable\n"
    assert not any(out.iterdir())
    if os.path.isdir("/proc"):
        Run(load_network(NET2D), out=tmp_path / "run", steps=3, quiet=True).execute()
        status, _, err = run_cli("basin", tmp_path / "run", "--grid", "2", "--headings", "1", "--steps", "2",
                                 "--quiet", "--out", "/proc")
        assert status == 2 and "--out: error: cannot write into the directory /proc: it is not writable" in err, err


def test_schema_into_a_closed_pipe_ends_without_a_traceback(tmp_path):
    proc = subprocess.run(f"{sys.executable} -m neurosim.cli schema | head -c 10", shell=True, cwd=ROOT,
                          capture_output=True, text=True, timeout=120, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert proc.stdout.startswith("{") and "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr


def test_a_command_started_with_its_stdout_closed_runs_without_a_traceback(tmp_path):
    """``neurosim run ... >&-``: the run is made and the command ends with 0 (before: an AttributeError
    traceback, exit status 1, at the last flush of the missing sys.stdout)."""
    out = tmp_path / "run"
    proc = subprocess.run(f"{sys.executable} -m neurosim.cli run {NET2D} --steps 5 --quiet --out {out} >&- <&-",
                          shell=True, cwd=ROOT, stderr=subprocess.PIPE, text=True, timeout=120,
                          env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert json.loads((out / "metrics.json").read_text())["status"] == "finished"


@pytest.mark.parametrize("robot_file", ["{tmp}", "/dev/null"], ids=["directory", "device"])
def test_a_robot_file_that_is_not_a_regular_file_is_placed_at_the_worlds_robot_file(tmp_path, robot_file):
    pytest.importorskip("pybullet")
    from tests.conftest import small_world
    world = small_world(tmp_path)
    world.write_text(world.read_text().replace("file: koala.yaml", f"file: {robot_file.format(tmp=tmp_path)}"))
    line = next(n for n, t in enumerate(world.read_text().splitlines(), 1) if t.startswith("robot:"))
    status, _, err = run_cli("check", NETNAV, "--world", world)
    assert status == 2 and err.startswith(f"{world}:{line}:") and "'robot.file': " in err, err
    assert "not a regular file" in err and "Traceback" not in err


def test_a_device_of_inputs_json_that_the_network_lacks_is_blamed_on_inputs_json(tmp_path):
    from neurosim.rundir import input_overrides
    (tmp_path / "network.yaml").write_text("groups:\n  a: {type: constant, value: [1]}\n")
    (tmp_path / "inputs.json").write_text(json.dumps({"nosuch": []}))
    with pytest.raises(NetworkError) as e:
        input_overrides(tmp_path)
    assert str(e.value).startswith(f"{tmp_path / 'inputs.json'}: error: 'nosuch': ") and "no device" in str(e.value)


@pytest.mark.parametrize("name", ["inputs.json", "metrics.json"])
def test_a_duplicate_key_in_a_run_directorys_json_is_refused_at_its_line(tmp_path, name):
    from neurosim.rundir import read_inputs, read_metrics
    (tmp_path / name).write_text('{\n  "a": {"x": 1},\n  "b": [{"x": 1}, {"x": 2,\n  "x": 3}]\n}\n')
    with pytest.raises(NetworkError) as e:
        (read_inputs if name == "inputs.json" else read_metrics)(tmp_path)
    assert str(e.value) == f"{tmp_path / name}:4:8: error: 'x': duplicate key 'x'"


def test_signal_csv_errors_name_the_files_line_and_1_000_is_read_as_python_reads_it():
    from neurosim.groups.core import _csv_rows
    with pytest.raises(ValueError) as e:
        _csv_rows("# c\nx,y\n1,2\n\n3,4,5\n")
    assert str(e.value) == "line 5 has 3 values, line 3 has 2: every row has as many"
    assert _csv_rows("1_000,2\n3,4\n").tolist() == [[1000, 2], [3, 4]]         # numpy said "row 0"


@pytest.mark.parametrize("tail, line, key", [
    ("run:\n  phases:\n    - {name: p0, steps: 2}\n    - {name: p, laps: 2}\n", 8, "run.phases.1.laps"),
    ("record: [a]\nrun:\n  phases:\n    - {name: p, steps: 1000000000000000}\n", 5, "record"),
    ("run:\n  steps: 3\n  snapshot: {image: a}\n", 7, "run.snapshot.image"),
    ("run:\n  phases:\n    - {name: p, steps: 2, evaluate: true}\n", 7, "run.phases.0.evaluate"),
], ids=["laps", "record", "snapshot", "evaluate"])
def test_check_refuses_what_run_refuses_at_its_line(tmp_path, tail, line, key):
    """`check` said a network of laps no device counts, or of a record beyond the memory limit, was
    fine, and `run` refused it; the laps and the snapshot were refused without a line. A phase
    that evaluates the trajectory with no route to measure it against reported nothing."""
    net = write(tmp_path, "name: t\ngroups:\n  a: {type: constant, value: [1, 2]}\nlinks: []\n" + tail)
    for args in (("check", net), ("run", net, "--quiet", "--out", tmp_path / "run")):
        status, _, err = run_cli(*args)
        assert status == 2 and err.startswith(f"{net}:{line}:") and f"'{key}'" in err, err
    assert not (tmp_path / "run").exists()


def test_more_than_a_lap_of_an_open_route_is_refused_before_it_runs_for_ever(tmp_path):
    """An open route is driven once at most: a phase of 2 laps without max_steps ticked until Ctrl-C."""
    world = write(tmp_path, WORLD.read_text().replace("closed: true", "closed: false"), "open.yaml")
    net = write(tmp_path, f"devices:\n  world: {{type: arena2d, file: {world}}}\ngroups:\n"
                          "  h: {type: constant, value: [0]}\n  wheels: {type: heading_actuator, device: world}\n"
                          "links:\n  - {from: h, to: wheels}\nrun:\n  phases:\n    - {name: p, laps: 2}\n")
    for args in (("check", net), ("run", net, "--quiet", "--out", tmp_path / "run")):
        status, _, err = run_cli(*args)
        assert status == 2 and err.startswith(f"{net}:10:") and "'run.phases.0.laps'" in err, err
        assert "the device's route is open: a robot drives it once at most" in err
    status, _, err = run_cli("run", net, "--quiet", "--out", tmp_path / "run", "--laps", "1.5")
    assert status == 2 and "'--laps': phase 'p' lasts 1.5 laps" in err and not (tmp_path / "run").exists(), err
    status, _, err = run_cli("check", net, "--set", "run.phases.0.laps=1")      # one lap can be driven
    assert status == 0, err
