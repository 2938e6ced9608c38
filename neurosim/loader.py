"""Loading and checking a network file (docs/architecture.md §2).

:func:`load_network` reads a YAML network file (or takes a mapping), applies ``--set`` overrides,
expands ``include``, imports ``plugins``, and checks every group, link, device and record entry
against the registry. The result is a :class:`~neurosim.spec.NetworkSpec`;
:class:`neurosim.engine.Engine` builds it. Every problem is a
:class:`~neurosim.errors.NetworkError` naming file, line, column and key.
"""
from __future__ import annotations

import copy
import importlib
import math
import os
from pathlib import Path
from collections.abc import Mapping
from typing import Any

import networkx as nx

from neurosim import registry
from neurosim.errors import Loc, NetworkError
from neurosim.params import validate
from neurosim.runspec import check_run
from neurosim.spec import GroupSpec, LinkSpec, NetworkSpec, split_ref, update_graph
from neurosim.yamlio import (PROMETHE_HINT, LocDict, LocList, closest, dump, kind_of, load_file, load_text, loc_of,
                             looks_like_promethe, plain, require_list, require_mapping, shown, unshared)

TOP_KEYS = ("name", "description", "dt", "seed", "devices", "groups", "links", "record",
            "include", "plugins", "run", "templates")
MAPPING = "<mapping>"         # the file name of a network given as a mapping
FRAGMENT_KEYS = ("name", "description", "groups", "links", "record", "include", "plugins", "templates")


def _is_template(key) -> bool:
    return key == "templates" or str(key).startswith("x-")


def _without_templates(data: dict) -> dict:
    """``data`` without its ``templates:`` and ``x-...`` keys, blocks that exist to be referred to by
    YAML anchors (``&name``, ``*name``, ``<<: *name``), which the YAML reader has already expanded
    (docs/groups.md, "Templates"); what refers to them is copied, so nothing is shared."""
    for key in [k for k in data if _is_template(k)]:
        del data[key]
    return unshared(data)


def apply_override(data: dict, assignment: str) -> None:
    """Apply ``a.b.c=value`` (value parsed as YAML) to ``data`` in place."""
    where = Loc("--set")
    if "=" not in assignment:
        raise NetworkError(f"expected KEY=VALUE, got {shown(assignment)}", where, key=assignment)
    path, _, text = assignment.partition("=")
    path = path.strip()
    try:
        value = load_text(text, f"--set {path}")
    except NetworkError as exc:
        raise NetworkError(exc.message, where, key=path) from None
    node: Any = data
    parts = path.split(".")
    if _is_template(parts[0]):
        raise NetworkError("templates cannot be changed with --set (their anchors are expanded when the file "
                           "is read): set the groups or links that use them", where, key=path)
    if parts[0] not in TOP_KEYS:
        raise NetworkError(f"no top-level key {parts[0]!r}{closest(parts[0], TOP_KEYS)}", where, key=path)
    if parts[0] == "include":
        raise NetworkError("include cannot be changed with --set (includes are expanded first)", where, key=path)
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            idx = int(part) if part.isascii() and part.isdigit() else -1   # no negative index: items count from 0
            if not 0 <= idx < len(node):
                raise NetworkError(f"no item {part!r} in a list of {len(node)} (items count from 0)", where,
                                   key=path)
            if last:
                node[idx] = value
                if isinstance(node, LocList):  # as below: errors about this value point at --set
                    node.item_locs[idx] = where
            node = node[idx]
        elif isinstance(node, dict):
            if last:
                node[part] = value
                if isinstance(node, LocDict):  # errors about this value point at --set, not the file
                    node.key_locs[part] = where
            else:
                if part not in node:
                    if i == 1 and parts[0] in ("groups", "devices"):
                        raise NetworkError(f"no {parts[0][:-1]} named {part!r}{closest(part, node)}", where, key=path)
                    node[part] = LocDict()
                    node[part].loc, node[part].key_locs = where, {}
                node = node[part]
        else:
            raise NetworkError(f"{'.'.join(parts[:i])} is not a mapping or list", where, key=path)


