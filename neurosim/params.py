"""Declared, validated parameters.

Each group type, link kind and device declares its parameters as a pydantic model: a name, a
type, a default, a range and a one-line doc (``Field(description=...)``). :func:`validate`
checks a mapping read from YAML against such a model and turns any problem into a
:class:`~neurosim.errors.NetworkError` that names the file, line, column and key.
"""
from __future__ import annotations

import types
import typing
from typing import Any, Literal

import pydantic
from pydantic import BaseModel, ConfigDict, Field  # noqa: F401  (Field re-exported for declarations)

from neurosim.errors import Loc, NetworkError
from neurosim.yamlio import LocDict, LocList, closest, loc_of, shown


#: Upper bounds of parameters whose arithmetic would otherwise overflow (a traceback instead of an
#: error at the key): a width, sigma, radius, distance, rate or strength is squared, exponentiated or
#: made into a kernel or padding size, which beyond MAX_SPAN nothing needs and beyond ~1e154 overflows;
MAX_SPAN = 1e6
#: tick counts, delays and other counts are compared and drawn as numpy int64 (C long);
MAX_COUNT = 10 ** 9
#: image sides and pixel offsets: OpenCV refuses images of SHRT_MAX (32767) pixels or more.
MAX_PIXELS = 32766


class Params(BaseModel):
    """Base of every parameter model: unknown keys are errors, values are checked on assignment,
    NaN and infinity are refused wherever a number is read (docs/reliability.md)."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False, allow_inf_nan=False)


def check_rows(rows: list | None, what: str) -> None:
    """A ValueError (for a pydantic validator) when ``rows``, a list of lists, has rows of unequal
    length (``what`` names it); a flat list or None passes."""
    if rows and isinstance(rows[0], list) and len({len(row) for row in rows}) > 1:
        lengths = ", ".join(str(len(row)) for row in rows[:10]) + (" ..." if len(rows) > 10 else "")
        raise ValueError(f"the rows of {what} must have the same length (got lengths {lengths})")


def _scalar_mismatch(annotation, value) -> tuple[tuple, str] | None:
    """Where in a YAML ``value`` a scalar does not match ``annotation`` strictly, and what it should be.

    Pydantic's lax mode turns ``"36"`` and ``true`` into integers and ``"1.5"`` into a float; a
    file's value must have the type the JSON Schema says. Only scalars are checked here (inside
    lists, tuples and unions too); everything else is left to pydantic. Returns ``(path inside
    value, expected)`` or None.
    """
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _scalar_mismatch(typing.get_args(annotation)[0], value)
    if origin in (typing.Union, types.UnionType):
        found = [_scalar_mismatch(a, value) for a in typing.get_args(annotation)]
        if any(f is None for f in found):
            return None
        deepest = max(found, key=lambda f: len(f[0]))[0]   # the member that got furthest into the value
        return deepest, " or ".join(dict.fromkeys(f[1] for f in found if f[0] == deepest))
    expected = {bool: "a valid boolean", int: "a valid integer", float: "a valid number", str: "a valid string",
                type(None): "null"}.get(annotation)
    if expected is not None:
        ok = (isinstance(value, bool) if annotation is bool else
              isinstance(value, int) and not isinstance(value, bool) if annotation is int else
              isinstance(value, (int, float)) and not isinstance(value, bool) if annotation is float else
              isinstance(value, str) if annotation is str else value is None)
        return None if ok else ((), expected)
    if origin in (list, tuple) and isinstance(value, (list, tuple)):
        args = typing.get_args(annotation)
        fixed = origin is tuple and Ellipsis not in args
        for i, v in enumerate(value):
            if fixed and i >= len(args):
                break
            found = _scalar_mismatch(args[i] if fixed else args[0], v) if args else None
            if found:
                return (i, *found[0]), found[1]
    return None  # Literal, Any, a mapping, a model: pydantic checks them


def _strict_path(model: type[BaseModel], data: Any, path: tuple = ()) -> tuple[tuple, str] | None:
    """The first key path in ``data`` whose scalar does not have its declared type, with what was expected."""
    if not isinstance(data, dict):
        return None
    fields = {(f.alias or n): f for n, f in model.model_fields.items()}
    for key, value in data.items():
        f = fields.get(key)
        if f is None:
            continue
        sub, origin = _submodel(f.annotation), typing.get_origin(f.annotation)
        if sub is not None and origin is dict and isinstance(value, dict):
            found = next((r for k, v in value.items() if (r := _strict_path(sub, v, (*path, key, k)))), None)
        elif sub is not None and origin is list and isinstance(value, list):
            found = next((r for i, v in enumerate(value) if (r := _strict_path(sub, v, (*path, key, i)))), None)
        elif sub is not None and isinstance(value, dict):
            found = _strict_path(sub, value, (*path, key))
        else:
            m = None if origin is Literal else _scalar_mismatch(f.annotation, value)
            found = ((*path, key, *m[0]), m[1]) if m else None
        if found:
            return found
    return None


def _describe_expected(err: dict) -> str:
    msg = err.get("msg", "invalid value")
    return msg[0].lower() + msg[1:] if msg else msg


def _follow(data: Any, path: tuple, base: Loc | None, missing: bool = True) -> tuple[list, Loc | None, int]:
    """Follow a pydantic error path into the data read from YAML.

    Returns the keys of the file it names (without the names pydantic gives to the members of a
    union, such as ``'float'``, ``'InitSpec'`` or ``'function-after[_explicit(), InitSpec]'``), the
    location of the deepest one, and how many of them exist in the data. A last name that is not
    in the data is a required key that is missing when ``missing`` (the error says so), else such
    a member's name.
    """
    node, loc, keys, depth = data, base, [], 0
    for i, part in enumerate(path):
        if isinstance(node, dict) and part in node:
            loc = node.where(part) if isinstance(node, LocDict) else loc
        elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            loc = node.where(part) if isinstance(node, LocList) else loc
        elif isinstance(part, str) and (i < len(path) - 1 or not isinstance(node, dict) or not missing):
            continue  # the name of a member of a union, not a key of the file
        else:
            keys.append(part)  # a required key that is missing
            break
        node = node[part]
        keys.append(part)
        depth += 1
    return keys, loc, depth


def validate(model: type[Params], data: Any, what: str, where: Loc | None = None) -> Params:
    """Validate ``data`` (a mapping read from YAML) against ``model``.

    Parameters
    ----------
    model : type of Params
        The declared parameters.
    data : mapping
        Usually a :class:`~neurosim.yamlio.LocDict`, so errors can name a line.
    what : str
        What is being checked, for messages (``"group 'places' (place_cells)"``).
    where : Loc, optional
        Location to use when ``data`` has none.
    """
    base = loc_of(data, default=where) or where
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise NetworkError(f"{what}: expected a mapping of parameters, got {type(data).__name__}", base)
    fields = {(f.alias or name): f for name, f in model.model_fields.items()}
    for key in data:
        if key not in fields:
            raise NetworkError(
                f"unknown parameter of {what}{closest(key, fields) or '; parameters: ' + ', '.join(fields)}",
                loc_of(data, key, base), key=str(key))
    strict = _strict_path(model, data)
    if strict is not None:
        path, expected = strict
        keys, loc, _ = _follow(data, path, base)
        got = _value_at(data, path)
        raise NetworkError(f"{what}: input should be {expected} (got {shown(got)})", loc,
                           key=".".join(str(p) for p in keys) or None)
    try:
        return model.model_validate(dict(data))
    except pydantic.ValidationError as exc:
        # the errors about the first bad key; several when its type is a union (one per member):
        # report the one that got deepest into the value, or all of them when none did
        errors = [e for e in exc.errors() if e.get("loc", ())[:1] == exc.errors()[0].get("loc", ())[:1]]
        followed = [(_follow(data, tuple(p for p in e.get("loc", ()) if p != "__root__"), base,
                             missing=e.get("type") == "missing"), e)
                    for e in errors]
        deepest = max(depth for (_, _, depth), _ in followed)
        best = [(keys, loc, e) for (keys, loc, depth), e in followed if depth == deepest]
        # a member's own validator (a value error) took the value's type: its reason is the one to give
        best = [b for b in best if b[2].get("type") == "value_error"] or best
        keys, loc, err = best[0]
        expected = "; or ".join(dict.fromkeys(_describe_expected(e) for k, _, e in best if k == keys))
        got = err.get("input")
        got_s = "" if isinstance(got, dict) else f" (got {shown(got)})"
        if err.get("type") == "extra_forbidden" and keys:
            names = _field_names(model, keys[:-1])
            hint = closest(keys[-1], names) or (f"; keys: {', '.join(names)}" if names else "")
            raise NetworkError(f"{what}: unknown key{hint}", loc, key=".".join(str(p) for p in keys)) from None
        raise NetworkError(f"{what}: {expected}{got_s}", loc, key=".".join(str(p) for p in keys) or None) from None


def _value_at(data: Any, path: tuple) -> Any:
    for part in path:
        data = data[part]
    return data


def _submodel(annotation):
    """The Params model inside an annotation such as ``Model``, ``Model | None`` or ``list[Model]``."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in typing.get_args(annotation):
        found = _submodel(arg)
        if found is not None:
            return found
    return None


