"""The command line (neurosim.cli, neurosim.run): run directories, --load/--set/--seed, check,
graph, groups, schema, --version, exit status 2 on bad input, and Ctrl-C.

Most tests call ``neurosim.cli.main`` in-process; a few run the installed console script in a
subprocess to see what a user sees (exit status, stderr, no traceback, SIGINT).
"""
from __future__ import annotations

import hashlib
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

NEUROSIM = Path(__file__).resolve().parents[1] / ".venv" / "bin" / "neurosim"

NET = """
name: small
dt: 0.5
seed: 3
groups:
  a: {type: constant, value: [1, 2]}
  noise: {type: tst_noise, size: 2}
  b: {type: neurons, size: 2}
  l: {type: tst_learner, size: 3}
links:
  - {from: a, to: b}
  - {from: noise, to: b, kind: one_to_all, init: normal}
  - {from: b, to: l, kind: one_to_all, learn: true}
record: [b, noise.out]
run: {steps: 7}
"""
WKEY = "link:b.out->l.input"


@pytest.fixture
def cli(capsys):
    """``cli(*args) -> (status, stdout, stderr)`` of ``neurosim.cli.main`` run in this process."""
    def _cli(*args):
        status = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return status, out, err
    return _cli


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


def load_npz(path):
    with np.load(path, allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


# -- run ------------------------------------------------------------------------------------------
def test_run_writes_the_run_directory(cli, write, tmp_path):
    net = write(NET)
    out = tmp_path / "run"
    status, stdout, err = cli("run", net, "--out", out, "--quiet")
    assert status == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "network.yaml", "record.npz", "weights.npz"]
    assert "small: 7 ticks" in stdout and "ticks/s" in stdout and str(out) in stdout

    # network.yaml: a hash line, then the resolved file, whose sha256 the line gives
    first, rest = (out / "network.yaml").read_text().split("\n", 1)
    digest = hashlib.sha256(rest.encode()).hexdigest()[:16]
    assert first == f"# resolved network file; sha256[:16] = {digest}"
    assert yaml.safe_load(rest)["groups"]["b"] == {"type": "neurons", "size": 2}

    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "finished" and metrics["ticks"] == 7
    assert metrics["wall_s"] >= 0 and metrics["ticks_per_s"] > 0
    assert metrics["hash"] == digest and metrics["seed"] == 3

    rec = load_npz(out / "record.npz")
    assert set(rec) == {"b.out", "noise.out", "t"}
    assert rec["b.out"].shape == (7, 1, 2) and rec["noise.out"].shape == (7, 1, 2)
    assert rec["t"].tolist() == [0.5 * k for k in range(1, 8)]          # tick times, dt = 0.5
    # b = a + noise @ W.T each tick, with the W that was saved (the link is not learnable: it stays)
    w = load_npz(out / "weights.npz")
    W = w["link:noise.out->b.input"]
    assert np.allclose(rec["b.out"][:, 0], [1.0, 2.0] + rec["noise.out"][:, 0] @ W.T)
    # the learner learned on each of the 7 ticks: +1 per tick
    assert np.array_equal(w[WKEY], np.full((3, 2), 7.0)) and w["group:l:count"].tolist() == [7]
    assert str(w["meta:network"]) == "small"


def test_run_with_steps_and_default_directory(cli, write, tmp_path, monkeypatch):
    net = write(NET)
    monkeypatch.chdir(tmp_path)
    status, _, err = cli("run", net, "--steps", 3, "--quiet")
    assert status == 0, err
    (run_dir,) = (tmp_path / "runs").iterdir()
    assert run_dir.name.startswith("small-")
    assert json.loads((run_dir / "metrics.json").read_text())["ticks"] == 3
    assert load_npz(run_dir / "record.npz")["b.out"].shape == (3, 1, 2)


def test_out_that_is_a_file(cli, write, tmp_path):
    (tmp_path / "taken").write_text("")
    status, _, err = cli("run", write(NET), "--out", tmp_path / "taken", "--quiet")
    assert status == 2 and err.startswith(f"--out: error: cannot create the run directory {tmp_path / 'taken'}")


