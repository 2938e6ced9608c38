"""The ``run:`` section of a network file: phases, reported figures, snapshot and basin grid (docs/run-directory.md).

:class:`RunParams` declares the section; :func:`check_run` checks its references to groups and
devices once the groups are known, so that a bad phase stops the load, not the run.
"""
from __future__ import annotations

from typing import Any, Literal

from pydantic import PrivateAttr

from neurosim.errors import Loc, NetworkError
from neurosim.params import Field, Params, validate
from neurosim.yamlio import LocDict, closest, loc_of, require_mapping


#: Keys ``metrics.json`` holds besides the ``report:`` figures (neurosim/run.py and the devices write
#: them): a report of one of these names would overwrite one or be overwritten, so it is refused.
METRIC_KEYS = frozenset({
    "status", "network", "hash", "seed", "ticks", "wall_s", "ticks_per_s", "realtime_factor", "phases",
    "stop_reason", "overruns", "late_ticks", "tick_rate_requested_hz", "tick_rate_hz", "laps_trained",
    "laps_tested", "outside_ticks", "outside_ticks_eval", "left_arena", "e_t", "e_t_integral", "e_p",
    "max_deviation", "max_deviation_widths", "perception_hz", "perception_hz_wall", "non_finite", "non_finite_from", "record_error", "loaded",
    # the devices' own (Device.metrics)
    "bridge_problems", "commands", "commands_not_sent", "commands_sent", "connections", "disconnected_s",
    "recorded_device", "replayed_from", "stale_ticks", "zero_commands"})


class PhaseParams(Params):
    """One phase of a run: it lasts ``steps`` ticks, or ``laps`` laps of the route (``max_steps``
    capping them), or ``max_steps`` ticks when it has neither (the loader refuses a phase with
    none of the three, or with both steps and laps)."""

    name: str = Field("run", description="label of the phase in metrics and figures")
    steps: int | None = Field(None, ge=0, description="ticks in this phase")
    laps: float | None = Field(None, ge=0, description="laps of the device's route in this phase")
    max_steps: int | None = Field(None, ge=1, description="stop after this many ticks even if laps are not done")
    learning: bool = Field(True, description="false freezes every group's learning in this phase")
    evaluate: bool = Field(False, description="measure the trajectory against the route in this phase (e_t, e_p ...)")
    quiet: str | None = Field(None, description="an output (e.g. teacher.active): once its steps or laps are done, "
                                                "the phase goes on until its first neuron has been <= 0.5 for "
                                                "quiet_ticks ticks in a row (max_steps, required, caps it)")
    quiet_ticks: int = Field(0, ge=0, description="ticks in a row that `quiet` must have been off before the phase ends")
    set: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="group parameters changed when the phase starts: {group: {param: value}}; "
                                          "any but a group's shape parameters and device (see neurosim groups TYPE)")
    #: where each value of ``set`` is written: {group: {param: Loc}} (filled by :func:`check_run`)
    _set_locs: dict = PrivateAttr(default_factory=dict)

    @property
    def set_locs(self) -> dict:
        return self._set_locs


class ReportParams(Params):
    """One entry of ``run.report``: a figure for metrics.json and the progress bar, read from an output."""

    output: str = Field(..., description="'group' or 'group.output' (its first neuron is read)")
    reduce: Literal["last", "mean", "max", "sum"] = Field("last", description="how ticks are summarised")
    phases: list[str] | None = Field(None, description="only ticks of these phases (default: all)")


class SnapshotParams(Params):
    """``run.snapshot``: an image output saved as ``panorama.png`` at the end of a run."""

    image: str = Field(..., description="a 2-D image output (e.g. camera.image), drawn in grey")
    points: str | None = Field(None, description="an (N, 2) row/column output (e.g. poi.points) marked on the "
                                                 "image; rows with a negative coordinate are skipped")


class BasinParams(Params):
    """``run.basin``: the grid of starts of ``neurosim basin`` and of the teachers experiment.

    The command line's ``--grid/--headings/--steps`` (``--basin-*`` for the experiment) override
    it. The defaults suit the 2-D world; a rendered camera costs a panorama per start and tick, so
    a PyBullet network sets a coarse grid here.
    """

    # the bounds: the command line's (neurosim/cli.py: at most 10^6 ticks), a grid that fits memory
    grid: int = Field(10, ge=1, le=1000, description="starts per side of the grid over the world")
    headings: int = Field(4, ge=1, le=360, description="headings per grid point")
    steps: int = Field(2000, ge=1, le=10 ** 6, description="ticks each start is run")
    extend: int = Field(0, ge=0, le=100, description="while a start is unsettled (its last window's halves differ), run "
                                             "the starts on by a window, at most this many times (0: never)")

    def given(self, grid: int | None, headings: int | None, steps: int | None,
              extend: int | None = None) -> "BasinParams":
        """This grid with the command line's values put in where they were given (not None)."""
        flags = {"grid": grid, "headings": headings, "steps": steps, "extend": extend}
        return self.model_copy(update={k: v for k, v in flags.items() if v is not None})


