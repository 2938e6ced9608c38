"""Checking a change of a built group's parameters between ticks (docs/live-parameters.md).

:func:`checked_params` is what :meth:`neurosim.engine.Engine.set_params` runs before it changes
anything: the keys must exist and not be fixed (``Group.fixed_params``: shape parameters and
``device``), the values must pass the same checks as in a file (the type's ``Params``, ranges and
its own rules), and the group, given the new values, must still give the shapes it was built with
(a list of another length for ``constant.value`` would not).
"""
from __future__ import annotations

from neurosim.errors import NetworkError, ShapeError
from neurosim.params import validate
from neurosim.yamlio import LocDict, closest


def checked_params(g, changes: dict, inputs: dict[str, list], where):
    """The validated new parameters of group ``g`` with ``changes`` applied; ``g`` is left as it was.

    Parameters
    ----------
    g : Group
        A built group (its ``shapes`` known).
    changes : dict
        ``key -> value``.
    inputs : dict
        The per-sample shapes delivered to each of its ports (``port -> [shape, ...]``), as when
        it was built.
    where : Loc or dict
        Where errors point: one place, or ``key -> Loc`` with the default under ``None``.

    Raises
    ------
    NetworkError
        An unknown or fixed key, a bad value, or a value that would change a shape.
    """
    locs = dict(where) if isinstance(where, dict) else {}
    base = locs.pop(None, None) if isinstance(where, dict) else where
    name, what = g.name, f"group {g.name!r} ({g.type_name})"
    fields = type(g.p).model_fields
    fixed = g.fixed_params()
    for k in changes:
        at = locs.get(k, base)
        if k not in fields:
            raise NetworkError(f"unknown parameter of {what}{closest(k, fields)}", at, key=k)
        if k in fixed:
            raise NetworkError(f"'{k}' of group '{name}' {fixed[k]}; it cannot change while the network runs",
                               at, key=k)
    data = LocDict({**g.p.model_dump(), **changes})
    data.loc, data.key_locs = base, locs
    first = next(iter(changes), None)
    at = locs.get(first, base)                  # a problem of the values together: at the first one
    try:
        new = validate(type(g.p), data, what, base)
    except NetworkError as exc:
        if exc.key is not None:
            raise
        raise NetworkError(exc.message, at, key=first) from None
    old = g.p
    g.p = new                                   # the shapes the group would give with the new values
    try:
        shapes = g.output_shapes(inputs) or {}
        ports = {port: g.port_shape(port) for port, shs in inputs.items() if shs}
    except ShapeError as exc:
        raise NetworkError(f"{what}: {exc}", at, key=first) from None
    finally:
        g.p = old
    for out, shape in shapes.items():
        if out in g.shapes and tuple(shape) != g.shapes[out]:
            raise NetworkError(f"group {name!r}: the change would make output {out!r} {tuple(shape)} instead "
                               f"of {g.shapes[out]}; shapes are fixed once the network is built", at, key=first)
    for port, shape in ports.items():
        if shape != g.port_shape(port):
            raise NetworkError(f"group {name!r}: the change would make port {port!r} take {shape} instead of "
                               f"{g.port_shape(port)}; shapes are fixed once the network is built", at, key=first)
    return new