def _import_plugins(plugins, where: Loc) -> None:
    plugins = require_list(plugins, "plugins", where)
    for i, mod in enumerate(plugins):
        if not isinstance(mod, str):
            raise NetworkError(f"a plugin is a module name, got {kind_of(mod)}",
                               plugins.where(i) if isinstance(plugins, LocList) else where, key="plugins")
        try:
            importlib.import_module(mod)
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # noqa: BLE001 - any failure to import, sys.exit() too, is the user's to fix
            what = (f"plugin module {mod!r} exited during import" if isinstance(exc, SystemExit)
                    else f"cannot import plugin module {mod!r}: {exc}")
            raise NetworkError(what, plugins.where(i) if isinstance(plugins, LocList) else where,
                               key="plugins") from None


def _prefixed(name: str, prefix: str, local: set) -> str:
    group = name.split(".", 1)[0]
    return f"{prefix}/{name}" if group in local else name


def _expand_includes(data: dict, path: Path, stack: tuple) -> None:
    """Replace ``include:`` items by their groups/links/record, renamed ``prefix/name``."""
    items = require_list(data.get("include"), "include", loc_of(data, "include", data.loc))
    data.pop("include", None)
    for i, item in enumerate(items):
        iloc = items.where(i) if isinstance(items, LocList) else data.loc
        if isinstance(item, str):
            item = {"file": item, "prefix": Path(item).stem}
        item = require_mapping(item, "an include item", iloc)
        for key in item:
            if key not in ("file", "prefix"):
                raise NetworkError(f"unknown key of an include{closest(key, ('file', 'prefix'))}",
                                   loc_of(item, key, iloc), key=str(key))
        if "file" not in item:
            raise NetworkError("an include needs 'file'", iloc, key="include")
        target = (path.parent / str(item["file"])).resolve()
        if target in stack:
            chain = " -> ".join(p.name for p in (*stack, target))
            raise NetworkError(f"include cycle: {chain}", loc_of(item, "file", iloc), key="file")
        if not target.exists():
            raise NetworkError(f"include file not found: {target}", loc_of(item, "file", iloc), key="file")
        frag = load_file(target)
        frag = require_mapping(frag, "an included file", Loc(str(target)))
        for key in frag:
            if key not in FRAGMENT_KEYS and not _is_template(key):
                raise NetworkError(f"key not allowed in an included fragment{closest(key, FRAGMENT_KEYS)}",
                                   loc_of(frag, key), key=str(key))
        frag = _without_templates(frag)
        _import_plugins(frag.get("plugins"), loc_of(frag, "plugins", frag.loc))
        _expand_includes(frag, target, (*stack, target))
        prefix = _check_prefix(item.get("prefix", target.stem), loc_of(item, "prefix", iloc))
        fgroups = require_mapping(frag.get("groups"), "groups", loc_of(frag, "groups", frag.loc))
        _check_names(fgroups, "group")
        local = set(fgroups)
        groups = data["groups"] = require_mapping(data.get("groups"), "groups", loc_of(data, "groups", data.loc))
        for gname, g in fgroups.items():
            new = f"{prefix}/{gname}"
            if new in groups:
                raise NetworkError(f"included group {new!r} clashes with a group of the same name",
                                   loc_of(fgroups, gname), key=new)
            if isinstance(g, dict) and isinstance(g.get("every"), str):     # every: <a group of the fragment>
                g["every"] = _prefixed(g["every"], prefix, local)
            groups[new] = g
            groups.key_locs[new] = loc_of(fgroups, gname)
        links = data["links"] = require_list(data.get("links"), "links", loc_of(data, "links", data.loc))
        flinks = require_list(frag.get("links"), "links", loc_of(frag, "links", frag.loc))
        for j, link in enumerate(flinks):
            link = require_mapping(link, "a link", flinks.where(j) if isinstance(flinks, LocList) else frag.loc)
            for key in ("from", "to"):
                if isinstance(link.get(key), str):
                    link[key] = _prefixed(link[key], prefix, local)
            links.append(link)
            if isinstance(links, LocList):
                links.item_locs.append(link.loc)
        rec = data["record"] = require_list(data.get("record"), "record", loc_of(data, "record", data.loc))
        frec = require_list(frag.get("record"), "record", loc_of(frag, "record", frag.loc))
        for j, r in enumerate(frec):
            rec.append(_prefixed(r, prefix, local) if isinstance(r, str) else r)
            if isinstance(rec, LocList):
                rec.item_locs.append(frec.where(j) if isinstance(frec, LocList) else frag.loc)