class RunParams(Params):
    """The ``run:`` section: how long a run lasts and in which phases.

    A run directory (``neurosim run FILE --out DIR``) holds ``network.yaml`` (the resolved file),
    ``metrics.json`` (ticks, phases, the ``report:`` figures; with a route, ``laps_tested`` and
    e_t, e_p of the evaluated phases, and ``laps_trained`` when the network has a learnable link),
    ``weights.npz`` and ``record.npz``. ``record.npz`` holds, for each entry of the top-level
    ``record:`` list, the key ``group.output`` (``places`` is saved as ``places.<its first
    output>``) with shape ``(T, B, *output shape)``: T ticks, B robots (1 in a run); ``t``, the
    time at the end of each tick, shape ``(T,)``; and with a device that has a pose, ``pose``,
    shape ``(T, B, 3)``: x, y in the world's unit and the heading in degrees. See
    docs/run-directory.md.
    """

    steps: int = Field(1000, ge=0, description="ticks of a run that has no phases")
    device: str | None = Field(None, description="device whose laps and pose are measured (default: the first)")
    phases: list[PhaseParams] = Field(default_factory=list, description="successive phases")
    report: dict[str, ReportParams] = Field(default_factory=dict, description="figures for metrics.json and the progress bar")
    centres: str | None = Field(None, description="a one-hot output (e.g. places.winner): trajectory.png marks "
                                                  "the mean position of each of its winners")
    snapshot: SnapshotParams | None = Field(None, description="the last value of an image output (and points "
                                                              "on it) written to panorama.png")
    basin: BasinParams = Field(default_factory=BasinParams, description="grid of starts of the basin analysis")
    #: where some keys are written: {"run.snapshot.image": Loc, "run.phases.0": Loc} (filled by :func:`check_run`)
    _locs: dict = PrivateAttr(default_factory=dict)

    def where(self, key: str, default: Loc) -> Loc:
        """The place of ``key`` (``run.snapshot.image``, ``run.phases.0``) in the network file, else ``default``."""
        return self._locs.get(key, default)


def check_run(data: dict, groups: dict, devices: dict) -> RunParams:
    """Validate ``data['run']`` and its references to the network's groups and devices."""
    from neurosim.spec import split_ref   # spec.py imports RunParams from here
    top = data.loc
    run_raw = data.get("run")
    run = validate(RunParams, require_mapping(run_raw, "run", loc_of(data, "run", top)), "run", loc_of(data, "run", top))
    if run.device is not None and run.device not in devices:
        raise NetworkError(f"no device named {run.device!r}{closest(run.device, devices)}",
                           loc_of(run_raw, "device", top), key="run.device")
    for rname, rep in run.report.items():
        split_ref(rep.output, f"run.report.{rname}", loc_of(run_raw, "report", top), groups, f"run.report.{rname}")
    if run.centres:
        split_ref(run.centres, "run.centres", loc_of(run_raw, "centres", top), groups, "run.centres")
    if run.snapshot:
        snap_raw = run_raw.get("snapshot") if isinstance(run_raw, dict) else None
        for key in ("image", "points"):
            if getattr(run.snapshot, key):
                run._locs[f"run.snapshot.{key}"] = where = loc_of(snap_raw, key, loc_of(run_raw, "snapshot", top))
                split_ref(getattr(run.snapshot, key), f"run.snapshot.{key}", where, groups, f"run.snapshot.{key}")
    phases_raw = run_raw.get("phases") if isinstance(run_raw, dict) else None
    run._locs.update({f"run.phases.{i}": loc_of(phases_raw, i, loc_of(run_raw, "phases", top))
                      for i in range(len(run.phases))})
    _check_phases(run.phases, phases_raw, loc_of(run_raw, "phases", top), groups)
    _check_report(run, loc_of(run_raw, "report", top))
    current = {}                                  # each group's parameters as the phases leave them
    for i, ph in enumerate(run.phases):
        ph_loc = loc_of(phases_raw, i, loc_of(run_raw, "phases", top))
        ph_raw = phases_raw[i] if isinstance(phases_raw, list) and isinstance(phases_raw[i], dict) else {}
        set_raw = ph_raw.get("set") if isinstance(ph_raw.get("set"), dict) else {}
        set_loc = loc_of(ph_raw, "set", ph_loc)
        for gname, changes in ph.set.items():
            g_loc = loc_of(set_raw, gname, set_loc)
            if gname not in groups:
                raise NetworkError(f"phase {ph.name!r} sets parameters of an unknown group {gname!r}"
                                   f"{closest(gname, groups)}", g_loc, key=gname)
            changes_raw = set_raw.get(gname)
            locs = {k: loc_of(changes_raw, k, g_loc) for k in changes}
            ph.set_locs[gname] = locs
            cls = groups[gname].cls
            model = cls.Params
            fixed = cls.fixed_params()
            for k in changes:
                if k not in model.model_fields:
                    raise NetworkError(f"phase {ph.name!r}: unknown parameter {k!r} of group {gname!r}"
                                       f"{closest(k, model.model_fields)}", locs[k], key=k)
                if k in fixed:
                    raise NetworkError(f"'{k}' of group '{gname}' {fixed[k]}; a phase cannot change it",
                                       locs[k], key=k)
            # the values too, so that a bad one stops the load rather than the run when the phase starts
            merged = LocDict({**current.get(gname, groups[gname].params.model_dump(by_alias=True)), **changes})
            merged.loc, merged.key_locs = g_loc, locs
            validate(model, merged, f"phase {ph.name!r} sets group {gname!r}", g_loc)
            current[gname] = dict(merged)
    return run


