"""Mutants of the shipped network and world files, and what ``neurosim check`` makes of them.

A user's file with one mistake must give exit status 0 or 2 and a ``file:line:col: error:``,
never a traceback, a hang, or a NaN accepted (docs/reliability.md). :func:`mutate` makes such
files from the shipped ones (lines deleted, duplicated or moved, values swapped or replaced by
values of another type, NaN, infinity, huge or negative numbers, keys misspelt, invalid bytes,
truncation); :func:`try_mutant` runs ``neurosim check`` on one, in this process, with a time
limit. ``tests/test_fuzz.py`` drives them with Hypothesis; a larger campaign::

    python -m neurosim.fuzz 1000          # counts of exit 0, exit 2, tracebacks, hangs, NaN accepted
"""
from __future__ import annotations

import contextlib
import io
import math
import random
import re
import signal
import sys
import tempfile
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the shipped networks (the ros2 one too: checking it does not connect to the robot)
NETWORKS = sorted((ROOT / "scripts").rglob("*.yaml"))   # examples/ too
WORLDS = sorted((ROOT / "robots" / "worlds").glob("*.yaml"))
#: the network each kind of world is checked with (``neurosim check NET --world MUTANT``)
WORLD_NETWORK = {"arena2d": ROOT / "scripts" / "perac_2d.yaml", "pybullet": ROOT / "scripts" / "perac_nav.yaml"}

VALUES = [".nan", ".NaN", ".inf", "-.inf", "1e999", "-1e999", "nan", "inf", "true", "false", "null", "~", '"36"',
          "'x'", "-1", "0", "-5", "1000000000", "1e9", "100000", "3.5", "-0.0", "[]", "{}", "[1, 2]", "[.nan, 1]",
          "{a: 1}", "''", "0x10", "1_000", "99999999999999999999999", "!!python/object/apply:os.system [ls]",
          "*nowhere", "&a", "[[[[[[[[1]]]]]]]]", "2001-12-14", "yes", "=", "'\u00e9t\u00e9'", "|\n  text"]
BYTES = [b"\xe9", b"\x00", b"\x07", b"\xff\xfe", b"\x1b[0m", b"\x80", b"\xc3", b"\r", b"\t", b"\xef\xbb\xbf"]
KEY = re.compile(r"^(\s*-?\s*)([A-Za-z_][A-Za-z_0-9]*)(\s*:)", re.M)
VALUE = re.compile(r"(:\s*)([^\s#{}\[\],][^#\n,}\]]*?)(\s*(?:#.*)?$|,|\}|\])", re.M)
NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e-?\d+)?(?![\w.])")


def _lines(text: str) -> list[str]:
    return text.splitlines(keepends=True)


def _near_miss(word: str, rng: random.Random) -> str:
    i = rng.randrange(len(word))
    op = rng.choice("dsic")
    if op == "d" and len(word) > 1:
        return word[:i] + word[i + 1:]
    if op == "s" and len(word) > 1:
        j = min(i + 1, len(word) - 1)
        return word[:i] + word[j] + word[i] + word[j + 1:] if j != i else word + "s"
    if op == "c":
        return word[:i] + word[i].swapcase() + word[i + 1:]
    return word[:i] + rng.choice("aeiosx_") + word[i:]


def mutate(text: str, rng: random.Random, n_ops: int | None = None) -> bytes:
    """``text`` with 1-3 random mistakes of the kinds a user makes; bytes, as they may not be UTF-8."""
    insert_bytes = False
    for _ in range(n_ops or rng.randint(1, 3)):
        lines = _lines(text)
        op = rng.choice(("delete", "duplicate", "move", "swap", "value", "value", "number", "key", "truncate",
                         "bytes", "indent"))
        if not lines:
            break
        i = rng.randrange(len(lines))
        if op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(rng.randrange(len(lines) + 1), lines[i])
        elif op == "move":
            lines.insert(rng.randrange(len(lines) + 1), lines.pop(i))
        elif op == "indent":
            lines[i] = (rng.choice(("  ", "", "\t", "   ")) + lines[i].lstrip(" ")) if rng.random() < 0.5 \
                else lines[i][2:]
        elif op == "truncate":
            lines = [text[:rng.randrange(len(text) + 1)]]
        elif op == "bytes":
            insert_bytes = True               # last, on the final text: the file is then not valid UTF-8
        else:
            pattern = {"swap": VALUE, "value": VALUE, "number": NUMBER, "key": KEY}[op]
            spans = list(pattern.finditer(text))
            if spans:
                text = _replace(text, op, rng.choice(spans), spans, rng)
            continue
        text = "".join(lines)
    data = text.encode("utf-8")
    if insert_bytes:
        cut = len(text[:rng.randrange(len(text) + 1)].encode("utf-8"))
        data = data[:cut] + rng.choice(BYTES) + data[cut:]
    return data


