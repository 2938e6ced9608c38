"""No parameter value that passes validation makes a group type or a link kind crash.

For every registered group type (``neurosim.*``) and link kind, and for each of its numeric
parameters, the parameter is set to its declared minimum and its declared maximum (the pydantic
``Field``'s ``ge``/``gt``/``le``/``lt``; an unbounded side is ±1e308 for a float and ±10^30 for an
integer; a list or tuple of numbers gets both ends in each element, and the lowest and the
highest together), and the type's small network is built and run for a few ticks (batch 1). So are
every two parameters of a type at once (each at either end: noise's low and high spanning
-1e308 .. 1e308), all of them at their lowest and all at their highest, and the same values given
to a running network (``Engine.set_params``, which a type's ``params_changed`` sees).

Either it runs (outputs may be non-finite: a value, not a crash) or the loader refuses it with a
:class:`~neurosim.errors.NetworkError` or :class:`~neurosim.errors.ShapeError` (exit 2). Anything
else (OverflowError, a ValueError from numpy or OpenCV, MemoryError, ZeroDivisionError ...) fails
the case, which is named ``type.param=value``.

The networks around a group are those of ``tests/test_params_live.py`` (``CASES`` and ``build``:
one group ``g`` fed from array sources, with an arena2d world or a stub camera where it needs a
device, and the set-up a parameter's live case gives, such as ``dist: uniform`` for noise's
``low``), so nothing needs PyBullet and nothing is skipped. A link kind runs between a constant
source and a ``neurons`` target (``LINK_NETS``); the weights' ``init`` keys are tried on
one_to_all and random links.
"""
from __future__ import annotations

import math
import types
import typing
from typing import Annotated

import numpy as np
import pytest

from neurosim import registry
from neurosim.engine import Engine
from neurosim.errors import NetworkError, ShapeError
from neurosim.links.base import InitSpec
from neurosim.loader import load_network
from neurosim.params import MAX_COUNT
from tests.test_params_live import CASES, build, files  # noqa: F401  (files: the fixture build uses)

registry.load_builtins()
TICKS = 3
HUGE_FLOAT = 1e308
HUGE_INT = 10 ** 30
#: keys that are not the group's own numbers
NOT_PARAMS = {"device", "learning"}


def _bounds(metadata) -> tuple:
    """``(ge, gt, le, lt)`` of a field's or an element's metadata."""
    out = {"ge": None, "gt": None, "le": None, "lt": None}
    for m in metadata:
        for attr in out:
            v = getattr(m, attr, None)
            if v is not None:
                out[attr] = v
    return out["ge"], out["gt"], out["le"], out["lt"]


def _ends(kind: type, metadata) -> list:
    """The lowest and the highest value a number of ``kind`` (int or float) may take."""
    ge, gt, le, lt = _bounds(metadata)
    if kind is int:
        lo = ge if ge is not None else gt + 1 if gt is not None else -HUGE_INT
        hi = le if le is not None else lt - 1 if lt is not None else HUGE_INT
        return [int(lo), int(hi)]
    lo = float(ge) if ge is not None else float(np.nextafter(gt, math.inf)) if gt is not None else -HUGE_FLOAT
    hi = float(le) if le is not None else float(np.nextafter(lt, -math.inf)) if lt is not None else HUGE_FLOAT
    return [lo, hi]


def _members(annotation, metadata=()):
    """``(kind, element metadata, is_sequence, length)`` for each numeric member of ``annotation``."""
    origin = typing.get_origin(annotation)
    if origin is Annotated:
        inner, *extra = typing.get_args(annotation)
        return _members(inner, [*metadata, *[m for e in extra for m in getattr(e, "metadata", [e])]])
    if origin in (typing.Union, types.UnionType):
        return [m for a in typing.get_args(annotation) for m in _members(a, metadata)]
    if annotation in (int, float):
        return [(annotation, list(metadata), False, None)]
    if origin in (list, tuple):
        args = [a for a in typing.get_args(annotation) if a is not Ellipsis]
        length = len(args) if origin is tuple and Ellipsis not in typing.get_args(annotation) else None
        found = []
        for kind, meta, seq, _ in (_members(args[0]) if args else []):
            if not seq:                   # a list of numbers (a list of lists is left out)
                found.append((kind, meta, True, length))
        return found
    return []                                # bool, str, Literal, a model