def _check_phases(phases: list[PhaseParams], raw, where, groups: dict) -> None:
    """Each phase ends (steps, laps or max_steps; max_steps with quiet:), once, under its own name."""
    from neurosim.spec import split_ref
    names = {}
    for i, ph in enumerate(phases):
        ph_loc = loc_of(raw, i, where)
        ph_raw = raw[i] if isinstance(raw, list) and isinstance(raw[i], dict) else {}
        key = f"run.phases.{i}"
        if ph.name in names:
            raise NetworkError(f"two phases are named {ph.name!r} (phases {names[ph.name]} and {i}): give each "
                               "its own name (metrics.json and report: phases: tell them apart by it)",
                               loc_of(ph_raw, "name", ph_loc), key=f"{key}.name")
        names[ph.name] = i
        if ph.steps is not None and ph.laps is not None:
            raise NetworkError(f"phase {ph.name!r} has both steps and laps: give one (max_steps caps a phase of laps)",
                               ph_loc, key=key)
        if ph.steps is None and ph.laps is None and ph.max_steps is None:
            raise NetworkError(f"phase {ph.name!r} has neither steps nor laps (nor max_steps): it would run no tick",
                               ph_loc, key=key)
        if ph.quiet:
            split_ref(ph.quiet, f"run.phases[{i}].quiet", ph_loc, groups, f"{key}.quiet")
            if ph.max_steps is None:
                raise NetworkError(f"phase {ph.name!r} has quiet: but no max_steps: the output may never go off, "
                                   "and the phase would never end", loc_of(ph_raw, "quiet", ph_loc), key=f"{key}.quiet")
            if ph.quiet_ticks >= ph.max_steps:
                raise NetworkError(f"quiet_ticks ({ph.quiet_ticks}) must be below max_steps ({ph.max_steps}): "
                                   "the output could never have been off that long",
                                   loc_of(ph_raw, "quiet_ticks", ph_loc), key=f"{key}.quiet_ticks")


def _check_report(run: RunParams, where) -> None:
    """Report names that are not metrics.json's own keys; report phases that exist."""
    phase_names = [ph.name for ph in run.phases] or ["run"]
    for rname, rep in run.report.items():
        if rname in METRIC_KEYS:
            raise NetworkError(f"a report cannot be named {rname!r}: metrics.json has its own {rname!r}; "
                               "choose another name", where, key=f"run.report.{rname}")
        for ph in rep.phases or ():
            if ph not in phase_names:
                raise NetworkError(f"report {rname!r}: no phase named {ph!r}{closest(ph, phase_names)}; "
                                   f"phases: {', '.join(phase_names)}", where, key=f"run.report.{rname}.phases")
