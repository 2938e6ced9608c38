"""Running a network into a run directory: phases, progress, recording, metrics, weights.

A run directory holds the resolved network file with its hash (``network.yaml``),
``metrics.json``, ``record.npz`` (the ``record:`` outputs each tick, with tick times),
``weights.npz`` (:meth:`Engine.state_dict`), where a device has a route, ``trajectory.png``, and with
``run.snapshot``, ``panorama.png`` (the last image output with its points marked), and with
``record_sensors``, ``sensors.npz`` (:mod:`neurosim.recording`, played back by the ``replay`` device).
``inputs/`` holds copies of the files the devices read (``inputs.json``: their hashes).
In real time (the default with a device on the wall clock, such as ``ros2``) tick ``k`` is due at
``k * dt`` after the start; a tick that ends after its due time is late (``late_ticks``), and the
schedule then restarts from it rather than hurrying the next ones.
Whatever happens — the end, Ctrl-C, SIGTERM or an error mid-way — what was gathered is saved,
each file atomically and ``metrics.json`` last, with the signals deferred until the save is done
(docs/reliability.md).
"""
from __future__ import annotations

import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm
from tqdm.contrib import DummyTqdmFile

from neurosim.engine import Engine
from neurosim.errors import DeviceStopped, Diverged, Loc, NetworkError, ShapeError
from neurosim.fileio import json_text, save_figure, save_npz, sha256, write_text
from neurosim.limits import check_bytes, human
from neurosim.rundir import HEADER, RunDir, copy_inputs
from neurosim.runspec import PhaseParams
from neurosim.signals import stopping_signals
from neurosim.spec import NetworkSpec


REDUCE = {"last": lambda a: a[-1], "mean": np.mean, "max": np.max, "sum": np.sum}
#: every how many ticks a run looks for NaN or infinite weights, states and outputs, and stops
#: (:class:`~neurosim.errors.Diverged`) if it finds any: a diverged network computes nothing more
#: (a check: 32 us on the 2-D network, 0.1 % of its 100 ticks; 56 us on the PyBullet main job's)
FINITE_EVERY = 100


def check_phases(engine: Engine, phases) -> None:
    """Apply every phase's ``set:`` to the built network in turn, then put the parameters back.

    The loader has checked each value; this also catches what only the built network knows (a
    value that would change a shape, such as a list of another length for ``constant.value``),
    so that such a phase stops the run before its first tick. Between the two, no tick runs.
    """
    saved = {}
    try:
        for ph in phases:
            for gname, changes in ph.set.items():
                saved.setdefault(gname, {})
                for k in changes:
                    saved[gname].setdefault(k, getattr(engine.groups[gname].p, k))
                engine.set_params(gname, changes, ph.set_locs.get(gname))
    finally:
        for gname, values in saved.items():
            engine.set_params(gname, values)


def check_snapshot(engine: Engine, spec: NetworkSpec) -> None:
    """Refuse a ``run.snapshot`` whose ``image`` is not an image output, (H, W) or (H, W, 3), or whose
    ``points`` are not (row, column) pairs: found before the first tick, not when the run saves."""
    snap = spec.run.snapshot
    if snap is None:
        return
    shape = engine.output(snap.image).shape[1:]
    if not (len(shape) == 2 or (len(shape) == 3 and shape[2] in (3, 4))):
        raise NetworkError(f"{snap.image} is not an image: its values are {shape}, not (H, W) or (H, W, 3)",
                           spec.run.where("run.snapshot.image", Loc(str(spec.path))), key="run.snapshot.image")
    if snap.points and engine.output(snap.points)[0].size % 2:
        raise NetworkError(f"{snap.points} does not hold (row, column) pairs: it has an odd number of values",
                           spec.run.where("run.snapshot.points", Loc(str(spec.path))), key="run.snapshot.points")


def warn(text: str) -> None:
    """Print a warning on stderr; a stderr closed or broken (``neurosim run ... 2>&1 | head``) must not
    keep a run from being saved."""
    try:
        print(text, file=sys.stderr)
    except (OSError, ValueError):
        pass


def default_run_dir(spec: NetworkSpec) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    base = Path("runs") / f"{spec.name}-{stamp}"
    path, i = base, 1
    while path.exists():
        i += 1
        path = Path(f"{base}-{i}")
    return path


