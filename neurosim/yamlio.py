"""YAML reading that remembers where every key and item came from.

Network and world files are read with a safe loader whose mappings and sequences carry the
file, line and column of each key, so that every error can point at the place to fix.
"""
from __future__ import annotations

import difflib
import re
from pathlib import Path
from typing import Any

import yaml

from neurosim.errors import Loc, NetworkError
from neurosim.fileio import read_input

#: Most nodes a file may expand to once its aliases are followed (a "billion laughs" file is refused).
MAX_NODES = 1_000_000


class LocDict(dict):
    """A dict that knows the location of itself (``loc``) and of each key (``key_locs``)."""

    loc: Loc
    key_locs: dict

    def where(self, key: str) -> Loc:
        return self.key_locs.get(key, self.loc)


class LocList(list):
    """A list that knows its own location and the location of each item (``item_locs``)."""

    loc: Loc
    item_locs: list

    def where(self, index: int) -> Loc:
        return self.item_locs[index] if 0 <= index < len(self.item_locs) else self.loc


def _loc(file: str, node: yaml.Node) -> Loc:
    return Loc(file, node.start_mark.line + 1, node.start_mark.column + 1)


class _LocLoader(yaml.SafeLoader):
    """SafeLoader whose mappings become LocDict and sequences LocList, and whose numbers are
    YAML 1.2's (see :data:`_INT` and :data:`_FLOAT`)."""

    filename = "<string>"


#: Integers are decimal: YAML 1.1's ``017`` (octal 15), ``0x10`` (16), ``1:30`` (sexagesimal 90)
#: and ``0b11`` stay strings, so that they are refused where a number is declared.
_INT = re.compile(r"^[-+]?(?:0|[1-9][0-9]*)$")
#: Floats as YAML 1.2 writes them: ``1e300``, ``1e-3`` and ``1.0e6`` are numbers (YAML 1.1 needs a
#: dot and a signed exponent, ``1.0e+6``, and read the others as strings); ``.inf``, ``.nan`` too.
_FLOAT = re.compile(r"^(?:[-+]?(?:\.[0-9]+|(?:0|[1-9][0-9]*)(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$")
_LocLoader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag not in ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float")]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_LocLoader.add_implicit_resolver("tag:yaml.org,2002:int", _INT, list("-+0123456789"))
_LocLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))


class _Dumper(yaml.SafeDumper):
    """SafeDumper that also quotes the strings :class:`_LocLoader` reads as numbers (``'1e3'``), so
    that its output reads the same with this loader and with any YAML 1.1 one."""


_Dumper.yaml_implicit_resolvers = {
    first: yaml.SafeDumper.yaml_implicit_resolvers.get(first, []) + _LocLoader.yaml_implicit_resolvers.get(first, [])
    for first in {*yaml.SafeDumper.yaml_implicit_resolvers, *_LocLoader.yaml_implicit_resolvers}}


def dump(data: Any, **kwargs) -> str:
    """``yaml.safe_dump`` of plain data, read back the same by :func:`load_text`."""
    return yaml.dump(data, Dumper=_Dumper, **kwargs)


def _construct_mapping(loader: _LocLoader, node: yaml.MappingNode) -> LocDict:
    own = sum(k.tag != "tag:yaml.org,2002:merge" for k, _ in node.value)
    loader.flatten_mapping(node)          # ``<<: *anchor``: the merged keys come first, then its own
    merged = len(node.value) - own        # a key of its own overrides a merged one, as YAML says
    out = LocDict()
    out.loc = _loc(loader.filename, node)
    out.key_locs = {}
    own_keys = set()
    for i, (key_node, value_node) in enumerate(node.value):
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, (str, int, float, bool)) or key is None:
            raise NetworkError("a mapping key must be a plain scalar", _loc(loader.filename, key_node))
        if isinstance(key, float) and key != key or key in (float("inf"), float("-inf")):
            raise NetworkError(f"a mapping key cannot be {key}", _loc(loader.filename, key_node))
        if i >= merged:
            if key in own_keys:
                raise NetworkError(f"duplicate key '{key}'", _loc(loader.filename, key_node), key=str(key))
            own_keys.add(key)
        out[key] = loader.construct_object(value_node, deep=True)
        out.key_locs[key] = _loc(loader.filename, key_node)
    return out


