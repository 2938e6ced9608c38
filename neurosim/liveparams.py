"""Changing a built network's parameters between ticks (docs/live-parameters.md).

:class:`LiveParams` gives :class:`neurosim.engine.Engine` its ``set_param``/``set_params``.
:func:`checked_params` is what they run before they change anything: the keys must exist and not be fixed (``Group.fixed_params``: shape parameters and
``device``), the values must pass the same checks as in a file (the type's ``Params``, ranges and
its own rules), and the group, given the new values, must still give the shapes it was built with
(a list of another length for ``constant.value`` would not).
"""
from __future__ import annotations

from neurosim.errors import Loc, NetworkError, ShapeError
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


class LiveParams:
    """The engine's methods that change group parameters between ticks (mixed into Engine, whose
    ``groups``, ``spec``, ``t``, ``_inputs``, ``_followers`` and ``_schedule`` they use)."""

    def set_param(self, group: str, key: str, value) -> tuple:
        """Change one parameter of ``group``; it takes effect from the next tick.

        The value is checked as in a file (type, range, the type's own rules); a parameter that
        sets a shape (``Group.fixed_params``) is refused, and so is a value that would change the
        shape of an output or a port. On error nothing changes. Call it between ticks.

        Returns
        -------
        (old, new)
            The previous value and the new one, as validated (``5`` for a float becomes ``5.0``).

        Raises
        ------
        NetworkError
            Unknown group or parameter, a fixed parameter, a bad value.
        """
        return self.set_params(group, {key: value})[key]

    def set_params(self, group: str, changes: dict, where: Loc | None = None) -> dict[str, tuple]:
        """Change several parameters of ``group`` at once (checked together, as a phase's ``set:``).

        ``where`` is the place errors point at (default: the group in the network file); it may
        be a mapping ``key -> Loc``. Returns ``{key: (old, new)}``; see :meth:`set_param`. If the
        group raises while it takes the new values (``params_changed``), it gets its old ones back
        and the exception goes on.
        """
        if not isinstance(changes, dict):
            raise NetworkError(f"set_params takes a dict key -> value, got {type(changes).__name__}",
                               where if isinstance(where, Loc) else Loc(str(self.spec.path)), key=group)
        if isinstance(changes.get("every"), str) and "phase" not in changes:
            changes = {**changes, "phase": 0}      # every: <group>: the leader's phase comes with its ticks
        g, new = self.check_params(group, changes, where)
        if isinstance(new.every, str):
            at = where if isinstance(where, Loc) else (where or {}).get("every", self.spec.groups[group].loc)
            self._followers.check(group, new.every, at)
        old = g.p
        keys = frozenset(k for k in changes if getattr(old, k) != getattr(new, k))
        if keys:
            try:
                self._put_params(g, new, keys)
            except Exception:
                self._put_params(g, old, keys)      # a group that cannot take the values keeps its old ones
                raise
        return {k: (getattr(old, k), getattr(new, k)) for k in changes}

    def _put_params(self, g, p, keys: frozenset) -> None:
        """Give group ``g`` the parameters ``p`` (``keys`` changed): its followers and its own state follow."""
        g.p = p
        if keys & {"every", "phase"}:
            moved = self._followers.set(g.name, p.every)    # followers move with their leader (periods.py)
            self._schedule()
            for name in moved:
                if name != g.name:
                    self.groups[name].params_changed(frozenset({"every", "phase"}), self.t)
        g.params_changed(keys, self.t)

    def check_params(self, group: str, changes: dict, where=None):
        """``(group, validated new params)`` for :meth:`set_params`, changing nothing."""
        g = self.groups.get(group)
        if g is None:
            raise NetworkError(f"no group named {group!r}{closest(group, self.groups)}",
                               where if isinstance(where, Loc) else Loc(str(self.spec.path)), key=group)
        if not isinstance(where, Loc):
            where = {**(where or {}), None: self.spec.groups[group].loc}
        return g, checked_params(g, changes, self._inputs[group], where)