def _values(annotation, metadata) -> list:
    """The extreme values of a field."""
    out = []
    for kind, meta, seq, length in _members(annotation):
        lo, hi = _ends(kind, [*metadata, *meta] if not seq else meta)
        if not seq:
            out += [lo, hi]
        else:
            n = length or 3
            out += [[lo] * n, [hi] * n, [lo] + [hi] * (n - 1)] + ([[lo, hi]] if length is None else [])
    unique = []
    for v in out:
        if v not in unique:
            unique.append(v)
    return unique


def _numeric_fields(model) -> dict:
    return {(f.alias or n): f for n, f in model.model_fields.items()
            if n not in NOT_PARAMS and _members(f.annotation)}


# -- group types -------------------------------------------------------------------------------------
def _group_cases():
    out = []
    for name in sorted(n for n, c in registry.GROUP_TYPES.items() if c.__module__.startswith("neurosim.")):
        for param, f in _numeric_fields(registry.GROUP_TYPES[name].Params).items():
            for v in _values(f.annotation, f.metadata):
                out.append(pytest.param(name, param, v, {}, id=f"{name}.{param}={v!r}"))
        # the longest period (every's bounds are in a validator, not in its Field), and a phase within it
        # (phase alone cannot exceed every's default of 1)
        out.append(pytest.param(name, "every", MAX_COUNT, {}, id=f"{name}.every={MAX_COUNT}"))
        out.append(pytest.param(name, "phase", MAX_COUNT - 1, {"every": MAX_COUNT},
                                id=f"{name}.phase={MAX_COUNT - 1},every={MAX_COUNT}"))
        out += _combined(name, registry.GROUP_TYPES[name].Params, set(registry.GROUP_TYPES[name].fixed_params()))
    return out


def _combined(name: str, model, fixed: set, skip=("every", "phase")) -> list:
    """Cases of two parameters at once, each at one of its ends (noise's low and high spanning
    -1e308 .. 1e308), and of all of them at their lowest and at their highest (shape parameters,
    ``fixed``, left out of the last two: at their highest the network is refused at once)."""
    ends = {}
    for param, f in _numeric_fields(model).items():
        if param not in skip:
            vals = [v for v in _values(f.annotation, f.metadata) if not isinstance(v, list)][:2] or \
                   [v for v in _values(f.annotation, f.metadata)][:2]
            ends[param] = vals
    out = []
    names = sorted(ends)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            for va in ends[a]:
                for vb in ends[b]:
                    out.append(pytest.param(name, a, va, {b: vb}, id=f"{name}.{a}={va!r},{b}={vb!r}"))
    for k, label in ((0, "lowest"), (-1, "highest")):
        every = {p: v[k] for p, v in ends.items() if p not in fixed}
        if len(every) > 2:
            first, *rest = sorted(every)
            out.append(pytest.param(name, first, every[first], {p: every[p] for p in rest},
                                    id=f"{name}.all_{label}"))
    return out


def _setup(name: str, param: str) -> dict:
    """The set-up the live case of ``param`` gives (so that, say, noise's low is used)."""
    change = CASES[name]["change"].get(param)
    return change if isinstance(change, dict) and "value" in change else {}


def _run(make) -> None:
    """Build with ``make()`` and run TICKS ticks; NetworkError and ShapeError are refusals."""
    eng = None
    try:
        eng = make()
        for _ in range(TICKS):
            eng.step()
    except (NetworkError, ShapeError):
        pass
    finally:
        if eng is not None:
            eng.close()


def _merged_setup(name: str, param: str, extra: dict) -> dict:
    setup = {}
    for p in (*extra, param):                    # the set-up of each parameter (noise's dist: uniform)
        more = _setup(name, p)
        setup = {**setup, **more, "params": {**setup.get("params", {}), **more.get("params", {})}}
    return setup


def _group_engine(name: str, param: str, value, extra: dict, files) -> Engine:
    """The network of ``name`` with ``param`` at ``value`` (and the parameters ``extra``), built."""
    setup = _merged_setup(name, param, extra)
    params = {**setup.get("params", {}), **extra, param: value}
    return build(name, CASES[name], files, params=params, inputs=setup.get("inputs"),
                 start=setup.get("start"), steer=setup.get("steer", False))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")      # overflow to inf is a value
@pytest.mark.parametrize("name,param,value,extra", _group_cases())
def test_a_group_parameter_at_its_bounds_runs_or_is_refused(name, param, value, extra, files):
    _run(lambda: _group_engine(name, param, value, extra, files))