def _check_names(names: dict, what: str) -> None:
    """The keys of ``groups:`` or ``devices:`` are strings (YAML reads ``5:`` as a number and ``yes:``
    as a boolean, which would meet a ``"5"`` elsewhere only after a str()), non-empty, without '.'
    (``group.output``, ``--set groups.NAME.key``) or '\\', with '/' only between two parts (an
    included group is ``prefix/name``; a sweep's run directories are named after them), without
    control characters or padding (they are printed, one per line)."""
    for name in names:
        if not isinstance(name, str):
            hint = ("YAML reads yes, no, on, off as booleans: quote it" if isinstance(name, bool)
                    else f"quote it: \"{name}\"")
            raise NetworkError(f"{what} name {name!r} is read as {kind_of(name)}: a {what} name must be a "
                               f"string ({hint})", loc_of(names, name), key=str(name))
        if _blank_or_padded(name) or "." in name or "\\" in name or "" in name.split("/"):
            raise NetworkError(f"a {what} name must be non-empty and contain no '.', '\\', control character, "
                               "leading or trailing space, or '/' at either end or twice in a row",
                               loc_of(names, name), key=name)


def _blank_or_padded(text: str) -> bool:
    """Whether a name is blank, starts or ends with a space, or holds a control character (a line
    break): names that look alike, or break the output."""
    return not text.strip() or text != text.strip() or not text.isprintable()


def _check_prefix(prefix, where: Loc) -> str:
    """An include's ``prefix``: a non-empty string without '.' (it becomes part of group names)."""
    if not isinstance(prefix, str) or not prefix or "." in prefix:
        raise NetworkError(f"an include's prefix must be a non-empty string without '.' (got {shown(prefix)})",
                           where, key="prefix")
    if _blank_or_padded(prefix):
        raise NetworkError(f"an include's prefix must not be blank, start or end with a space, or hold "
                           f"control characters (got {prefix!r})", where, key="prefix")
    return prefix


def _check_periods(groups: dict[str, GroupSpec], raw_groups) -> None:
    """``every: <group>`` names a group, and following the names ends at a number."""
    for gname, gs in groups.items():
        seen = [gname]
        while isinstance(ref := groups[seen[-1]].params.every, str):
            raw = raw_groups[seen[-1]]
            where = loc_of(raw, "every", groups[seen[-1]].loc)
            if ref not in groups:
                raise NetworkError(f"every: no group named {ref!r}{closest(ref, groups)}", where, key="every")
            if ref in seen:
                raise NetworkError("every: groups follow each other's ticks in a loop: "
                                   + " -> ".join([*seen, ref]), where, key="every")
            seen.append(ref)


def _finite(x) -> bool:
    """``math.isfinite(x)``, false for an int too large for a float (400 digits) instead of an error."""
    try:
        return math.isfinite(x)
    except OverflowError:
        return False


def _absolute_file(d: dict, base: Path) -> None:
    """Name ``d["file"]`` absolutely when it is a relative name of a file in ``base`` (the network
    file's directory), as a device's file is: the resolved network (a run directory's
    ``network.yaml``) then reads the same file wherever it is loaded from."""
    file = d.get("file")
    if isinstance(file, str) and not Path(file).is_absolute() and (base / file).exists():
        d["file"] = str((base / file).resolve())


