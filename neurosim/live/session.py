"""Between two ticks of a run: what the page asks for is applied, logged, and frames go out.

Everything the page sends that can change the run (a person's command, a parameter edit,
learning on or off) waits in a queue and is applied by :meth:`Session.before_tick`, in the run's
own thread, at a tick boundary, and written with that tick to ``inputs.jsonl`` in the run
directory. ``neurosim replay`` applies the same lines at the same ticks (:mod:`neurosim.live.replay`).
Pauses, steps and speed are logged too; they change no result.

The person's command obeys a dead-man rule: it counts only while the page repeats it (at least
every :data:`DEAD_MAN` seconds of wall-clock time); a released key, a lost page or silence hands
control back to the robot at the next tick boundary.
"""
from __future__ import annotations

import json
import queue
import shutil
import sys
import threading
import time
from pathlib import Path

import numpy as np

from neurosim.errors import NetworkError
from neurosim.groups.teachers import Teacher
from neurosim.live.frames import Frames
from neurosim.live.params import PAGE, parse_value, set_param

DEAD_MAN = 0.5          # seconds without a repeated command: the person no longer drives
SPEEDS = "max, or a real-time factor (1 = real time, 0.5 = slower, 20 = faster)"


def parse_speed(value) -> float | None:
    """``'max'`` (None: as fast as possible) or a positive real-time factor (a number, or its text
    as the page's menu sends it; not a boolean). Errors name the message's ``value``."""
    if value in (None, "max"):
        return None
    try:
        f = -1.0 if isinstance(value, bool) else float(value)
    except (TypeError, ValueError):
        f = -1.0
    if not f > 0 or not np.isfinite(f):
        raise NetworkError(f"speed must be 'max' or a positive real-time factor (got {value!r})", PAGE,
                           key="value")
    return f


