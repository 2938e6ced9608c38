"""``neurosim replay RUN_DIR``: rerun a live session from its ``inputs.jsonl``, with no page and no person.

The run directory's ``network.yaml`` (resolved, with its seed) is run again from the weights it
started from; each logged input (a person's command, a parameter edit, learning on/off) is applied
at the tick boundary it was applied at live, and the run stops at the tick the session stopped at
(``metrics.json``; a session killed has none: the end of its ``record.npz``, else its last logged tick).
Same network, same inputs at the same ticks: the same ``record.npz``, bit for bit.

Everything the replay reads from the run directory is checked before the first tick (each line of
``inputs.jsonl`` against its kind's declaration below, then its groups and parameters against the
built network; ``metrics.json``'s ticks; the live ``record.npz``): a mistake is a NetworkError naming
the file, line and key. The replay goes to ``RUN_DIR/replay`` (an earlier replay there is replaced,
anything else there is refused) or to ``--out``.
"""
from __future__ import annotations

import json
import sys
import zipfile
from pathlib import Path, PurePosixPath
from typing import Any

import numpy as np

from neurosim.errors import Loc, NetworkError
from neurosim.fileio import read_data, regular_file
from neurosim.live.params import set_param
from neurosim.params import Field, Params, validate
from neurosim.rundir import DuplicateKey, loads
from neurosim.yamlio import closest

LOG = "inputs.jsonl"


class Entry(Params):
    """A line of ``inputs.jsonl``: what was applied at the boundary before tick ``tick``."""

    tick: int = Field(..., ge=0, description="the tick boundary it was applied at")
    input: str = Field(..., description="what it is (the keys of KINDS)")


class StartEntry(Entry):
    load: str | None = Field(None, description="the weights the session started from, in the run directory")
    laps: float | None = Field(None, ge=0, description="the run's --laps")
    steps: int | None = Field(None, ge=0, description="the run's --steps")


class SessionEntry(Entry):
    paused: bool = Field(False, description="whether the session started paused")


class PersonEntry(Entry):
    group: str = Field(..., description="the teacher group the person drives")
    active: bool = Field(..., description="whether the person holds control")
    turn: float = Field(..., description="steering, [-1, 1]")


class ParamEntry(Entry):
    group: str = Field(..., description="the group edited")
    key: str = Field(..., description="its parameter")
    old: Any = Field(None, description="the value before")
    new: Any = Field(..., description="the value after")


class LearningEntry(Entry):
    on: bool = Field(..., description="learning on or off")


class SpeedEntry(Entry):
    value: Any = Field(None, description="the page's speed (changes no result)")


#: the kinds of line a live session writes (neurosim/live/session.py)
KINDS = {"start": StartEntry, "session": SessionEntry, "person": PersonEntry, "param": ParamEntry,
         "learning": LearningEntry, "pause": Entry, "resume": Entry, "step": Entry, "speed": SpeedEntry}


def _no_constant(name: str):
    raise ValueError(f"{name} is not a number JSON allows")


def _json_line(text: str, path: Path, line: int):
    """Line ``line`` of ``path`` parsed as JSON (no NaN or infinity); a NetworkError at its column otherwise."""
    try:
        return loads(text, parse_constant=_no_constant)
    except DuplicateKey as exc:
        raise NetworkError(exc.msg, Loc(str(path), line, exc.colno), key=exc.key) from None
    except json.JSONDecodeError as exc:
        raise NetworkError(f"not JSON: {exc.msg}", Loc(str(path), line, exc.colno)) from None
    except RecursionError:
        raise NetworkError("not an input of a live session: nested too deep", Loc(str(path), line, 1)) from None
    except ValueError as exc:
        raise NetworkError(str(exc), Loc(str(path), line, 1)) from None


def read_log(run_dir: Path) -> list[tuple[Loc, Entry]]:
    """The lines of ``run_dir/inputs.jsonl``, each checked against its kind, with its place in the file.

    A last line that is not JSON was cut by a crash: it is dropped.
    """
    path = run_dir / LOG
    if not path.exists():
        raise NetworkError(f"no {LOG}: not the run directory of a live session", Loc(str(run_dir)))
    try:
        lines = read_data(path).split(b"\n")
    except OSError as exc:                         # a FIFO, a device, a directory, too big, unreadable
        raise NetworkError(f"cannot read it: {exc.strerror}", Loc(str(path))) from None
    if lines[-1] == b"":
        lines.pop()
    entries = []
    for i, raw in enumerate(lines, 1):
        where = Loc(str(path), i, 1)
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise NetworkError(f"not UTF-8: byte 0x{raw[exc.start]:02x}", Loc(str(path), i, exc.start + 1)) from None
        if not text.strip():
            continue
        try:
            value = _json_line(text, path, i)
        except NetworkError as exc:
            if i == len(lines) and exc.key is None:  # a last line cut by a crash (not a duplicate key)
                break
            raise
        entries.append((where, _entry(value, where)))
    return entries


