"""Values typed on the live page, and the parameter edits they ask for.

An edit goes through :meth:`neurosim.engine.Engine.set_param`: checked as a value in the file
is (the same message, pointing at the group in the network file), refused for a parameter that
sets a shape, nothing changed on an error, in effect from the next tick.
"""
from __future__ import annotations

from typing import Any

from neurosim.errors import Loc, NetworkError
from neurosim.yamlio import load_text, plain

PAGE = Loc("page")


def parse_value(text: Any) -> Any:
    """A value typed on the page, read as YAML exactly as ``--set`` reads one (``2``, ``0.5``, ``none``,
    ``[1, 2]``; the same numbers, and the same guards against alias bombs and deep nesting)."""
    if not isinstance(text, str):
        return text
    try:
        return plain(load_text(text, "page"))
    except NetworkError as exc:
        raise NetworkError(f"not a YAML value: {exc.message}", PAGE) from None


def set_param(engine, group: str, key: str, value: Any) -> tuple[Any, Any]:
    """Set ``group.key`` to ``value`` from the next tick (``Engine.set_param``); returns ``(old, new)``."""
    return engine.set_param(group, key, value)