def test_run_in_phases(cli, write, tmp_path):
    net = write(NET.replace("run: {steps: 7}\n", """run:
  phases:
    - {name: train, steps: 3}
    - {name: test, steps: 2, learning: false, set: {b: {bias: 5}}}
"""))
    status, _, err = cli("run", net, "--out", tmp_path / "run", "--quiet")
    assert status == 0, err
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["ticks"] == 5
    assert [(p["name"], p["ticks"], p["learning"]) for p in metrics["phases"]] == [("train", 3, True),
                                                                                  ("test", 2, False)]
    assert load_npz(tmp_path / "run" / "weights.npz")["group:l:count"].tolist() == [3]   # learnt in train only
    rec = load_npz(tmp_path / "run" / "record.npz")
    b_minus_noise = rec["b.out"][:, 0] - rec["noise.out"][:, 0] @ load_npz(
        tmp_path / "run" / "weights.npz")["link:noise.out->b.input"].T
    assert np.allclose(b_minus_noise, [[1, 2]] * 3 + [[6, 7]] * 2)                      # bias 5 in test
    # --steps caps the total over the phases
    assert cli("run", net, "--out", tmp_path / "capped", "--quiet", "--steps", 4)[0] == 0
    assert json.loads((tmp_path / "capped" / "metrics.json").read_text())["ticks"] == 4


def test_progress_bar_shows_ticks_per_second(cli, write, tmp_path):
    status, _, err = cli("run", write(NET), "--out", tmp_path / "r", "--steps", 5)
    assert status == 0
    assert "tick/s" in err and "5/5" in err
    status, _, err = cli("run", write(NET), "--out", tmp_path / "q", "--steps", 5, "--quiet")
    assert status == 0 and err == ""


def test_the_resolved_file_runs_on_its_own(cli, write, tmp_path):
    write("""
    groups:
      x: {type: constant, value: [4, 5]}
    links:
      - {from: x, to: b}
    """, "frag.yaml")
    net = write(NET + "include: [{file: frag.yaml, prefix: f}]\n")
    assert cli("run", net, "--out", tmp_path / "one", "--quiet", "--set", "groups.b.transfer=relu")[0] == 0
    resolved = tmp_path / "one" / "network.yaml"
    text = resolved.read_text()
    assert "include" not in text and "f/x" in text and "relu" in text
    assert cli("run", resolved, "--out", tmp_path / "two", "--quiet")[0] == 0
    one, two = load_npz(tmp_path / "one" / "record.npz"), load_npz(tmp_path / "two" / "record.npz")
    assert np.array_equal(one["b.out"], two["b.out"])
    assert (tmp_path / "two" / "network.yaml").read_text() == text     # same file, same hash


def test_load_continues_from_saved_weights(cli, write, tmp_path):
    net = write(NET)
    assert cli("run", net, "--out", tmp_path / "first", "--quiet")[0] == 0
    status, _, err = cli("run", net, "--out", tmp_path / "second", "--quiet", "--steps", 3,
                         "--load", tmp_path / "first" / "weights.npz")
    assert status == 0, err
    w = load_npz(tmp_path / "second" / "weights.npz")
    assert np.array_equal(w[WKEY], np.full((3, 2), 10.0))       # 7 from the first run + 3
    assert w["group:l:count"].tolist() == [10]
    first = load_npz(tmp_path / "first" / "weights.npz")
    assert np.array_equal(w["link:noise.out->b.input"], first["link:noise.out->b.input"])


def test_load_of_weights_that_do_not_fit(cli, write, tmp_path):
    assert cli("run", write(NET), "--out", tmp_path / "first", "--quiet")[0] == 0
    other = write(NET.replace("size: 3", "size: 4"), "other.yaml")
    weights = tmp_path / "first" / "weights.npz"
    status, out, err = cli("run", other, "--out", tmp_path / "second", "--quiet", "--load", weights)
    assert status == 2
    assert err.startswith(f"{weights}: error: '{WKEY}': weights do not fit this network")
    assert "expected (4, 2)" in err