@dataclass
class PhaseLog:
    """What one phase of a run did: its ticks, laps and the device's poses, ``(B, 3)`` each tick."""

    name: str
    learning: bool
    evaluate: bool
    start: int
    ticks: int = 0
    laps: float = 0.0
    poses: list = field(default_factory=list)
    lap0: float | None = None                  # the lap count at the phase's start, while it runs

    def track(self) -> np.ndarray:
        """``(ticks, 3)``: the first robot's x, y and heading at each tick of the phase."""
        if not self.poses:                     # a phase a cap or a signal left without a tick
            return np.zeros((0, 3))
        return np.asarray(self.poses, dtype=float).reshape(len(self.poses), -1, 3)[:, 0]



def _round_laps(laps: float) -> float:
    """Laps to 3 decimals; a robot that backed a little over its start has done 0 laps, not -0."""
    return round(laps, 3) + 0.0

class Run:
    """One run of a network: the engine, the phases, and everything gathered on the way.

    Parameters
    ----------
    spec : NetworkSpec
    out : path-like, optional
        Run directory (default ``runs/<name>-<time>``).
    steps : int, optional
        With no phases: ticks to run; with phases: a cap on the total.
    laps : float, optional
        Laps of the first phase (the training laps).
    load : path-like, optional
        A ``weights.npz`` to start from.
    seed : int, optional
        Overrides the network's seed (in the run directory's network.yaml too).
    realtime : bool, optional
        Pace ticks to the wall clock (default: when a device asks for it).
    record_sensors : bool
        Record what the devices give the network into ``sensors.npz``.
    force : bool
        Clear ``out`` first if it holds an earlier run: that run's own files (neurosim/rundir.py), nothing
        else. Without it a directory that holds anything is refused; with it, one that holds anything
        but a run.
    """

    def __init__(self, spec: NetworkSpec, out=None, steps: int | None = None, laps: float | None = None,
                 load=None, quiet: bool = False, realtime: bool | None = None, seed: int | None = None,
                 record_sensors: bool = False, force: bool = False):
        if seed is not None:
            spec = spec.with_seed(seed)      # network.yaml and the hash say the seed that ran
        self.spec = spec
        self.out = Path(out) if out else default_run_dir(spec)
        self.quiet = quiet
        self.force = force
        self.signum: int | None = None      # the signal that stopped the run, if one did
        devices = None
        if record_sensors:
            from neurosim.recording import RecordingDevice
            devices = {n: RecordingDevice(d) for n, d in Engine._make_devices(spec).items()}
        self.record_sensors = record_sensors
        self.engine = Engine(spec, devices=devices)
        self.realtime = (any(getattr(d, "realtime", False) for d in self.engine.devices.values())
                         if realtime is None else realtime)
        try:
            self._setup(load, steps, laps)
        except BaseException:                   # a refused --load or phase leaves no device open
            self.engine.close()
            raise

    def _setup(self, load, steps: int | None, laps: float | None) -> None:
        spec = self.spec
        #: the weights the run started from (``--load``): their path and SHA-256, in metrics.json
        self.loaded = None
        if load:
            self.engine.load(load)
            self.loaded = {"path": str(Path(load).resolve()), "sha256": sha256(load)}
        run = spec.run
        self.phases = [ph.model_copy() for ph in run.phases] or [PhaseParams(name="run", steps=run.steps)]
        if laps is not None:
            self.phases[0].laps = laps
            self.phases[0].steps = None
        if steps is not None and not run.phases:
            self.phases[0].steps = steps
        self.max_total = steps if (steps is not None and run.phases) else None
        check_phases(self.engine, self.phases)
        check_snapshot(self.engine, self.spec)
        dev_name = spec.run_device()
        self.device = self.engine.devices.get(dev_name) if dev_name else None
        self.route = self.device.route() if self.device is not None else None
        self._check_laps(laps is not None)
        self._check_evaluate()
        self.logs: list[PhaseLog] = []
        self.record = {f"{g}.{o}": [] for g, o, _ in spec.record}
        self.report_vals = {name: [] for name in run.report}
        self.centres_ref = run.centres
        self.centre_hits: list = []
        self.overruns = 0
        self.wall = 0.0
        self.status = "not started"
        self.stop_reason: str | None = None
        #: Called with the run before each tick, between two ticks (``neurosim live``'s page and
        #: replay: inputs applied at tick boundaries, pauses); it may block.
        self.before_tick = None

    def _check_laps(self, from_option: bool) -> None:
        """Refuse a phase of laps that nothing would end (no max_steps): no device counts laps, or
        the route is open (driven once at most) and the phase asks for more than one lap."""
        counted = self.route is not None and hasattr(self.device, "laps")
        for i, ph in enumerate(self.phases):
            if ph.laps is None or ph.max_steps is not None or (counted and (self.route.closed or ph.laps <= 1)):
                continue
            why = ("the network has no device with a route to count them: give steps (or max_steps)" if not counted
                   else "the device's route is open: a robot drives it once at most (1 lap): give at most 1 lap, "
                        "steps or max_steps")
            option = from_option and i == 0
            where = Loc(str(self.spec.path))
            raise NetworkError(f"phase {ph.name!r} lasts {ph.laps:g} laps, but {why}",
                               where if option else self.spec.run.where(f"run.phases.{i}", where),
                               key="--laps" if option else f"run.phases.{i}.laps")

    def _check_evaluate(self) -> None:
        """Refuse a phase that evaluates the trajectory (``evaluate: true``) when there is no route to
        measure it against: it would report no e_t or e_p and say nothing."""
        for i, ph in enumerate(self.phases):
            if ph.evaluate and self.route is None:
                raise NetworkError(f"phase {ph.name!r} evaluates the trajectory against a route (evaluate: true), but "
                                   "the network has no device with a route", self.spec.run.where(
                                       f"run.phases.{i}", Loc(str(self.spec.path))), key=f"run.phases.{i}.evaluate")

    def check_record_size(self) -> None:
        """Refuse a ``record:`` that would pass the memory limit over the ticks the phases will run
        (those of ``steps`` or ``max_steps``; a phase of laps alone is not counted), before the run
        directory is made."""
        spec = self.spec
        if not spec.record:
            return
        ticks = sum(ph.steps if ph.steps is not None else (ph.max_steps or 0) for ph in self.phases)
        if self.max_total is not None:
            ticks = min(ticks, self.max_total) if ticks else self.max_total
        per_tick = sum(self.engine.groups[g].out[o].nbytes for g, o, _ in spec.record)
        try:
            check_bytes(float(ticks) * per_tick, f"recording {len(spec.record)} outputs for {ticks:,} ticks "
                                                 f"({human(per_tick)} a tick)")
        except ShapeError as exc:
            raise NetworkError(f"{exc}; record fewer outputs or run fewer ticks", spec.record[0][2],
                               key="record") from None

    # -- the loop -------------------------------------------------------------------------------
    def _has_pose(self) -> bool:
        if self.device is None:
            return False
        try:
            self.device.pose()
            return True
        except NotImplementedError:
            return False

    def _laps(self) -> float:
        if self.device is None or not hasattr(self.device, "laps"):
            return 0.0
        return float(np.asarray(self.device.laps())[0])

    def _end_phase_laps(self) -> None:
        """Count the laps of the phase under way, once: when it ends, or when a signal, an error or
        a stopped device cuts it short (so that the saved metrics and the figure's legend say how
        far it got)."""
        log = self.logs[-1] if self.logs else None
        if log is not None and log.lap0 is not None:
            log.laps, log.lap0 = self._laps() - log.lap0, None

    def _report_now(self) -> dict:
        out = {}
        for name, rep in self.spec.run.report.items():
            v = self.engine.output(rep.output)
            out[name] = float(np.asarray(v).reshape(v.shape[0], -1)[0, 0])
        return out

    def execute(self) -> dict:
        """Run every phase and return the metrics written to ``metrics.json`` (once: a second call is
        a NetworkError; before, with ``force``, it cleared the first run and went on from its last
        tick with the devices closed).

        Whatever happens, what was gathered is saved; an error or Ctrl-C is then re-raised. From
        the moment the run directory is created until its last file is written, SIGINT and SIGTERM
        only ask the run to stop between two ticks (a second one, while ticking, stops the tick at
        once); during the save they are deferred. The devices are closed at the end.
        """
        if self.status != "not started":
            raise NetworkError(f"this Run has run already (status {self.status}, into {self.out}); a Run runs once: "
                               "make another", Loc(str(self.spec.path)))
        if self.before_tick is None:          # a live session or a replay records what it is shown
            self.check_record_size()
        previous = self._catch_signals()
        try:
            lock = RunDir(self.out, self.force).acquire()
        except BaseException:
            self._restore_signals(previous)
            self.engine.close()
            raise
        eng = self.engine
        bar, stderr = None, sys.stderr
        t0 = self._t0 = due = time.perf_counter()
        try:
            write_text(self.out / "network.yaml",
                       f"{HEADER}{self.spec.digest()}\n" + self.spec.resolved_yaml())
            copy_inputs(self.out, eng)
            has_pose = self._has_pose()
            total_budget = sum((ph.steps or 0) for ph in self.phases)
            bar = tqdm(total=total_budget or None, disable=self.quiet, unit="tick", dynamic_ncols=True,
                       desc=self.spec.name, mininterval=0.5, file=stderr)
            if not self.quiet:                  # a warning printed during the ticks goes above the bar
                sys.stderr = DummyTqdmFile(stderr)
            t0 = self._t0 = due = time.perf_counter()
            self.status = "running"
            self._ticking = True
            for ph in self.phases:
                for gname, changes in ph.set.items():
                    eng.set_params(gname, changes, ph.set_locs.get(gname))
                eng.learning = ph.learning
                log = PhaseLog(ph.name, ph.learning, ph.evaluate, eng.t)
                self.logs.append(log)
                lap0 = log.lap0 = self._laps()
                quiet = 0                               # ticks in a row with ph.quiet off
                while not self._phase_over(ph, log, lap0, quiet):
                    if self.before_tick is not None:
                        self.before_tick(self)
                    if self._stop:
                        raise KeyboardInterrupt
                    reason = next((r for r in (d.done() for d in eng.devices.values()) if r), None)
                    if reason:
                        self.stop_reason = reason
                        raise DeviceStopped(reason, eng.t)
                    eng.step()
                    if eng.t == 1:                      # once: every group wrote what it declared
                        eng.check_outputs()
                    log.ticks += 1
                    if ph.quiet is not None:
                        on = float(np.asarray(eng.output(ph.quiet)).reshape(-1)[0]) > 0.5
                        quiet = 0 if on else quiet + 1
                    self._gather(log, has_pose)
                    if eng.t % FINITE_EVERY == 0 and (bad := self._non_finite()):
                        self.stop_reason = f"diverged: {', '.join(bad)}"
                        raise Diverged(bad, eng.t)
                    if self.realtime:
                        due = self._wait_until(due + eng.dt)
                    bar.update(1)
                    if eng.t % 50 == 0 and not self.quiet:
                        bar.set_postfix(self._postfix(ph, lap0), refresh=False)
                self._end_phase_laps()
            self.status = "finished"
        except KeyboardInterrupt:
            self.status = "interrupted"
            raise
        except Diverged:
            self.status = "diverged"
            raise
        except DeviceStopped:
            self.status = "stopped"
            raise
        except BaseException as exc:
            self.status = "failed"
            self.stop_reason = f"{type(exc).__name__}: {exc}"[:1000]     # in metrics.json: why it failed
            raise
        finally:
            self._ticking = False               # from here a signal is only noted: the save is never cut
            try:
                for dev in eng.devices.values():         # a real robot stops before anything is saved
                    dev.pause()
                self.wall = time.perf_counter() - t0
                try:
                    self._end_phase_laps()          # a phase cut short
                except Exception:                   # a broken device: the save goes on without its laps
                    pass
                sys.stderr = stderr
                if bar is not None:
                    try:
                        bar.close()
                    except (OSError, ValueError):   # its stderr broken (| head): the save goes on
                        pass
                self.save()
            finally:
                self._restore_signals(previous)
                lock.release()
                self.engine.close()
        return self.metrics_cache

    def _phase_over(self, ph, log: PhaseLog, lap0: float, quiet: int) -> bool:
        """Whether phase ``ph`` ends before another tick: its steps or laps are done (and the
        teacher has been quiet long enough, with ``quiet:``), or a bound is reached."""
        done = ((ph.steps is not None and log.ticks >= ph.steps)
                or (ph.laps is not None and self._laps() - lap0 >= ph.laps))
        return ((done and (ph.quiet is None or quiet >= ph.quiet_ticks))
                or (ph.max_steps is not None and log.ticks >= ph.max_steps)
                or (ph.steps is None and ph.laps is None and ph.max_steps is None)
                or (self.max_total is not None and self.engine.t >= self.max_total))

    def _gather(self, log: PhaseLog, has_pose: bool) -> None:
        """What a tick adds to the run: the pose, the recorded outputs, the report's values, the
        winning centre."""
        eng = self.engine
        if has_pose:
            log.poses.append(np.array(self.device.pose(), copy=True))
        for key, buf in self.record.items():
            buf.append(np.array(eng.output(key), copy=True))
        if self.report_vals:
            for name, v in self._report_now().items():
                self.report_vals[name].append((log.name, v))
        if self.centres_ref and has_pose:
            self.centre_hits.append(int(np.argmax(eng.output(self.centres_ref)[0]))
                                    if np.any(eng.output(self.centres_ref)[0]) else -1)

    def _wait_until(self, due: float) -> float:
        """Sleep until ``due`` (perf_counter seconds), in slices so that a Ctrl-C acts within 0.1 s;
        the next tick's schedule: ``due``, or now when late (an overrun, counted)."""
        lag = due - time.perf_counter()
        if lag <= 0:
            self.overruns += 1
            return time.perf_counter()
        while lag > 0 and not self._stop:
            time.sleep(min(lag, 0.1))
            lag = due - time.perf_counter()
        return due

    def _non_finite(self) -> list[str]:
        """The link weights (``link:<name>``, as :meth:`Engine.state_dict` names them) and group
        outputs (``group.output``) that hold a NaN or an infinity (a group's state that diverges
        shows in its outputs; reading the states would copy them)."""
        eng = self.engine
        bad = [f"link:{link.name}" for link in eng.links if link.W is not None and not np.isfinite(link.W).all()]
        return bad + [f"{n}.{o}" for n, g in eng.groups.items() for o, v in g.out.items()
                      if np.asarray(v).dtype.kind in "fc" and not np.isfinite(v).all()]

    def _catch_signals(self) -> dict | None:
        """SIGINT, SIGTERM and SIGHUP stop the run between two ticks (a second one, while ticking, at
        once); a SIGHUP that is ignored (``nohup``) stays ignored."""
        self._stop = False
        self._ticking = False
        if threading.current_thread() is not threading.main_thread():
            return None

        def on_signal(signum, frame):
            if self._stop and self._ticking:
                raise KeyboardInterrupt
            self._stop = True
            self.signum = self.signum or signum

        return {sig: signal.signal(sig, on_signal) for sig in stopping_signals()}

    @staticmethod
    def _restore_signals(previous: dict | None) -> None:
        for sig, handler in (previous or {}).items():
            signal.signal(sig, handler)

    def _postfix(self, ph, lap0) -> dict:
        """Progress-bar fields: phase, lap, the report figures so far, and the real-time factor."""
        d = {"phase": ph.name}
        if self.route is not None:
            d["lap"] = f"{self._laps() - lap0:.2f}"
        for name, rep in self.spec.run.report.items():
            vals = [v for p, v in self.report_vals[name] if rep.phases is None or p in rep.phases]
            if vals:
                d[name] = f"{REDUCE[rep.reduce](np.asarray(vals)):.3g}"
        wall = time.perf_counter() - self._t0
        if wall > 0:
            d["rt"] = f"{self.engine.t * self.engine.dt / wall:.2g}x"
        return d

    # -- saving ---------------------------------------------------------------------------------
    def metrics(self) -> dict:
        ticks = self.engine.t
        m = {"status": self.status, "network": self.spec.name, "hash": self.spec.digest(),
             "seed": self.engine.seed, "ticks": ticks, "wall_s": round(self.wall, 3),
             "ticks_per_s": round(ticks / self.wall, 1) if self.wall > 0 else None,
             "realtime_factor": round(ticks * self.engine.dt / self.wall, 3) if self.wall > 0 else None,
             "phases": [{"name": lg.name, "ticks": lg.ticks, "laps": _round_laps(lg.laps), "learning": lg.learning,
                         "evaluate": lg.evaluate} for lg in self.logs]}
        if self.loaded:
            m["loaded"] = self.loaded
        if self.stop_reason:
            m["stop_reason"] = self.stop_reason
        if self.realtime:
            m["overruns"] = m["late_ticks"] = self.overruns
            m["tick_rate_requested_hz"] = round(1.0 / self.engine.dt, 3)
            m["tick_rate_hz"] = m["ticks_per_s"]
        for name, rep in self.spec.run.report.items():
            vals = [v for ph, v in self.report_vals[name] if rep.phases is None or ph in rep.phases]
            if vals:
                m[name] = float(REDUCE[rep.reduce](np.asarray(vals)))
        if self.route is not None:
            from neurosim.analysis.metrics import trajectory_metrics
            if any(ls.params.learn for ls in self.spec.links):   # nothing learnable, nothing trained
                m["laps_trained"] = _round_laps(sum(lg.laps for lg in self.logs if lg.learning))
            m["laps_tested"] = _round_laps(sum(lg.laps for lg in self.logs if lg.evaluate))
            m.update(self.outside_metrics(m))
            # a NaN row between evaluation phases, so that no segment joins two of them
            pieces = [lg.track()[:, :2] for lg in self.logs if lg.evaluate and lg.poses]
            if sum(len(p) for p in pieces) >= 2:
                gap = np.full((1, 2), np.nan)
                test = np.concatenate([x for p in pieces for x in (p, gap)][:-1])
                m.update(trajectory_metrics(test, self.route, self.engine.dt))
        if self.device is not None:
            m.update(self.device_metrics(m))
            m.update(self.device.metrics())
        return m

    def outside_metrics(self, m: dict) -> dict:
        """Ticks the robot spent outside the arena's bounds (those of the basin analysis).

        Adds ``outside_ticks`` to each phase's entry of ``m["phases"]``; returns the total
        ``outside_ticks``, ``outside_ticks_eval`` (the evaluated phases) and ``left_arena``, 1.0 when
        the robot was outside on any tick of the run (so that its mean over seeds is the share of
        runs that left), else 0.0.
        """
        from neurosim.analysis.basin import bounds
        from neurosim.analysis.metrics import outside

        lo, hi = bounds(self.device.summary(), self.route)
        counts = [int(outside(lg.track(), lo, hi).sum()) for lg in self.logs]
        for entry, n in zip(m["phases"], counts):
            entry["outside_ticks"] = n
        total = sum(counts)
        return {"outside_ticks": total,
                "outside_ticks_eval": sum(n for n, lg in zip(counts, self.logs) if lg.evaluate),
                "left_arena": float(total > 0)}

    def device_metrics(self, m: dict) -> dict:
        extra = {}
        summary = self.device.summary()
        width = summary.get("robot_width")
        if width and "max_deviation" in m:
            extra["max_deviation_widths"] = round(m["max_deviation"] / width, 3)
        camera = self.device.sensors().get("panorama")  # declared with its frame period
        every = camera.every if camera is not None else None
        if every:                                       # the device renders once every `every` ticks
            extra["perception_hz"] = round(1.0 / (every * self.engine.dt), 3)           # per simulated second
            if self.wall > 0:
                extra["perception_hz_wall"] = round(np.ceil(self.engine.t / every) / self.wall, 2)  # per wall second
        return extra

    def snapshot(self, path: Path) -> None:
        """``run.snapshot``: the last image (grey) with its points of interest marked, to ``path``."""
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        snap = self.spec.run.snapshot
        img = np.asarray(self.engine.output(snap.image))[0]
        h, w = img.shape[:2]
        fig, ax = plt.subplots(figsize=(min(16.0, max(4.0, w / 60)), max(1.5, min(16.0, w / 60) * h / w + 0.6)))
        ax.imshow(img, cmap="gray", vmin=0.0, vmax=1.0, aspect="equal", interpolation="nearest")
        title = f"{snap.image} at tick {self.engine.t}"
        if snap.points:
            pts = np.asarray(self.engine.output(snap.points))[0].reshape(-1, 2)
            pts = pts[(pts >= 0).all(axis=1)]
            ax.scatter(pts[:, 1], pts[:, 0], s=40, facecolors="none", edgecolors="#ff3020", linewidths=1.2)
            title += f"; {len(pts)} {snap.points}"
        ax.set_title(title, fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
        fig.tight_layout()
        save_figure(fig, path, dpi=100)
        plt.close(fig)

    def save(self) -> None:
        """Write weights, record, figures and, last, metrics.json (each atomically; a figure that fails
        is skipped with a warning). A file that cannot be written (a full disk, a group whose
        ``state_dict`` fails) does not keep the others from being written: metrics.json names it
        (``unsaved``), and its error is raised once metrics.json is written."""
        unsaved: dict[str, OSError] = {}

        def attempt(name: str, write) -> None:
            try:
                write(self.out / name)
            except OSError as exc:
                unsaved[name] = exc
        try:
            state = self.engine.state_dict()
        except Exception as exc:             # a group type's bug: the rest is saved, its error raised after
            state, unsaved["weights.npz"] = {}, exc
        else:
            attempt("weights.npz", self.engine.save)
        poses = [p for lg in self.logs for p in lg.poses]
        # the ticks recorded in full: Ctrl-C may land after a tick, between two of its appends
        n = min([len(v) for v in self.record.values()] + ([len(poses)] if poses else []), default=self.engine.t)
        record_error = None
        try:
            rec = {k: np.stack(v[:n]) for k, v in self.record.items() if n}
            rec["t"] = np.arange(1, n + 1) * self.engine.dt
            if poses:
                rec["pose"] = np.asarray(poses[:n])            # (T, B, 3) like every record
            attempt("record.npz", lambda path: save_npz(path, rec))
        except MemoryError:                  # the stacked copy: the weights and metrics are still saved
            rec = None
            record_error = f"record.npz not written: its {n:,} ticks do not fit in memory a second time"
            warn(f"warning: {record_error}")
        if self.record_sensors:
            from neurosim.recording import save as save_sensors
            attempt("sensors.npz", lambda path: save_sensors(path, self.engine.devices))
        metrics = self.metrics()
        non_finite = [k for k, v in state.items() if v.dtype.kind in "fc" and not np.isfinite(v).all()]
        first = {}                           # each recorded output's first tick (0-based) with a NaN or an infinity
        for k, v in (rec or {}).items():
            bad = ~np.isfinite(v).reshape(len(v), -1).all(axis=1) if v.dtype.kind in "fc" and v.size else ()
            if np.any(bad):
                first[k] = int(np.argmax(bad))
        if non_finite or first:              # a network that diverged: say so, not only numpy's warnings
            metrics["non_finite"] = non_finite
            metrics["non_finite_from"] = first
            since = ", ".join(f"{k} from tick {tick}" for k, tick in sorted(first.items(), key=lambda kv: kv[1])[:3])
            warn(f"warning: the run diverged: {', '.join(non_finite[:3]) or 'no weights'}"
                 f"{' ...' if len(non_finite) > 3 else ''} hold NaN or infinite values"
                 f"{f' (recorded: {since})' if since else ''}; metrics.json: non_finite; --load, basin and field "
                 "refuse such weights")
        if record_error:
            metrics["record_error"] = record_error
        def figure(name: str, draw) -> None:
            try:
                draw(self.out / name)
            except OSError as exc:    # a full disk: said with the other files not written
                unsaved[name] = exc
            except Exception as exc:  # noqa: BLE001 - a figure must never lose the run's data
                warn(f"warning: {name} not written: {exc}")
        if self.route is not None and any(lg.poses for lg in self.logs):
            from neurosim.analysis.plots import trajectory_figure
            figure("trajectory.png", lambda path: trajectory_figure(self, path))
        if self.spec.run.snapshot is not None and self.engine.t > 0:
            figure("panorama.png", self.snapshot)
        if unsaved:
            metrics["unsaved"] = {name: getattr(exc, "strerror", None) or str(exc) for name, exc in unsaved.items()}
        write_text(self.out / "metrics.json", json_text(metrics))   # last: the run is complete
        self.metrics_cache = metrics
        if unsaved:
            warn(f"warning: {', '.join(unsaved)} not written ({next(iter(metrics['unsaved'].values()))}); the "
                 f"rest of the run is saved in {self.out} (metrics.json: unsaved)")
            raise next(iter(unsaved.values()))