def _live_cases():
    """The cases of the parameters a running network may change (not the shape parameters)."""
    return [p for p in _group_cases()
            if not {p.values[1], *p.values[3]} & set(registry.GROUP_TYPES[p.values[0]].fixed_params())]


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("name,param,value,extra", _live_cases())
def test_a_group_parameter_changed_to_its_bounds_runs_or_is_refused(name, param, value, extra, files):
    """The same values given to a running network (Engine.set_param: a type's params_changed)."""
    def make():
        eng = _group_engine_default(name, param, extra, files)
        try:
            eng.step()
            eng.set_params("g", {**extra, param: value})
        except BaseException:
            eng.close()
            raise
        return eng
    _run(make)


def _group_engine_default(name: str, param: str, extra: dict, files) -> Engine:
    """The network of ``name`` with the set-up of the live cases of ``param`` and ``extra``'s keys, built."""
    setup = _merged_setup(name, param, extra)
    return build(name, CASES[name], files, params=setup.get("params"), inputs=setup.get("inputs"),
                 start=setup.get("start"), steer=setup.get("steer", False))


# -- link kinds --------------------------------------------------------------------------------------
#: kind -> (source size, target size, options the kind needs)
LINK_NETS = {
    "one_to_one": (3, 3, {}),
    "one_to_all": (3, 2, {}),
    "one_to_neighborhood": (5, 5, {}),
    "random": (4, 3, {"p": 0.5}),
    "modulation": (3, 1, {}),
}
#: InitSpec key -> the dist that reads it
INIT_DIST = {"value": "constant", "low": "uniform", "high": "uniform", "mean": "normal", "std": "normal"}


def _link_cases():
    out = []
    kinds = sorted(n for n, c in registry.LINK_KINDS.items() if c.__module__.startswith("neurosim."))  # not tests'
    assert set(LINK_NETS) >= set(kinds), "a new link kind needs a network in LINK_NETS"
    for kind in kinds:
        base = LINK_NETS[kind][2]
        for param, f in _numeric_fields(registry.LINK_KINDS[kind].Params).items():
            for v in _values(f.annotation, f.metadata):
                opts = {**base, param: v}
                if kind == "random" and param == "n":
                    opts.pop("p")
                if kind == "modulation" and param == "index":
                    opts["reduce"] = "value"
                out.append(pytest.param(kind, opts, id=f"{kind}.{param}={v!r}"))
        for learn in (False, True):
            if kind != "modulation":
                out.append(pytest.param(kind, {**base, "learn": learn, "weight": HUGE_FLOAT} if "weight" in
                                        registry.LINK_KINDS[kind].Params.model_fields else {**base, "learn": learn},
                                        id=f"{kind}.learn={learn}"))
    for kind in ("one_to_all", "random"):
        base = LINK_NETS[kind][2]
        for param, f in _numeric_fields(InitSpec).items():
            for v in _values(f.annotation, f.metadata):
                init = {"dist": INIT_DIST[param], param: v} if param in INIT_DIST else {param: v}
                if param == "low":
                    init["high"] = max(v, 1.0)
                if param == "high":
                    init["low"] = min(v, 0.0)
                out.append(pytest.param(kind, {**base, "init": init}, id=f"{kind}.init.{param}={v!r}"))
    return out


def _link_network(kind: str, opts: dict) -> dict:
    n_src, n_dst, _ = LINK_NETS[kind]
    target = "lms" if opts.get("learn") else "neurons"
    groups = {"src": {"type": "constant", "value": [0.5, -1.0, 2.0, 3.0, -4.0][:n_src] + [1.0] * (n_src - 5)},
              "g": {"type": target, "size": n_dst}}
    links = [{"from": "src", "to": "g", "kind": kind, **opts}]
    if target == "lms":
        groups["d"] = {"type": "constant", "value": [1.0] * n_dst}
        links.append({"from": "d", "to": "g", "port": "desired"})
    return {"name": f"extreme_{kind}", "seed": 3, "groups": groups, "links": links}


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("kind,opts", _link_cases())
def test_a_link_parameter_at_its_bounds_runs_or_is_refused(kind, opts):
    _run(lambda: Engine(load_network(_link_network(kind, opts))))


def test_the_extremes_cover_the_parameters():
    """The enumeration finds the numbers it is meant to (a change in annotations must not hide them)."""
    ids = {p.id.split("=")[0] for p in _group_cases()} | {p.id.split("=")[0] for p in _link_cases()}
    for expected in ("noise.low", "constant.value", "neurons.slope", "signal.amplitude", "neural_field.h",
                     "vigilance.tP_plus", "population_code.range", "select.index", "select.range",
                     "one_to_one.weight", "modulation.gain", "one_to_neighborhood.kernel", "wta.every",
                     "one_to_all.init.matrix", "random.init.std"):
        assert expected in ids, expected
