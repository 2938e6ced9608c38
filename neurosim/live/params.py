"""Values typed on the live page, and the parameter edits they ask for.

An edit goes through :meth:`neurosim.engine.Engine.set_param`: checked as a value in the file
is (the same message, pointing at the group in the network file), refused for a parameter that
sets a shape, nothing changed on an error, in effect from the next tick.
"""
from __future__ import annotations

from typing import Any

import yaml

from neurosim.errors import Loc, NetworkError

PAGE = Loc("page")


def parse_value(text: Any) -> Any:
    """A value typed on the page, read as YAML like ``--set`` (``2``, ``0.5``, ``none``, ``[1, 2]``)."""
    if not isinstance(text, str):
        return text
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise NetworkError(f"not a YAML value: {getattr(exc, 'problem', None) or exc}", PAGE) from None


def set_param(engine, group: str, key: str, value: Any) -> tuple[Any, Any]:
    """Set ``group.key`` to ``value`` from the next tick (``Engine.set_param``); returns ``(old, new)``."""
    return engine.set_param(group, key, value)
