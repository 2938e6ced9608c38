"""The command line (neurosim.cli): check, graph, groups, schema, --version, exit status 2 on bad
input, and Ctrl-C (run directories and runs: tests/test_run.py).

Most tests call ``neurosim.cli.main`` in-process; a few run the installed console script in a
subprocess to see what a user sees (exit status, stderr, no traceback, SIGINT).
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from neurosim import __version__, registry
from neurosim.cli import main
from tests.conftest import NET, load_npz

NEUROSIM = Path(__file__).resolve().parents[1] / ".venv" / "bin" / "neurosim"


def _child_default_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)   # a background shell may have left SIGINT ignored


def command():
    return [str(NEUROSIM)] if NEUROSIM.exists() else [sys.executable, "-m", "neurosim.cli"]


@pytest.fixture
def sh(tmp_path):
    """``sh(*args) -> CompletedProcess`` of the console script, run from tmp_path."""
    def _sh(*args, timeout=60):
        return subprocess.run(command() + [str(a) for a in args], cwd=tmp_path, capture_output=True, text=True,
                              timeout=timeout, preexec_fn=_child_default_sigint)
    return _sh


# -- check, graph ---------------------------------------------------------------------------------
def test_check_prints_groups_shapes_links_and_order(cli, write):
    net = write("""
    name: checked
    groups:
      b: {type: neurons, size: 2, every: 2}
      a: {type: constant, value: [1, 2]}
      l: {type: tst_learner, size: 3}
    links:
      - {from: a, to: b}
      - {from: b, to: l, kind: one_to_all, learn: true, delay: 1}
    """)
    status, out, err = cli("check", net)
    assert status == 0, err
    lines = out.splitlines()
    assert lines[0] == "network 'checked': 3 groups, 2 links, 0 devices, dt = 1.0, seed = 0"
    assert "  a: constant -> out (2,)" in lines
    assert "  b: neurons every 2 (phase 0) -> out (2,)" in lines
    assert "  l: tst_learner -> out (3,)" in lines
    assert "  a.out -> b.input [one_to_one]" in lines
    assert "  b.out -> l.input [one_to_all W(3, 2)] (learnable, delay 1)" in lines
    assert lines[-2] == "order: a -> b -> l"
    assert lines[-1].startswith("memory: ")


@pytest.mark.parametrize("suffix", ["svg", "png", "dot"])
def test_graph_writes_a_file(cli, write, tmp_path, suffix):
    net = write(NET)
    target = tmp_path / f"x.{suffix}"
    status, out, err = cli("graph", net, "-o", target)
    assert status == 0, err
    assert target.exists() and target.stat().st_size > 0
    data = target.read_bytes()
    if suffix == "png":
        assert data.startswith(b"\x89PNG")
    elif suffix == "svg":
        assert b"<svg" in data
    else:
        text = data.decode()
        assert text.startswith('digraph "small"')
        for group in ("a", "noise", "b", "l"):
            assert f'"{group}" [label="{group}\\n' in text
        assert '"b" -> "l"' in text and "(learn)" in text


def test_graph_refuses_other_suffixes(cli, write, tmp_path):
    status, _, err = cli("graph", write(NET), "-o", tmp_path / "x.pdf")
    assert status == 2 and "error: '-o': the output must end in .svg, .png or .dot" in err
    assert not (tmp_path / "x.pdf").exists()


# -- groups, schema, version ----------------------------------------------------------------------
def test_groups_lists_every_type_with_its_parameters(cli):
    status, out, _ = cli("groups")
    assert status == 0
    assert "group types:" in out and "link kinds:" in out and "devices:" in out
    for name in ("constant", "neurons", "one_to_one", "one_to_all"):
        assert f"\n{name}: " in out
    assert "size (int, default 1, >= 1): " in out and "tst_ports: " in out


def test_groups_of_one_type(cli):
    status, out, _ = cli("groups", "neurons")
    assert status == 0
    assert out.startswith("neurons: ")
    assert "  parameters:" in out
    assert "    size (int, default 1, >= 1, <= 1000000000): " in out
    assert "    every (int | str, default 1): period in ticks" in out
    assert "    transfer (" in out and "default 'linear'" in out
    assert "  ports:\n    input (input, optional, several links)" in out
    assert "  outputs: out (default)" in out


def test_groups_of_a_type_with_ports_and_outputs(cli):
    status, out, _ = cli("groups", "tst_ports")
    assert status == 0
    assert "    size (int, default 2, >= 1, <= 100): number of neurons" in out
    assert "    gain (float, default 1.0, > 0.0): multiplies the output" in out
    assert "    a (input, required): required, one link" in out
    assert "    b (modulation, optional, several links): optional, several links" in out
    assert "  outputs: out (default), aux" in out


def test_groups_of_an_unknown_type(cli):
    status, _, err = cli("groups", "neuron")
    assert status == 2 and "no group type, link kind or device named 'neuron'" in err
    assert "did you mean 'neurons'" in err


def test_schema_is_json_with_every_type(cli, write):
    status, out, _ = cli("schema")
    assert status == 0
    schema = json.loads(out)
    assert schema["type"] == "object" and schema["additionalProperties"] is False
    assert {"groups", "links", "record", "include", "plugins", "devices", "run"} <= set(schema["properties"])
    registry.load_builtins()
    defs = schema["$defs"]
    for name in ("constant", "neurons", "tst_ports"):
        assert defs[f"group_{name}"]["properties"]["type"]["const"] == name
    for kind in ("one_to_one", "one_to_all"):
        assert defs[f"link_{kind}"]["properties"]["kind"]["const"] == kind
    # every group of a real network uses only keys its type's schema declares
    for g in yaml.safe_load(NET)["groups"].values():
        props = defs[f"group_{g['type']}"]["properties"]
        assert set(g) <= set(props)
    assert defs["group_neurons"]["properties"]["size"]["minimum"] == 1


def test_schema_to_a_file(cli, tmp_path):
    status, out, _ = cli("schema", "-o", tmp_path / "s.json")
    assert status == 0 and json.loads((tmp_path / "s.json").read_text())["title"] == "neurosim network file"


def test_version(cli, capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"neurosim {__version__}"


def test_version_from_the_console_script(sh):
    res = sh("--version")
    assert res.returncode == 0 and res.stdout.strip() == f"neurosim {__version__}"


def test_python_m_neurosim_is_the_command_line():
    res = subprocess.run([sys.executable, "-m", "neurosim", "--version"], capture_output=True, text=True, timeout=60,
                         cwd=Path(__file__).resolve().parents[1])
    assert res.returncode == 0 and res.stdout.strip() == f"neurosim {__version__}", res.stderr


# -- bad input: exit status 2, file:line:col: error:, no traceback --------------------------------
BAD = {
    "yaml syntax": ("groups:\n  a: {type: constant, value: [1, 2}\n", 2, 35),
    "top-level key": ("grups:\n  a: {type: constant}\n", 1, 1),
    "group type": ("groups:\n  a: {type: neuron}\n", 2, 7),
    "parameter": ("groups:\n  a: {type: neurons, sise: 2}\n", 2, 22),
    "wrong type": ("groups:\n  a: {type: neurons, size: two}\n", 2, 22),
    "out of range": ("groups:\n  a: {type: neurons, size: 0}\n", 2, 22),
    "missing group": ("groups:\n  a: {type: neurons}\nlinks:\n  - {from: x, to: a}\n", 4, 6),
    "missing output": ("groups:\n  a: {type: neurons}\nlinks:\n  - {from: a.ou, to: a, delay: 1}\n", 4, 6),
    "missing port": ("groups:\n  a: {type: neurons}\nlinks:\n  - {from: a, to: a, port: inp, delay: 1}\n", 4, 22),
    "required port": ("groups:\n  a: {type: constant, size: 2}\n  b: {type: tst_ports}\n", 3, 3),
    "two links": ("groups:\n  a: {type: constant, size: 2}\n  b: {type: tst_ports}\nlinks:\n"
                  "  - {from: a, to: b, port: a}\n  - {from: a, to: b, port: a}\n", 6, 5),
    "shape": ("groups:\n  a: {type: constant, size: 2}\n  b: {type: neurons, size: 3}\nlinks:\n"
              "  - {from: a, to: b}\n", 5, 5),
    "cycle": ("groups:\n  a: {type: neurons}\n  b: {type: neurons}\nlinks:\n"
              "  - {from: a, to: b}\n  - {from: b, to: a}\n", 5, 5),
    "include missing": ("include: [{file: nope.yaml}]\ngroups:\n  a: {type: constant}\n", 1, 12),
    "include itself": ("include: [{file: net.yaml}]\ngroups:\n  a: {type: constant}\n", 1, 12),
    "plugin": ("plugins: [no_such_plugin_mod]\ngroups:\n  a: {type: constant}\n", 1, 11),
    "python tag": ("groups:\n  a: !!python/object/apply:os.system [echo hi]\n", 2, 6),
}


# graph draws the structure without building the engine (and its devices), so it checks no shapes
@pytest.mark.parametrize("case, command", [(case, command) for case in sorted(BAD)
                                           for command in ("check", "run", "graph")
                                           if not (command == "graph" and case == "shape")])
def test_bad_input_exits_2_with_the_place(cli, write, tmp_path, case, command):
    text, line, col = BAD[case]
    net = write(text)
    extra = {"run": ["--out", tmp_path / "run", "--quiet"], "graph": ["-o", tmp_path / "g.dot"], "check": []}
    status, out, err = cli(command, net, *extra[command])
    assert status == 2
    assert err.startswith(f"{net}:{line}:{col}: error: "), err
    assert err.count("\n") == 1 and out == ""
    assert not (tmp_path / "run").exists() and not (tmp_path / "g.dot").exists()


def test_missing_network_file_and_bad_set(cli, write, tmp_path):
    status, _, err = cli("check", tmp_path / "nope.yaml")
    assert status == 2 and err.startswith(f"{tmp_path / 'nope.yaml'}: error: cannot read file")
    status, _, err = cli("check", write(NET), "--set", "groups.bb.size=3")
    assert status == 2 and err.startswith("--set: error: 'groups.bb.size': no group named 'bb'")


@pytest.mark.parametrize("args, line, col", [
    (["run", "--quiet", "--out", "r"], 2, 35),
    (["check"], 2, 35),
])
def test_bad_input_from_the_console_script_has_no_traceback(sh, write, tmp_path, args, line, col):
    net = write(BAD["yaml syntax"][0])
    res = sh(args[0], net, *args[1:])
    assert res.returncode == 2
    assert res.stderr.startswith(f"{net}:{line}:{col}: error: YAML syntax error")
    assert "Traceback" not in res.stderr and res.stdout == ""


def test_shape_error_from_the_console_script(sh, write):
    net = write(BAD["shape"][0])
    res = sh("run", net, "--quiet", "--out", "r")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.startswith(f"{net}:5:5: error: the one_to_one link from a.out (2,) to port 'input' of b "
                                 "(neurons) does not fit")


# -- bad flags: argparse names the option, exit status 2, before anything runs ---------------------
WORLDS = Path(__file__).resolve().parents[1] / "robots" / "worlds"
LOOP = WORLDS / "arena_loop.yaml"


@pytest.mark.parametrize("args, option", [
    (["robot-sim", LOOP, "--port", "70000"], "--port"),
    (["robot-sim", LOOP, "--port", "-1"], "--port"),
    (["robot-sim", LOOP, "--host", ""], "--host"),
    (["robot-sim", LOOP, "--rate", "nan"], "--rate"),
    (["robot-sim", LOOP, "--rate", "0"], "--rate"),
    (["robot-sim", LOOP, "--rate", "-5"], "--rate"),
    (["robot-sim", LOOP, "--rate", "1e9"], "--rate"),
    (["robot-sim", LOOP, "--camera-rate", "inf"], "--camera-rate"),
    (["robot-sim", LOOP, "--cmd-timeout", "-1"], "--cmd-timeout"),
    (["run", "n.yaml", "--serve", "--port", "-1"], "--port"),
    (["run", "n.yaml", "--serve", "--port", "99999"], "--port"),
    (["run", "n.yaml", "--serve", "--host", " "], "--host"),
    (["run", "n.yaml", "--out", ""], "--out"),
    (["live", "n.yaml", "--host", ""], "--host"),
    (["live", "n.yaml", "--port", "65536"], "--port"),
    (["live", "n.yaml", "--speed", "nan"], "--speed"),
    (["live", "n.yaml", "--speed", "0"], "--speed"),
    (["--max-memory", "99999999999999999999999999T", "check", "n.yaml"], "--max-memory"),
    (["sweep", "n.yaml", "--workers", "-1", "--out", "x"], "--workers"),
    (["sweep", "n.yaml", "--workers", "0", "--out", "x"], "--workers"),
    (["sweep", "n.yaml", "--seeds", "0", "--out", "x"], "--seeds"),
    (["sweep", "n.yaml", "--laps", "nan", "--out", "x"], "--laps"),
    (["sweep", "n.yaml", "--laps", "-1", "--out", "x"], "--laps"),
    (["basin", "r", "--chunk", "-5"], "--chunk"),
    (["basin", "r", "--chunk", "0"], "--chunk"),
    (["basin", "r", "--chunk", "2", "--jobs", "-1"], "--jobs"),
    (["basin", "r", "--chunk", "2", "--jobs", "0"], "--jobs"),
    (["basin", "r", "--steps", "99999999999999"], "--steps"),
    (["field", "r", "--ticks", "99999999999"], "--ticks"),
    (["field", "r", "--offsets", "1e308,1e308"], "--offsets"),
    (["field", "r", "--spacing", "1e300"], "--spacing"),
    (["experiment", "teachers", "n.yaml", "--basin-steps", "10000000", "--out", "x"], "--basin-steps"),
    (["schema", "-o", ""], "-o/--output"),
    # integers too large for a float (400 digits) or for numpy's int64
    (["run", "n.yaml", "--steps", "9" * 400], "--steps"),
    (["run", "n.yaml", "--seed", str(2 ** 63)], "--seed"),
    (["basin", "r", "--grid", "9" * 400], "--grid"),
    (["live", "n.yaml", "--port", "9" * 400], "--port"),
])
def test_bad_flags_name_the_option(capsys, args, option):
    with pytest.raises(SystemExit) as info:
        main([str(a) for a in args])
    err = capsys.readouterr().err
    assert info.value.code == 2 and f"error: argument {option}: " in err, err
    assert "Traceback" not in err


@pytest.fixture(scope="module")
def east_run(tmp_path_factory):
    """A run directory of a vehicle that always heads east on arena_square.yaml (a 400 x 400 arena)."""
    from tests.conftest import east_network

    tmp = tmp_path_factory.mktemp("east")
    net = east_network(tmp)
    assert main(["run", str(net), "--out", str(tmp / "run"), "--quiet"]) == 0
    return tmp / "run"


@pytest.mark.parametrize("args, message", [
    (["--jobs", "2"], "'--jobs': needs --chunk"),
    (["--scheduler", "tcp://127.0.0.1:1"], "'--scheduler': needs --chunk"),
    (["--grid", "100000", "--headings", "1000"], "'--grid': the basin's 100000^2 x 1000 starts"),
    (["--steps", "1000000", "--grid", "100"], "'--grid': the basin's 100^2 x 4 starts of 1000000 ticks would take"),
])
def test_basin_refuses_ignored_flags_and_grids_beyond_the_memory_limit(cli, east_run, args, message):
    status, out, err = cli("basin", east_run, *args)
    assert status == 2 and message in err and out == "", err
    assert not (east_run / "basin.json").exists()


@pytest.mark.parametrize("args, message", [
    (["--spacing", "1e-7"], "'--spacing': 5.6e+10 starts every 1e-07 along the route of length 800"),
    (["--offsets", "10,1e6"], "'--offsets': 1e+06 is more than the arena's diagonal (565.7)"),
])
def test_field_refuses_starts_beyond_memory_or_outside_the_arena(cli, east_run, args, message):
    status, out, err = cli("field", east_run, *args)
    assert status == 2 and message in err and out == "", err
    assert not (east_run / "field.json").exists()


def test_unwritable_outputs_exit_2_and_a_full_stdout_exits_1(cli, sh, write, tmp_path):
    net = write(NET)
    (tmp_path / "file").write_text("x")
    status, _, err = cli("sweep", net, "--grid", "seed=1", "--out", tmp_path / "file")
    assert status == 2 and err.startswith(f"--out: error: cannot create the directory {tmp_path / 'file'}: it is a "
                                          "file, not a directory")
    if os.path.isdir("/proc"):           # root may write anywhere os.access can tell, but not in /proc
        status, _, err = cli("graph", net, "-o", "/proc/net.dot")
        assert status == 2 and err.startswith("-o: error: cannot write /proc/net.dot: /proc is not writable")
        status, _, err = cli("schema", "-o", "/proc/x.json")
        assert status == 2 and err.startswith("-o: error: cannot write /proc/x.json: /proc is not writable")
    if os.path.exists("/dev/full"):
        with open("/dev/full", "w") as full:
            res = subprocess.run(command() + ["schema"], stdout=full, stderr=subprocess.PIPE, text=True, timeout=60)
        assert res.returncode == 1 and "Traceback" not in res.stderr and "Exception ignored" not in res.stderr
        assert res.stderr == "neurosim: error: [Errno 28] No space left on device\n"


def test_an_output_name_too_long_exits_2_naming_the_option(cli, write, tmp_path):
    net, long = write(NET), tmp_path / ("y" * 300)          # NAME_MAX is 255 on Linux file systems
    status, _, err = cli("graph", net, "-o", f"{long}.png")
    assert status == 2 and err.startswith(f"-o: error: cannot write {long}.png: file name too long"), err
    status, _, err = cli("run", net, "--steps", "2", "--quiet", "--out", long)
    assert status == 2 and err.startswith(f"--out: error: cannot create the run directory {long}"), err
    assert "Traceback" not in err


def test_gui_on_a_device_without_a_window_names_the_option(cli, tmp_path):
    from tests.conftest import east_network

    status, _, err = cli("check", east_network(tmp_path), "--gui")
    assert status == 2 and err.startswith("--gui: error: device 'world' (arena2d) has no window to open"), err


def test_laps_on_a_network_with_no_route_exit_2(cli, write, tmp_path):
    # NET has no device: no lap would ever be counted, so the phase would never end
    status, _, err = cli("run", write(NET), "--laps", "2", "--quiet", "--out", tmp_path / "r")
    assert status == 2 and "'--laps': phase 'run' lasts 2 laps, but the network has no device with a route" in err, err
    assert not (tmp_path / "r").exists()


# -- Ctrl-C -----------------------------------------------------------------------------------------
def test_sigint_stops_cleanly_and_saves(write, tmp_path):
    net = write("""
    name: long
    groups:
      a: {type: constant, value: [1, 2]}
      b: {type: neurons, size: 3}
    links:
      - {from: a, to: b, kind: one_to_all, init: uniform, learn: true}
    record: [b]
    """)
    out = tmp_path / "run"
    proc = subprocess.Popen(command() + ["run", str(net), "--steps", "100000000", "--out", str(out), "--quiet"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_child_default_sigint)
    try:
        deadline = time.monotonic() + 30
        while not (out / "network.yaml").exists():
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the run did not start"
            time.sleep(0.05)
        time.sleep(0.3)                     # well inside the loop by now
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert f"saved weights, record and metrics in {out}" in stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "interrupted" and 0 < metrics["ticks"] < 100000000
    w = load_npz(out / "weights.npz")
    assert w["link:a.out->b.input"].shape == (3, 2)
    rec = load_npz(out / "record.npz")
    # every recorded output has one row per tick time (Ctrl-C may fall between the appends of a tick)
    assert rec["b.out"].shape == (len(rec["t"]), 1, 3) and metrics["ticks"] - len(rec["t"]) in (0, 1)
    assert np.allclose(rec["t"], np.arange(1, len(rec["t"]) + 1))
    assert not [p for p in os.listdir(out) if "tmp" in p]


from tests.conftest import ROOT  # noqa: E402


def _exit_status(args) -> int:
    try:
        return main([str(a) for a in args])
    except SystemExit as exc:               # argparse's own errors
        return exc.code


@pytest.mark.parametrize("command", [["sweep"], ["experiment", "teachers"]])
def test_seeds_are_bounded(command, tmp_path, capsys):
    # 10**7 seeds would build and hash that many networks before anything starts: silent for hours
    args = [*command, ROOT / "scripts" / "perac_2d.yaml", "--out", tmp_path / "o", "--seeds", "10000000"]
    assert _exit_status(args) == 2
    assert "argument --seeds: expected an integer in 1..100000, got '10000000'" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("value", ["", " ", "tcp://127.0.0.1", "127.0.0.1:8786", "tcp://:8786", "tcp://h:0",
                                   "tcp://h:99999", "http://h:8786", "tcp://a b:1"])
@pytest.mark.parametrize("command", [["sweep"], ["experiment", "teachers"]])
def test_a_blank_or_malformed_scheduler_is_refused(command, value, tmp_path, capsys):
    args = [*command, ROOT / "scripts" / "perac_2d.yaml", "--out", tmp_path / "o", "--scheduler", value]
    assert _exit_status(args) == 2
    assert f"argument --scheduler: expected tcp://HOST:PORT, got {value!r}" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_a_well_formed_scheduler_is_accepted():
    from neurosim.cli import SCHEDULER

    for value in ("tcp://127.0.0.1:8786", "tcp://node-3.cluster:1", "tcp://[::1]:8786"):
        assert SCHEDULER(value) == value


@pytest.mark.parametrize("host, message", [("999.1.1.1", "cannot resolve '999.1.1.1'"),
                                           ("nonexistent.invalid", "cannot resolve 'nonexistent.invalid'"),
                                           ("8.8.8.8", "cannot listen on '8.8.8.8'")])
@pytest.mark.parametrize("command", [["run", NET, "--serve", "--port", "0", "--steps", "3", "--quiet"],
                                     ["robot-sim", ROOT / "robots" / "worlds" / "room_small.yaml", "--port", "0"]])
def test_a_host_that_cannot_be_listened_on_is_blamed_on_host(command, host, message, write, capsys):
    args = [write(NET) if a is NET else a for a in command] + ["--host", host]
    assert _exit_status(args) == 2
    err = capsys.readouterr().err
    assert f"argument --host: {message}" in err and "--port" not in err.splitlines()[-1], err