def _construct_sequence(loader: _LocLoader, node: yaml.SequenceNode) -> LocList:
    out = LocList(loader.construct_object(child, deep=True) for child in node.value)
    out.loc = _loc(loader.filename, node)
    out.item_locs = [_loc(loader.filename, child) for child in node.value]
    return out


_LocLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_LocLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_sequence)


def _construct_int(loader: _LocLoader, node: yaml.ScalarNode) -> int:
    """An integer; one too long for Python to convert (over 4,300 digits) is an error at its place."""
    try:
        return yaml.SafeLoader.construct_yaml_int(loader, node)
    except ValueError:
        raise yaml.constructor.ConstructorError(None, None, f"an integer of {len(node.value)} digits is too long",
                                                node.start_mark) from None


_LocLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def _line_col(text: str, index: int) -> tuple[int, int]:
    """1-based line and column of character ``index`` of ``text``."""
    line = text.count("\n", 0, index) + 1
    return line, index - (text.rfind("\n", 0, index) + 1) + 1


def _check_expansion(node: yaml.Node, filename: str) -> None:
    """Refuse a document whose aliases expand to more than MAX_NODES nodes, or refer to themselves."""
    sizes: dict[int, int] = {}
    open_: set[int] = set()

    def size(n: yaml.Node) -> int:
        key = id(n)
        if key in sizes:
            return sizes[key]
        if key in open_:
            raise NetworkError("an alias refers to the node that contains it (a recursive structure)",
                               _loc(filename, n))
        open_.add(key)
        children = n.value if isinstance(n, yaml.SequenceNode) else (
            [c for pair in n.value for c in pair] if isinstance(n, yaml.MappingNode) else [])
        total = 1 + sum(size(c) for c in children)
        open_.discard(key)
        sizes[key] = total
        if total > MAX_NODES:
            raise NetworkError(f"the aliases of this file expand to more than {MAX_NODES:,} values "
                               "(an alias bomb?); write the values out", _loc(filename, n))
        return total

    size(node)


PROMETHE_HINT = ("; this looks like a Promethe script (.script, .symb, .net), not a neurosim network: "
                 "neurosim reads YAML files of groups and links (docs/architecture.md)")


def looks_like_promethe(text: str, filename: str) -> bool:
    """A Promethe file: its suffix, or its ``nombre de groupes = N`` header."""
    return filename.endswith((".script", ".symb", ".net", ".res")) or "nombre de groupes" in text[:2000]


def load_text(text: str, filename: str = "<string>") -> Any:
    """Parse YAML text safely; a syntax error becomes a NetworkError with its line.

    Aliases are followed only up to :data:`MAX_NODES` values, so that a small file cannot expand
    into an enormous one; a character YAML does not allow is reported with its line and column.
    """
    loader_cls = type("_Loader", (_LocLoader,), {"filename": filename})
    try:
        loader = loader_cls(text)
        try:
            node = loader.get_single_node()
            if node is None:
                return None
            _check_expansion(node, filename)
            return loader.construct_document(node)  # noqa: S506 - _LocLoader derives from SafeLoader
        finally:
            loader.dispose()
    except yaml.reader.ReaderError as exc:
        line, col = _line_col(text, exc.position)
        code = exc.character if isinstance(exc.character, int) else ord(exc.character)
        raise NetworkError(f"control character U+{code:04X} is not allowed in a YAML file", Loc(filename, line, col)) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        loc = Loc(filename, mark.line + 1, mark.column + 1) if mark else Loc(filename)
        if isinstance(exc, yaml.constructor.ConstructorError) and "determine a constructor" in str(exc.problem):
            raise NetworkError(f"YAML tag not allowed ({exc.problem}): network files are read with a safe "
                               "loader and hold plain YAML only", loc) from None
        hint = PROMETHE_HINT if looks_like_promethe(text, filename) else ""
        raise NetworkError(f"YAML syntax error: {exc.problem or exc}{hint}", loc) from None
    except yaml.YAMLError as exc:
        raise NetworkError(f"YAML error: {exc}", Loc(filename)) from None
    except RecursionError:
        raise NetworkError("the file nests too deeply to be read", Loc(filename)) from None


