"""Changing one parameter of a group between ticks, checked as a file's value is.

``Engine.set_param`` (issue 9) is used when the engine has it; until then :func:`_fallback`
does the same with the group's declared ``Params`` (a value is checked by the same
:func:`neurosim.params.validate` as a file's, and nothing changes on an error).
"""
from __future__ import annotations

from typing import Any

import yaml

from neurosim.errors import Loc, NetworkError
from neurosim.params import validate
from neurosim.yamlio import closest

PAGE = Loc("page")
# parameters that give a group its shape or its place in the schedule, refused by the fallback
_SHAPE_KEYS = {"size", "azimuths", "capacity", "width", "height", "every", "phase", "device"}


def parse_value(text: Any) -> Any:
    """A value typed on the page, read as YAML like ``--set`` (``2``, ``0.5``, ``none``, ``[1, 2]``)."""
    if not isinstance(text, str):
        return text
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise NetworkError(f"not a YAML value: {exc.problem if hasattr(exc, 'problem') else exc}", PAGE) from None


def set_param(engine, group: str, key: str, value: Any) -> tuple[Any, Any]:
    """Set ``group.key`` to ``value`` from the next tick; returns ``(old, new)``.

    Raises
    ------
    NetworkError
        An unknown group or key, a shape parameter, or a value its declaration refuses.
    """
    if hasattr(engine, "set_param"):
        return engine.set_param(group, key, value)
    return _fallback(engine, group, key, value)


def _fallback(engine, group: str, key: str, value: Any) -> tuple[Any, Any]:
    if group not in engine.groups:
        raise NetworkError(f"no group named {group!r}{closest(group, engine.groups)}", PAGE)
    g = engine.groups[group]
    model = type(g.p)
    names = {(f.alias or n): n for n, f in model.model_fields.items()}
    if key not in names:
        raise NetworkError(f"unknown parameter of group {group!r} ({g.type_name})"
                           f"{closest(key, names) or '; parameters: ' + ', '.join(names)}", PAGE, key=key)
    if key in _SHAPE_KEYS:
        raise NetworkError(f"'{key}' of group '{group}' sets its shape; it cannot change while the network runs",
                           PAGE, key=key)
    data = g.p.model_dump(by_alias=True)
    data[key] = value
    new = validate(model, data, f"group {group!r} ({g.type_name})", PAGE)
    old = getattr(g.p, names[key])
    g.p = new
    return old, getattr(new, names[key])
