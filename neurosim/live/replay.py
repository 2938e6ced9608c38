"""``neurosim replay RUN_DIR``: rerun a live session from its ``inputs.jsonl``, with no page and no person.

The run directory's ``network.yaml`` (resolved, with its seed) is run again from the weights it
started from; each logged input (a person's command, a parameter edit, learning on/off) is applied
at the tick boundary it was applied at live, and the run stops at the tick the session stopped at.
Same network, same inputs at the same ticks: the same ``record.npz``, bit for bit.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from neurosim.errors import Loc, NetworkError
from neurosim.live.params import set_param


def read_log(run_dir: Path) -> list[dict]:
    path = run_dir / "inputs.jsonl"
    if not path.exists():
        raise NetworkError("no inputs.jsonl: not the run directory of a live session", Loc(str(run_dir)))
    entries = []
    for i, line in enumerate(path.read_text().splitlines(), 1):
        try:
            entries.append(json.loads(line))
        except ValueError:
            if i == len(path.read_text().splitlines()):      # a last line cut by a crash
                break
            raise NetworkError("not a JSON line", Loc(str(path), i, 1)) from None
    return entries


class Replayer:
    """``run.before_tick`` of a replay: the logged inputs of each tick, then a stop at the last one."""

    def __init__(self, run, entries: list[dict], ticks: int | None):
        self.run = run
        self.ticks = ticks
        self.done = False
        self.by_tick: dict[int, list[dict]] = {}
        for e in entries:
            if e["input"] in ("person", "param", "learning"):
                self.by_tick.setdefault(int(e["tick"]), []).append(e)
        run.before_tick = self

    def __call__(self, run) -> None:
        eng = run.engine
        if self.ticks is not None and eng.t >= self.ticks:
            self.done = True                  # the live session stopped here: stop and save, as Ctrl-C does
            run._stop = True
            return
        for e in self.by_tick.get(eng.t, ()):
            if e["input"] == "person":
                eng.groups[e["group"]].command(e["active"], e["turn"])
            elif e["input"] == "param":
                set_param(eng, e["group"], e["key"], e["new"])
            elif e["input"] == "learning":
                eng.learning = e["on"]


def replay(run_dir, out=None, quiet: bool = True):
    """Replay the live session of ``run_dir`` into ``out`` (default ``RUN_DIR/replay``).

    Returns the :class:`~neurosim.run.Run` and whether its ``record.npz`` equals the live one.
    """
    from neurosim.network import load_network
    from neurosim.run import Run
    from neurosim.rundir import input_overrides

    run_dir = Path(run_dir)
    if not (run_dir / "network.yaml").exists():
        raise NetworkError("no network.yaml: not a run directory", Loc(str(run_dir)))
    entries = read_log(run_dir)
    start = next((e for e in entries if e["input"] == "start"), {})
    ticks = None
    if (run_dir / "metrics.json").exists():
        ticks = json.loads((run_dir / "metrics.json").read_text()).get("ticks")
    load = run_dir / start["load"] if start.get("load") else None
    spec = load_network(run_dir / "network.yaml", input_overrides(run_dir))   # on the run's own world copies
    run = Run(spec, out=out or run_dir / "replay", steps=start.get("steps"), laps=start.get("laps"),
              load=load, quiet=quiet, force=out is None)       # the default replay directory is replaced
    replayer = Replayer(run, entries, ticks)
    try:
        run.execute()
    except KeyboardInterrupt:
        if not replayer.done:                         # a real Ctrl-C during the replay
            raise
    return run, same_record(run_dir / "record.npz", run.out / "record.npz")


def same_record(a: Path, b: Path) -> bool:
    """Whether two ``record.npz`` hold the same arrays, bit for bit."""
    if not a.exists() or not b.exists():
        return False
    with np.load(a) as fa, np.load(b) as fb:
        if sorted(fa.files) != sorted(fb.files):
            return False
        return all(fa[k].dtype == fb[k].dtype and fa[k].shape == fb[k].shape and fa[k].tobytes() == fb[k].tobytes()
                   for k in fa.files)