def load_network(source: str | Path | Mapping, overrides: list[str] | tuple = (),
                 base_dir: str | Path | None = None) -> NetworkSpec:
    """Read, resolve and check a network file (or a network given as a mapping).

    Parameters
    ----------
    source : path-like or mapping
        The network file, or its content as a plain mapping (as a test or a script builds it;
        errors then name ``<mapping>`` and the line of the mapping dumped as YAML).
    overrides : list of str
        ``a.b.c=value`` assignments (``--set``), applied after includes are expanded.
    base_dir : path-like, optional
        For a mapping: the directory its relative file names (worlds, includes) start from
        (default: the current directory). Ignored for a file, whose own directory is used.
    """
    registry.load_builtins()
    path, data = _read(source, base_dir)
    _expand_includes(data, path, (path.resolve(),))
    for ov in overrides:
        apply_override(data, ov)
    _import_plugins(data.get("plugins"), loc_of(data, "plugins", data.loc))
    name, dt, seed = _header(data, path)
    devices = _devices(data, path)
    groups = _groups(data, path, devices)
    links = _links(data, path, groups)
    _check_cycles(groups, links)
    record = _record(data, groups)
    _absolute_phase_files(data, path, groups)
    run = check_run(data, groups, devices)
    return NetworkSpec(path=path, name=name, description=str(data.get("description", "")), dt=dt, seed=seed,
                       devices=devices, groups=groups, links=links, record=record, run=run,
                       data=copy.deepcopy(plain(data)))


def _read(source, base_dir) -> tuple[Path, LocDict]:
    """The network's path and its top-level mapping, templates dropped (unknown keys refused)."""
    if isinstance(source, Mapping):
        path = Path(base_dir or ".") / MAPPING
        data = load_text(dump(_as_yaml(plain(dict(source))), sort_keys=False), MAPPING)
    elif not isinstance(source, (str, os.PathLike)):
        raise NetworkError(f"load_network takes a network file's name or a mapping, got {type(source).__name__}",
                           Loc(MAPPING))
    else:
        path = Path(source)
        data = load_file(path)
    if not isinstance(data, dict):
        hint = PROMETHE_HINT if looks_like_promethe(data if isinstance(data, str) else "", str(path)) else ""
        raise NetworkError("a network file must be a mapping with 'groups' and 'links'" + hint,
                           loc_of(data, default=Loc(str(path), 1, 1)))
    for key in data:
        if key not in TOP_KEYS and not _is_template(key):
            raise NetworkError(f"unknown top-level key{closest(key, TOP_KEYS)}; the keys are: {', '.join(TOP_KEYS)} "
                               "(and x-... keys for anchors)", data.where(key), key=str(key))
    return path, _without_templates(data)


def _as_yaml(obj, path: str = ""):
    """A network given as a mapping, with what a script naturally puts in it made YAML: numpy
    scalars and arrays become numbers and lists, tuples lists, paths strings; anything else that
    YAML cannot hold is a NetworkError naming where it is (before: a RepresenterError)."""
    import numpy as np
    if isinstance(obj, dict):
        return {(k.item() if isinstance(k, np.generic) else k): _as_yaml(v, f"{path}.{k}" if path else str(k))
                for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_as_yaml(v, f"{path}.{i}") for i, v in enumerate(obj)]
    if isinstance(obj, (np.ndarray, np.generic)):
        return _as_yaml(obj.tolist(), path)
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if obj is None or isinstance(obj, (str, int, float, bool)):
        return obj
    raise NetworkError(f"a network given as a mapping holds {type(obj).__name__} {shown(obj)}: give numbers, strings, "
                       "booleans, None, lists and mappings", Loc(MAPPING), key=path or None)


def _header(data: dict, path: Path) -> tuple[str, float, int]:
    """The network's ``name`` (it names its run directory), ``dt`` and ``seed``, checked."""
    top = data.loc
    name = data.get("name", "network" if path.name == MAPPING else path.stem)
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise NetworkError(f"{key} must be a string, got {kind_of(data[key])}", loc_of(data, key, top), key=key)
    if not name or "/" in name or "\\" in name or name.startswith("."):
        raise NetworkError(f"the network's name names its run directory (runs/<name>-<time>): it must be non-empty, "
                           f"without '/' or '\\' and not start with '.' (got {shown(name)})", loc_of(data, "name", top),
                           key="name")
    dt = data.get("dt", 1.0)
    seed = data.get("seed", 0)
    if not isinstance(dt, (int, float)) or isinstance(dt, bool) or not _finite(dt) or dt <= 0:
        raise NetworkError(f"dt must be a positive number (got {shown(dt)})", loc_of(data, "dt", top), key="dt")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise NetworkError(f"seed must be a non-negative integer (got {shown(seed)})", loc_of(data, "seed", top), key="seed")
    return str(name), float(dt), int(seed)