def read_text_file(path: str | Path) -> str:
    """The UTF-8 text of ``path``; a missing file, one that is not a regular file, one over
    :data:`~neurosim.fileio.MAX_TEXT` or not UTF-8 is a NetworkError with its place."""
    path = Path(path)
    try:
        raw = read_input(path)
    except OSError as exc:
        raise NetworkError(f"cannot read file: {exc.strerror or exc}", Loc(str(path))) from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        col = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise NetworkError(f"the file is not UTF-8 text: byte 0x{raw[exc.start]:02x} at byte offset {exc.start} "
                           "(save it as UTF-8)", Loc(str(path), line, col)) from None


def load_file(path: str | Path) -> Any:
    """Read a YAML file with locations; a missing or non-UTF-8 file is a NetworkError."""
    return load_text(read_text_file(path), str(path))


def loc_of(obj: Any, key: Any = None, default: Loc | None = None) -> Loc | None:
    """Location of ``obj`` (or of ``obj[key]``) when it was read from a file."""
    if key is not None and isinstance(obj, (LocDict, LocList)):
        return obj.where(key)
    return getattr(obj, "loc", default)


def closest(name: str, choices) -> str:
    """' ; did you mean ...?' suffix for a misspelt name, or ''."""
    match = difflib.get_close_matches(str(name), [str(c) for c in choices], n=3, cutoff=0.6)
    if not match:
        return ""
    return "; did you mean " + " or ".join(f"'{m}'" for m in match) + "?"


def unshared(obj: Any) -> Any:
    """A copy in which no mapping or list appears twice, locations kept (a YAML alias ``*name``
    gives the anchored object itself: without this, changing one user would change them all)."""
    if isinstance(obj, dict):
        out = type(obj)((k, unshared(v)) for k, v in obj.items())
        if isinstance(obj, LocDict):
            out.loc, out.key_locs = obj.loc, dict(obj.key_locs)
        return out
    if isinstance(obj, list):
        out = type(obj)(unshared(v) for v in obj)
        if isinstance(obj, LocList):
            out.loc, out.item_locs = obj.loc, list(obj.item_locs)
        return out
    return obj


def plain(obj: Any) -> Any:
    """Strip location wrappers, giving plain dicts and lists (for dumping)."""
    if isinstance(obj, dict):
        return {k: plain(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [plain(v) for v in obj]
    return obj


def shown(value: Any, limit: int = 100) -> str:
    """``repr(value)`` for a message, cut to about ``limit`` characters (a 240-deep list is not echoed whole)."""
    text = repr(plain(value))
    return text if len(text) <= limit else text[:limit - 3] + "..."


def kind_of(obj) -> str:
    """What a YAML value is, in the file's terms ('a list', 'a string' ...)."""
    if isinstance(obj, dict):
        return "a mapping"
    if isinstance(obj, list):
        return "a list"
    if isinstance(obj, bool):
        return "a boolean"
    if isinstance(obj, (int, float)):
        return "a number"
    return "a string" if isinstance(obj, str) else type(obj).__name__


def require_mapping(obj, what: str, where: Loc) -> dict:
    """``obj`` if it is a mapping; an empty LocDict at ``where`` if it is absent (None).

    ``what`` names the value in messages, and is the error's key when it is one word (a section)."""
    if obj is None:
        obj = LocDict()
        obj.loc, obj.key_locs = where, {}
    if not isinstance(obj, dict):
        raise NetworkError(f"{what} must be a mapping, got {kind_of(obj)}", loc_of(obj, default=where),
                           key=None if " " in what else what)
    return obj


def require_list(obj, what: str, where: Loc) -> list:
    """``obj`` if it is a list; an empty LocList at ``where`` if it is absent (None); see require_mapping."""
    if obj is None:
        obj = LocList()
        obj.loc, obj.item_locs = where, []
    if not isinstance(obj, list):
        raise NetworkError(f"{what} must be a list, got {kind_of(obj)}", loc_of(obj, default=where),
                           key=None if " " in what else what)
    return obj