class Session:
    """The live side of one :class:`~neurosim.run.Run` (it installs itself as ``run.before_tick``).

    Parameters
    ----------
    run : Run
    speed : float or None
        Real-time factor to pace ticks at (None: as fast as possible).
    paused : bool
        Start paused.
    load : path-like, optional
        The weights the run started from (copied into the run directory for the replay).
    """

    def __init__(self, run, speed: float | None = None, paused: bool = False, load=None, laps=None, steps=None):
        self.run = run
        self.engine = run.engine
        self.inputs: queue.SimpleQueue = queue.SimpleQueue()    # (message, reply) from the server's thread
        self.paused = paused
        self.pending_steps = 0
        self.speed = speed
        self.finished = False
        self._lock = threading.Lock()       # between submit (the server's thread) and finish (the run's)
        self.frames = Frames(run)
        self.persons = [n for n, g in self.engine.groups.items() if isinstance(g, Teacher)]
        self.drive = (False, 0.0, 0.0)      # the page's latest (active, turn, wall time), set by the server
        self._applied: dict[str, tuple] = {}
        self._start = {"load": str(load) if load else None, "laps": laps, "steps": steps}
        self._log = None
        self._pace = None                   # (wall time, tick) the pacing counts from
        self._rate, self._tps = None, 0.0   # (wall time, tick) of the last ticks/s measure
        self._reports: dict[str, list] = {}
        self._failed: set[tuple] = set()    # (group, key) of the edits a group could not take, told on stderr
        run.before_tick = self.before_tick

    # -- the log ------------------------------------------------------------------------------
    def _write(self, entry: dict) -> None:
        if self._log is None:
            out = Path(self.run.out)
            start = dict(self._start)
            if start["load"]:
                shutil.copyfile(start["load"], out / "weights_start.npz")
                start["load"] = "weights_start.npz"
            self._log = open(out / "inputs.jsonl", "a", buffering=1)
            self._log.write(json.dumps({"tick": 0, "input": "start", **start}) + "\n")
        self._log.write(json.dumps({"tick": int(self.engine.t), **entry}) + "\n")

    def close(self) -> None:
        if self._log is None and self.run.status != "not started":   # a session with no tick has its log too
            self._write({"input": "session", "paused": self.paused})
        if self._log is not None:
            self._log.close()
            self._log = None

    # -- from the server's thread --------------------------------------------------------------
    def submit(self, msg: dict, reply) -> None:
        """Queue a message for the next tick boundary, or answer that the run has finished."""
        with self._lock:
            if not self.finished:
                self.inputs.put((msg, reply))
                return
        reply({"type": "error", "message": "the run has finished", "for": msg["type"]})

    def finish(self) -> None:
        """The run has ended: what comes from now on is refused, and what was queued after its last
        tick boundary (never applied, never logged) is answered so."""
        with self._lock:
            self.finished = True
        while True:
            try:
                msg, reply = self.inputs.get_nowait()
            except queue.Empty:
                return
            reply({"type": "error", "message": "the run has finished: not applied", "for": msg["type"]})

    # -- between two ticks --------------------------------------------------------------------
    def before_tick(self, run) -> None:
        """Apply the queued inputs, the dead-man rule, emit due frames; wait while paused or until
        the tick is due (at the pace), still applying what comes meanwhile, in slices of 0.05 s."""
        if self._log is None:
            self._write({"input": "session", "paused": self.paused})
        while True:
            self._drain()
            self._person()
            self.frames.emit(self.status)
            if self.paused and not self.pending_steps:
                self._pace = None
                wait = 0.05
            else:
                wait = self._until_due()
            if wait <= 0 or run._stop:
                break
            try:
                msg, reply = self.inputs.get(timeout=min(wait, 0.05))
                self._apply(msg, reply)
            except queue.Empty:
                pass
        if self.pending_steps:
            self.pending_steps -= 1

    def _until_due(self) -> float:
        """Seconds until this tick is due at the pace (0 when not paced)."""
        if self.speed is None or self.paused:
            self._pace = None
            return 0.0
        now = time.perf_counter()
        if self._pace is None:
            self._pace = (now, self.engine.t)
        t0, tick0 = self._pace
        due = t0 + (self.engine.t - tick0) * self.engine.dt / self.speed
        if now - due > 0.5:                         # too far behind (a slow tick): count from here
            self._pace = (now, self.engine.t)
        return due - now

    def _drain(self) -> None:
        while True:
            try:
                msg, reply = self.inputs.get_nowait()
            except queue.Empty:
                return
            self._apply(msg, reply)

    def _person(self) -> None:
        """The page's drive command, or not driving if it is older than DEAD_MAN, to each person."""
        active, turn, when = self.drive
        if not active or time.perf_counter() - when > DEAD_MAN:
            active, turn = False, 0.0
        state = (bool(active), round(float(turn), 3))
        for name in self.persons:
            if self.engine.groups[name].p.strategy != "person" or self._applied.get(name) == state:
                continue
            self.engine.groups[name].command(*state)
            self._applied[name] = state
            self._write({"input": "person", "group": name, "active": state[0], "turn": state[1]})

    def _apply(self, msg: dict, reply) -> None:
        """One message from the page, at this tick boundary."""
        kind = msg["type"]
        eng = self.engine
        try:
            if kind == "set":
                value = parse_value(msg["value"])
                old, new = set_param(eng, msg["group"], msg["key"], value)
                old, new = _plain(old), _plain(new)
                self._write({"input": "param", "group": msg["group"], "key": msg["key"], "old": old, "new": new})
                reply({"type": "set", "ok": True, "tick": eng.t, "group": msg["group"], "key": msg["key"],
                       "old": old, "new": new})
            elif kind == "learning":
                eng.learning = bool(msg["on"])
                self._write({"input": "learning", "on": eng.learning})
            elif kind in ("pause", "resume"):
                self.paused = kind == "pause"
                self._write({"input": kind})
            elif kind == "step":
                self.paused = True
                self.pending_steps += 1
                self._write({"input": "step"})
            elif kind == "speed":
                self.speed = parse_speed(msg["value"])
                self._pace = None
                self._write({"input": "speed", "value": msg["value"]})
        except NetworkError as exc:
            reply({"type": "error", "message": str(exc), "for": kind})
        except Exception as exc:  # noqa: BLE001 - one message from the page must never end the run
            where = (msg.get("group"), msg.get("key"))
            if where not in self._failed:
                self._failed.add(where)
                print(f"warning: live {kind} {msg}: {exc!r}; nothing changed", file=sys.stderr)
            what = f"{where[0]}.{where[1]} = {msg.get('value')!r}" if kind == "set" else kind
            reply({"type": "error", "message": f"{PAGE}: error: {what} cannot be applied ({type(exc).__name__}: "
                                               f"{exc}); nothing changed", "for": kind})

    def status(self) -> dict:
        """What the page's status line shows."""
        run, eng = self.run, self.engine
        log = run.logs[-1] if run.logs else None
        now = time.perf_counter()
        w0, t0 = self._rate or (now, eng.t)
        if now - w0 > 0.2 or self._rate is None:
            self._tps = (eng.t - t0) / (now - w0) if now > w0 else 0.0
            self._rate = (now, eng.t)
        d = {"type": "status", "tick": eng.t, "ticks_per_s": round(self._tps, 1),
             "realtime_factor": round(self._tps * eng.dt, 3), "time": round(eng.t * eng.dt, 3), "paused": self.paused,
             "learning": eng.learning, "speed": "max" if self.speed is None else self.speed,
             "phase": log.name if log else None, "lap": round(run._laps(), 3), "finished": self.finished,
             "driving": any(self._applied.get(n, (False,))[0] for n in self.persons),
             "persons": [n for n in self.persons if eng.groups[n].p.strategy == "person"]}
        d["report"] = self._report()
        return d

    def _report(self) -> dict:
        """The run's report figures so far (as metrics.json will give them), updated incrementally."""
        out = {}
        for name, rep in self.run.spec.run.report.items():
            vals = self.run.report_vals.get(name, [])
            acc = self._reports.setdefault(name, [0, 0.0, 0, -np.inf, None])   # seen, sum, count, max, last
            for ph, v in vals[acc[0]:]:
                if rep.phases is None or ph in rep.phases:
                    acc[1] += v
                    acc[2] += 1
                    acc[3] = max(acc[3], v)
                    acc[4] = v
            acc[0] = len(vals)
            if acc[2]:
                out[name] = round(float({"last": acc[4], "mean": acc[1] / acc[2], "max": acc[3],
                                         "sum": acc[1]}[rep.reduce]), 4)
        return out


def _plain(v):
    """A parameter value as JSON can hold it."""
    if isinstance(v, (tuple, list)):
        return [_plain(x) for x in v]
    if hasattr(v, "model_dump"):
        return v.model_dump()
    if isinstance(v, np.generic):
        return v.item()
    return v