def _devices(data: dict, path: Path) -> dict[str, tuple[type, Any, Loc]]:
    """``devices:``: each device's class, validated parameters and place (its file named absolutely)."""
    top = data.loc
    devices: dict[str, tuple[type, Any, Loc]] = {}
    raw_devices = require_mapping(data.get("devices"), "devices", loc_of(data, "devices", top))
    _check_names(raw_devices, "device")
    for dname, d in raw_devices.items():
        dloc = loc_of(raw_devices, dname, top)
        d = require_mapping(d, f"device {dname!r}", dloc)
        dtype = d.get("type")
        if not isinstance(dtype, str) or dtype not in registry.DEVICE_TYPES:
            raise NetworkError(f"unknown device type {shown(dtype)}{closest(dtype, registry.DEVICE_TYPES)}; "
                               f"known: {', '.join(sorted(registry.DEVICE_TYPES))}", loc_of(d, "type", dloc), key="type")
        cls = registry.DEVICE_TYPES[dtype]
        opts = LocDict({k: v for k, v in d.items() if k != "type"})
        opts.loc, opts.key_locs = getattr(d, "loc", dloc), getattr(d, "key_locs", {})
        params = validate(cls.Params, opts, f"device {dname!r} ({dtype})", dloc)
        if isinstance(getattr(params, "file", None), str) and (path.parent / params.file).exists():
            # a device's file is relative to the network file; the resolved copy names it absolutely
            d["file"] = str((path.parent / params.file).resolve())
        devices[str(dname)] = (cls, params, dloc)
    return devices


def _groups(data: dict, path: Path, devices: dict) -> dict[str, GroupSpec]:
    """``groups:``: each group's type and validated parameters (a signal's file named absolutely)."""
    top = data.loc
    groups: dict[str, GroupSpec] = {}
    raw_groups = require_mapping(data.get("groups"), "groups", loc_of(data, "groups", top))
    if not raw_groups:
        raise NetworkError("a network needs at least one group", loc_of(data, "groups", top), key="groups")
    _check_names(raw_groups, "group")
    for gname, g in raw_groups.items():
        gloc = loc_of(raw_groups, gname, top)
        gname = str(gname)
        g = require_mapping(g, f"group {gname!r}", gloc)
        gtype = g.get("type")
        if gtype is None:
            raise NetworkError(f"group {gname!r} has no 'type'", gloc, key=gname)
        if not isinstance(gtype, str) or gtype not in registry.GROUP_TYPES:
            raise NetworkError(f"unknown group type {shown(gtype)}{closest(gtype, registry.GROUP_TYPES)} "
                               "(`neurosim groups` lists them)", loc_of(g, "type", gloc), key="type")
        cls = registry.GROUP_TYPES[gtype]
        opts = LocDict({k: v for k, v in g.items() if k != "type"})
        opts.loc, opts.key_locs = getattr(g, "loc", gloc), getattr(g, "key_locs", {})
        params = validate(cls.Params, opts, f"group {gname!r} ({gtype})", gloc)
        if params.device is not None and params.device not in devices:
            raise NetworkError(f"no device named {params.device!r}{closest(params.device, devices)}",
                               loc_of(g, "device", gloc), key="device")
        if isinstance(getattr(params, "file", None), str):
            _absolute_file(g, path.parent)             # a signal's file
        groups[gname] = GroupSpec(gname, cls, params, gloc)
    _check_periods(groups, raw_groups)
    return groups