def _replace(text: str, op: str, m: re.Match, spans: list, rng: random.Random) -> str:
    """One key, number or value of ``text`` changed: misspelt, replaced, or swapped with another."""
    if op == "key":
        return text[:m.start()] + m.group(1) + _near_miss(m.group(2), rng) + m.group(3) + text[m.end():]
    if op == "number":
        return text[:m.start()] + rng.choice(VALUES[:6] + ["1000000000", "-1", "0", "1e9", '"7"', "true"]) \
            + text[m.end():]
    if op == "value":
        return text[:m.start(2)] + rng.choice(VALUES) + text[m.end(2):]
    a, b = sorted((m, rng.choice(spans)), key=lambda x: x.start())
    if a.end(2) > b.start(2):
        return text
    return text[:a.start(2)] + b.group(2) + text[a.end(2):b.start(2)] + a.group(2) + text[b.end(2):]


class Hang(Exception):
    """``neurosim check`` took longer than the time limit."""


def _nonfinite(obj) -> bool:
    if isinstance(obj, float):
        return not math.isfinite(obj)
    if isinstance(obj, dict):
        return any(_nonfinite(k) or _nonfinite(v) for k, v in obj.items())
    if isinstance(obj, list):
        return any(_nonfinite(v) for v in obj)
    return False


def has_nonfinite(path: Path) -> bool:
    """Whether a file reads as YAML holding a NaN or an infinity (as a value or a key)."""
    from neurosim.errors import NetworkError
    from neurosim.yamlio import load_file
    try:
        return _nonfinite(load_file(path))
    except NetworkError:
        return False


def run_check(argv: list[str], timeout: float = 10.0) -> tuple[int, str]:
    """``neurosim check`` in this process: (exit status, stderr); raises Hang past ``timeout`` seconds,
    and lets any exception other than SystemExit through (a traceback is a bug)."""
    from neurosim import cli

    def on_alarm(signum, frame):
        raise Hang(f"neurosim {' '.join(argv)} took more than {timeout} s")

    err = io.StringIO()
    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            try:
                status = cli.main(argv)
            except SystemExit as exc:       # argparse
                status = exc.code if isinstance(exc.code, int) else 2
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    return status, err.getvalue()


def world_type(path: Path) -> str:
    return "pybullet" if "type: pybullet" in path.read_text() else "arena2d"


def try_mutant(source: Path, data: bytes, workdir: Path, timeout: float = 10.0) -> tuple[int, str, bool]:
    """Write a mutant of ``source`` (a shipped network or world file) and check it.

    Returns (exit status, stderr, whether the mutant holds a NaN or infinity).
    """
    target = workdir / source.name
    target.write_bytes(data)
    if source in WORLDS:
        argv = ["check", str(WORLD_NETWORK[world_type(source)]), "--world", str(target)]
    else:
        argv = ["check", str(target)]
    status, err = run_check(argv, timeout)
    return status, err, has_nonfinite(target)


def prepared(source: Path) -> str:
    """The text of a shipped file, with the relative paths of a network made absolute (the mutant is elsewhere)."""
    return source.read_text(encoding="utf-8").replace("../robots/", f"{ROOT / 'robots'}/")


def campaign(n: int, seed: int = 0, timeout: float = 10.0) -> dict:
    """Check ``n`` mutants of the shipped files; counts by outcome, with the first problems found."""
    rng = random.Random(seed)
    sources = NETWORKS + WORLDS
    counts = {"mutants": 0, "exit_0": 0, "exit_2": 0, "other_exit": 0, "tracebacks": 0, "hangs": 0,
              "nonfinite_accepted": 0, "no_location": 0}
    problems = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(n):
            source = rng.choice(sources)
            data = mutate(prepared(source), rng)
            counts["mutants"] += 1
            try:
                status, err, nonfinite = try_mutant(source, data, Path(tmp), timeout)
            except Hang as exc:
                counts["hangs"] += 1
                problems.append((k, source.name, str(exc)))
                continue
            except Exception:  # noqa: BLE001 - what the campaign is looking for
                counts["tracebacks"] += 1
                problems.append((k, source.name, traceback.format_exc(limit=-3)))
                continue
            key = {0: "exit_0", 2: "exit_2"}.get(status, "other_exit")
            counts[key] += 1
            if status == 0 and nonfinite:
                counts["nonfinite_accepted"] += 1
                problems.append((k, source.name, "NaN or infinity accepted"))
            if status == 2 and "error:" not in err:
                counts["no_location"] += 1
                problems.append((k, source.name, f"exit 2 without an error line: {err[:200]}"))
    return {"counts": counts, "problems": problems}


if __name__ == "__main__":
    result = campaign(int(sys.argv[1]) if len(sys.argv) > 1 else 1000, int(sys.argv[2]) if len(sys.argv) > 2 else 0)
    for k, name, what in result["problems"][:20]:
        print(f"--- mutant {k} of {name}:\n{what}")
    print(result["counts"])