def _entry(value, where: Loc) -> Entry:
    if not isinstance(value, dict):
        raise NetworkError(f"expected a JSON object with 'tick' and 'input', got {type(value).__name__}", where)
    if "input" not in value:
        raise NetworkError(f"no 'input': what the line is, one of {', '.join(KINDS)}", where, key="input")
    kind = value["input"]
    if not isinstance(kind, str) or kind not in KINDS:
        hint = closest(kind, KINDS) if isinstance(kind, str) else ""
        raise NetworkError(f"expected one of {', '.join(KINDS)}, got {kind!r}{hint}", where, key="input")
    return validate(KINDS[kind], value, f"a {kind!r} input", where)


def read_ticks(run_dir: Path, entries: list[tuple[Loc, Entry]], live: dict | None) -> int:
    """The ticks the session ran: ``metrics.json``'s, else (a session killed) what was logged.

    Without ``metrics.json`` the replay stops where the session's files end, with a warning: at
    the end of the live ``record.npz`` (``live``) when there is one, else at the last tick logged
    in ``inputs.jsonl``; never in the network's own open-ended phase.
    """
    from neurosim.rundir import read_metrics

    metrics = read_metrics(run_dir)
    if metrics is None:
        if live is not None and "t" in live:
            ticks, what = len(live["t"]), "the end of record.npz"
        else:
            ticks, what = max((e.tick for _, e in entries), default=0), f"the last tick logged in {LOG}"
        print(f"warning: {run_dir / 'metrics.json'} is missing (the session was killed?): replaying {ticks} "
              f"ticks, up to {what}", file=sys.stderr)
        return ticks
    ticks = metrics.get("ticks")
    if not isinstance(ticks, int) or isinstance(ticks, bool) or ticks < 0:
        raise NetworkError(f"expected the run's metrics, with ticks an integer >= 0 (got {ticks!r})",
                           Loc(str(run_dir / "metrics.json")), key="ticks")
    return ticks


def read_phase_ticks(run_dir: Path) -> list[int]:
    """The ticks each phase of the session ran (``metrics.json``'s ``phases``; none without it, or if
    they are not such a list): where each phase's own ``set:`` applied, for the check of the edits."""
    from neurosim.rundir import read_metrics

    phases = (read_metrics(run_dir) or {}).get("phases")
    if not isinstance(phases, list) or not all(isinstance(ph, dict) for ph in phases):
        return []
    ticks = [ph.get("ticks") for ph in phases]
    return ticks if all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in ticks) else []


def read_record(path: Path) -> dict[str, np.ndarray]:
    """The arrays of a ``record.npz``, read without pickle; a NetworkError naming it otherwise."""
    from neurosim.limits import check_bytes

    where = Loc(str(path))
    try:
        regular_file(path)                     # a FIFO would block np.load
        f = np.load(path, allow_pickle=False)
        if not isinstance(f, np.lib.npyio.NpzFile):
            raise NetworkError("not a record: a single .npy array, expected an .npz archive", where)
        with f:
            check_bytes(sum(i.file_size for i in f.zip.infolist()), "reading this record")
            return {k: f[k] for k in f.files}
    except (OSError, ValueError, EOFError, KeyError, MemoryError, zipfile.BadZipFile) as exc:
        # MemoryError: an array header that claims a shape its member does not hold (numpy allocates it first)
        why = getattr(exc, "strerror", None) or str(exc).split(". ")[0]   # numpy's advice to unpickle: not for a record
        raise NetworkError(f"cannot read the record (truncated or corrupt?): {why}", where) from None


def weights_of(run_dir: Path, start: tuple[Loc, StartEntry] | None) -> Path | None:
    """The weights the session started from: a file of the run directory (the session copies them there)."""
    if start is None or start[1].load is None:
        return None
    where, load = start
    parts = PurePosixPath(load.load).parts
    if not parts or PurePosixPath(load.load).is_absolute() or ".." in parts:
        raise NetworkError(f"the weights must be a file in the run directory (weights_start.npz), got "
                           f"{load.load!r}", where, key="load")
    return run_dir / load.load