def _links(data: dict, path: Path, groups: dict[str, GroupSpec]) -> list[LinkSpec]:
    """``links:``: each link's kind, parameters, source and destination port; a port given more
    links than it takes, or a required port given none, is refused."""
    top = data.loc
    links: list[LinkSpec] = []
    raw_links = require_list(data.get("links"), "links", loc_of(data, "links", top))
    fan_in: dict[tuple[str, str], LinkSpec] = {}
    for i, link in enumerate(raw_links):
        lloc = raw_links.where(i) if isinstance(raw_links, LocList) else top
        link = require_mapping(link, "a link", lloc)
        kind = link.get("kind", "one_to_one")
        if not isinstance(kind, str) or kind not in registry.LINK_KINDS:
            raise NetworkError(f"unknown link kind {shown(kind)}{closest(kind, registry.LINK_KINDS)}; "
                               f"known: {', '.join(sorted(registry.LINK_KINDS))}", loc_of(link, "kind", lloc), key="kind")
        cls = registry.LINK_KINDS[kind]
        for req in ("from", "to"):
            if req not in link:
                raise NetworkError(f"a link needs '{req}'", lloc, key=req)
        params = validate(cls.Params, link, f"link {i + 1} ({kind})", lloc)
        if isinstance(link.get("init"), dict):
            _absolute_file(link["init"], path.parent)  # init: {file: w.npy}
        src, output = split_ref(params.from_, "'from'", loc_of(link, "from", lloc), groups, "from")
        dst = params.to
        if dst not in groups:
            raise NetworkError(f"no group named {dst!r}{closest(dst, groups)}", loc_of(link, "to", lloc), key="to")
        dcls = groups[dst].cls
        if not dcls.ports:
            raise NetworkError(f"group {dst!r} ({dcls.type_name}) takes no input", loc_of(link, "to", lloc), key="to")
        port = params.port or next(iter(dcls.ports))
        if port not in dcls.ports:
            raise NetworkError(f"group {dst!r} ({dcls.type_name}) has no port {port!r}{closest(port, dcls.ports)}; "
                               f"ports: {', '.join(dcls.ports)}", loc_of(link, "port", lloc), key="port")
        if (dst, port) in fan_in and not dcls.ports[port].multiple:
            first = fan_in[(dst, port)]
            raise NetworkError(f"port {dst}.{port} takes one link and is given two (the first at line "
                               f"{first.loc.line})", lloc, key="to")
        spec = LinkSpec(i, cls, params, src, output, dst, port, lloc)
        fan_in[(dst, port)] = spec
        links.append(spec)
    for gname, gs in groups.items():
        for port, decl in gs.cls.ports.items():
            if decl.required and (gname, port) not in fan_in:
                raise NetworkError(f"required port {gname}.{port} ({decl.role}) is not connected", gs.loc, key=gname)
    return links


def _check_cycles(groups: dict[str, GroupSpec], links: list[LinkSpec]) -> None:
    """Refuse a cycle of links with no delay (the updates of a tick could not be ordered)."""
    graph = update_graph(groups, links)
    try:
        cycle = nx.find_cycle(graph)
    except nx.NetworkXNoCycle:
        return
    names = " -> ".join([cycle[0][0], *(e[1] for e in cycle)])
    first = graph.edges[cycle[0][0], cycle[0][1]]["link"]
    raise NetworkError(f"cycle with no delay: {names} (give one of its links 'delay: 1')", first.loc, key="links")


def _record(data: dict, groups: dict[str, GroupSpec]) -> list[tuple[str, str, Loc]]:
    """``record:``: the (group, output, place) of each entry."""
    top = data.loc
    record = []
    raw_rec = require_list(data.get("record"), "record", loc_of(data, "record", top))
    for i, r in enumerate(raw_rec):
        rloc = raw_rec.where(i) if isinstance(raw_rec, LocList) else top
        g, o = split_ref(r, "a record entry", rloc, groups, "record")
        record.append((g, o, rloc))
    return record


def _absolute_phase_files(data: dict, path: Path, groups: dict[str, GroupSpec]) -> None:
    """Name absolutely the signal files a phase's ``set:`` gives (``{signal: {file: ...}}``)."""
    phases = data["run"].get("phases") if isinstance(data.get("run"), dict) else None
    for ph in phases if isinstance(phases, list) else ():
        sets = ph.get("set") if isinstance(ph, dict) else None
        for gname, changes in sets.items() if isinstance(sets, dict) else ():
            if gname in groups and "file" in groups[gname].cls.Params.model_fields and isinstance(changes, dict):
                _absolute_file(changes, path.parent)
