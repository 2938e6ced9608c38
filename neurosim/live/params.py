"""Values typed on the live page, and the parameter edits they ask for.

An edit goes through :meth:`neurosim.engine.Engine.set_param`: checked as a value in the file
is (the same message, pointing at the group in the network file), refused for a parameter that
sets a shape, nothing changed on an error, in effect from the next tick. A parameter that names a
file (a signal's ``file``) is never changed from the page: the page could otherwise have the server
read any file it can, and send back what its error message quotes.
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


def names_file(key: str) -> bool:
    """Whether parameter ``key`` names a file or a directory (``file``, ``..._file``, ``..._path``, ``..._dir``),
    read relative to the network file's directory (``Group.base_dir``)."""
    return key in ("file", "path", "dir") or key.endswith(("_file", "_path", "_dir"))


def set_param(engine, group: str, key: str, value: Any) -> tuple[Any, Any]:
    """Set ``group.key`` to ``value`` from the next tick (``Engine.set_param``); returns ``(old, new)``.

    Raises
    ------
    NetworkError
        As ``Engine.set_param``, and for a parameter that names a file (:func:`names_file`).
    """
    if names_file(key):
        raise NetworkError("a parameter that names a file cannot be changed from the page (set it in the "
                           "network file or with --set)", PAGE, key=key)
    return engine.set_param(group, key, value)