class Replayer:
    """``run.before_tick`` of a replay: the logged inputs of each tick, then a stop at the last one.

    The inputs that change the run are checked against its network when it is made, before the
    first tick: a person's group must be a teacher, and the edits, in the order they apply, each
    valid for its group together with the edits before it and the ``set:`` of each phase begun by
    then (at the ticks ``metrics.json``'s phases began; without it, the first phase's only) (a copy
    of the parameters: nothing is changed), an error naming the line of ``inputs.jsonl`` and its key.
    """

    def __init__(self, run, entries: list[tuple[Loc, Entry]], ticks: int, phase_ticks: list[int] = ()):
        from neurosim.groups.teachers import Teacher

        self.run = run
        self.ticks = ticks
        self.done = False
        self.by_tick: dict[int, list[Entry]] = {}
        eng = run.engine
        starts = [0]                                  # the tick each phase began at (its set: applies first)
        for n in phase_ticks[:-1]:
            starts.append(starts[-1] + n)
        events = sorted([(t, 0, None, ph.set) for t, ph in zip(starts, run.phases)]
                        + [(e.tick, 1, where, e) for where, e in entries], key=lambda ev: ev[:2])
        edits: dict[str, dict] = {}                   # each group's values changed so far
        for _, _, where, e in events:                 # the order they apply in
            if where is None:                         # a phase's own set: (checked with the file)
                for gname, changes in e.items():
                    edits[gname] = {**edits.get(gname, {}), **changes}
                continue
            if isinstance(e, PersonEntry) and not isinstance(eng.groups.get(e.group), Teacher):
                teachers = [n for n, g in eng.groups.items() if isinstance(g, Teacher)]
                raise NetworkError(f"no teacher group named {e.group!r} in the network{closest(e.group, teachers)}",
                                   where, key="group")
            if isinstance(e, ParamEntry):             # this edit first: an error names its key
                edits[e.group] = {e.key: e.new, **{k: v for k, v in edits.get(e.group, {}).items() if k != e.key}}
                eng.check_params(e.group, edits[e.group], where)      # changes nothing
            if isinstance(e, (PersonEntry, ParamEntry, LearningEntry)):
                self.by_tick.setdefault(e.tick, []).append(e)
                if e.tick > ticks:
                    print(f"warning: {where}: tick {e.tick} is after the session's last ({ticks}): this "
                          f"{e.input!r} line is not replayed", file=sys.stderr)
        run.before_tick = self

    def __call__(self, run) -> None:
        eng = run.engine
        if eng.t >= self.ticks:
            self.done = True                  # the live session stopped here: stop and save, as Ctrl-C does
            run._stop = True
            return
        for e in self.by_tick.get(eng.t, ()):
            if isinstance(e, PersonEntry):
                eng.groups[e.group].command(e.active, e.turn)
            elif isinstance(e, ParamEntry):
                set_param(eng, e.group, e.key, e.new)
            else:
                eng.learning = e.on


def replay_dir(run_dir: Path) -> Path:
    """``RUN_DIR/replay``, where a replay goes by default, if it is free or holds an earlier replay."""
    from neurosim.rundir import is_run

    out = run_dir / "replay"
    if out.is_symlink() or (out.exists() and not (out.is_dir() and (is_run(out) or not any(out.iterdir())))):
        what = ("a symbolic link" if out.is_symlink() else "a file" if not out.is_dir()
                else "a directory that holds files that are not a run")
        raise NetworkError(f"{out} is not an earlier replay but {what}; it is left as it is: move it, or give "
                           "--out", Loc(str(run_dir)))
    return out


def replay(run_dir, out=None, quiet: bool = True):
    """Replay the live session of ``run_dir`` into ``out`` (default ``RUN_DIR/replay``).

    Returns the :class:`~neurosim.run.Run` and whether its ``record.npz`` equals the live one (None:
    there is no live ``record.npz`` to compare with, a session killed before it saved).
    """
    from neurosim.network import load_network
    from neurosim.run import Run
    from neurosim.rundir import input_overrides, warn_edited

    run_dir = Path(run_dir)
    if not (run_dir / "network.yaml").exists():
        raise NetworkError("no network.yaml: not a run directory", Loc(str(run_dir)))
    entries = read_log(run_dir)
    starts = [(w, e) for w, e in entries if isinstance(e, StartEntry)]
    if len(starts) > 1:
        raise NetworkError(f"a second 'start' line (the first is line {starts[0][0].line}): a session starts "
                           "once", starts[1][0], key="input")
    start = starts[0] if starts else None
    live = read_record(run_dir / "record.npz") if (run_dir / "record.npz").exists() else None
    ticks = read_ticks(run_dir, entries, live)
    phase_ticks = read_phase_ticks(run_dir)
    load = weights_of(run_dir, start)
    default = out is None
    out = replay_dir(run_dir) if default else Path(out)
    warn_edited(run_dir)
    spec = load_network(run_dir / "network.yaml", input_overrides(run_dir))   # on the run's own world copies
    steps, laps = (start[1].steps, start[1].laps) if start else (None, None)
    run = Run(spec, out=out, steps=steps, laps=laps, load=load, quiet=quiet,
              force=default)                                # an earlier replay there is replaced
    try:
        replayer = Replayer(run, entries, ticks, phase_ticks)
    except BaseException:
        run.engine.close()
        raise
    try:
        run.execute()
    except KeyboardInterrupt:
        if not replayer.done:                         # a real Ctrl-C during the replay
            raise
    return run, None if live is None else same_record(live, read_record(run.out / "record.npz"))


def same_record(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> bool:
    """Whether two records (:func:`read_record`) hold the same arrays, bit for bit."""
    return sorted(a) == sorted(b) and all(a[k].dtype == b[k].dtype and a[k].shape == b[k].shape
                                          and a[k].tobytes() == b[k].tobytes() for k in a)