def _field_names(model: type[BaseModel], path) -> list[str]:
    """Names of the keys accepted at ``path`` inside ``model`` (for did-you-mean on nested keys)."""
    current = model
    for part in path:
        if isinstance(part, int) or current is None:
            continue
        field = current.model_fields.get(str(part))
        current = _submodel(field.annotation) if field is not None else None
    if current is None:
        return []
    return [f.alias or n for n, f in current.model_fields.items()]


def describe(model: type[Params]) -> list[dict]:
    """Rows ``{name, type, default, range, doc}`` for ``neurosim groups``."""
    rows = []
    for name, f in model.model_fields.items():
        name = f.alias or name
        rng = []
        for m in f.metadata:
            for attr, sym in (("ge", ">="), ("gt", ">"), ("le", "<="), ("lt", "<")):
                v = getattr(m, attr, None)
                if v is not None:
                    rng.append(f"{sym} {v}")
        ann = f.annotation
        if typing.get_origin(ann) is typing.Literal:
            tname = " | ".join(repr(a) for a in typing.get_args(ann))
        else:
            tname = getattr(ann, "__name__", None) or str(ann).replace("typing.", "")
        default = None if f.is_required() else f.get_default(call_default_factory=True)
        rows.append({"name": name, "type": tname, "default": default,
                     "required": f.is_required(), "range": ", ".join(rng), "doc": f.description or ""})
    return rows