def test_set_changes_the_run(cli, write, tmp_path):
    net = write(NET)
    assert cli("run", net, "--out", tmp_path / "plain", "--quiet")[0] == 0
    assert cli("run", net, "--out", tmp_path / "set", "--quiet", "--set", "groups.b.bias=10",
               "--set", "record=[b]", "--set", "run.steps=4")[0] == 0
    plain, changed = load_npz(tmp_path / "plain" / "record.npz"), load_npz(tmp_path / "set" / "record.npz")
    assert set(changed) == {"b.out", "t"} and changed["b.out"].shape == (4, 1, 2)
    assert np.allclose(changed["b.out"], plain["b.out"][:4] + 10.0)
    assert "bias: 10" in (tmp_path / "set" / "network.yaml").read_text()


def test_seed_changes_results_and_same_seed_repeats(cli, write, tmp_path):
    net = write(NET)
    for name, seed in (("s1", 11), ("s1b", 11), ("s2", 12)):
        assert cli("run", net, "--out", tmp_path / name, "--quiet", "--seed", seed)[0] == 0
    r1, r1b, r2 = (load_npz(tmp_path / n / "record.npz") for n in ("s1", "s1b", "s2"))
    for key in ("b.out", "noise.out", "t"):
        assert np.array_equal(r1[key], r1b[key])               # bit-identical
    assert not np.allclose(r1["noise.out"], r2["noise.out"])
    assert json.loads((tmp_path / "s2" / "metrics.json").read_text())["seed"] == 12
    assert (tmp_path / "s1" / "record.npz").read_bytes() == (tmp_path / "s1b" / "record.npz").read_bytes()


def test_seed_is_written_in_the_resolved_file(cli, write, tmp_path):
    # the run directory's network.yaml reruns the seeded run, not the file's own seed (3)
    assert cli("run", write(NET), "--out", tmp_path / "one", "--quiet", "--seed", 12)[0] == 0
    resolved = tmp_path / "one" / "network.yaml"
    assert yaml.safe_load(resolved.read_text())["seed"] == 12
    assert cli("run", resolved, "--out", tmp_path / "two", "--quiet")[0] == 0
    assert json.loads((tmp_path / "two" / "metrics.json").read_text())["seed"] == 12
    one, two = load_npz(tmp_path / "one" / "record.npz"), load_npz(tmp_path / "two" / "record.npz")
    assert np.array_equal(one["noise.out"], two["noise.out"])


def test_interrupted_run_saves_what_it_has(cli, write, tmp_path):
    # a group that raises KeyboardInterrupt in its 5th update, as Ctrl-C would
    net = write(NET.replace("groups:\n", "groups:\n  stop: {type: tst_interrupt, at: 5}\n"))
    out = tmp_path / "run"
    status, _, err = cli("run", net, "--out", out, "--quiet")
    assert status == 130
    assert f"saved weights, record and metrics in {out}" in err and "interrupted at tick 4" in err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "interrupted" and metrics["ticks"] == 4
    rec = load_npz(out / "record.npz")
    assert rec["b.out"].shape == (4, 1, 2) and rec["t"].tolist() == [0.5, 1.0, 1.5, 2.0]
    assert load_npz(out / "weights.npz")["group:l:count"].tolist() == [4]


def test_interrupt_between_two_recorded_outputs_keeps_the_record_consistent(load, tmp_path):
    from neurosim.run import Run

    run = Run(load(NET), out=tmp_path / "run", quiet=True)
    output, calls = run.engine.output, []

    def output_then_interrupt(ref):        # Ctrl-C after tick 3, between 'b.out' and 'noise.out'
        calls.append(ref)
        if len(calls) == 6:
            raise KeyboardInterrupt
        return output(ref)

    run.engine.output = output_then_interrupt
    with pytest.raises(KeyboardInterrupt):
        run.execute()
    rec = load_npz(tmp_path / "run" / "record.npz")
    assert rec["b.out"].shape == rec["noise.out"].shape == (2, 1, 2)   # the two complete ticks
    assert rec["t"].tolist() == [0.5, 1.0]
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["status"] == "interrupted"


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
    assert "    size (int, default 1, >= 1): " in out
    assert "    every (int, default 1, >= 1): period in ticks" in out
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
