"""Loading and checking a network file (DESIGN.md §2).

:func:`load_network` reads a YAML network file, applies ``--set`` overrides, expands
``include``, imports ``plugins``, and checks every group, link, device and record entry against
the registry. The result is a :class:`NetworkSpec`; :class:`neurosim.engine.Engine` builds it.
Every problem is a :class:`~neurosim.errors.NetworkError` naming file, line, column and key.
"""
from __future__ import annotations

import copy
import hashlib
import importlib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import networkx as nx
import yaml

from neurosim import registry
from neurosim.errors import Loc, NetworkError
from neurosim.params import Field, Params, validate
from neurosim.yamlio import LocDict, LocList, closest, load_file, load_text, loc_of, plain

TOP_KEYS = ("name", "description", "dt", "seed", "devices", "groups", "links", "record",
            "include", "plugins", "run", "templates")
FRAGMENT_KEYS = ("name", "description", "groups", "links", "record", "include", "plugins", "templates")


def _unshared(obj: Any) -> Any:
    """A copy in which no mapping or list appears twice (a YAML alias ``*name`` gives the anchored
    object itself: without this, ``--set`` of one group would change every group sharing it)."""
    if isinstance(obj, dict):
        out = type(obj)((k, _unshared(v)) for k, v in obj.items())
        if isinstance(obj, LocDict):
            out.loc, out.key_locs = obj.loc, dict(obj.key_locs)
        return out
    if isinstance(obj, list):
        out = type(obj)(_unshared(v) for v in obj)
        if isinstance(obj, LocList):
            out.loc, out.item_locs = obj.loc, list(obj.item_locs)
        return out
    return obj


def _without_templates(data: dict) -> dict:
    """``data`` without its ``templates:`` and ``x-...`` keys, blocks that exist to be referred to by
    YAML anchors (``&name``, ``*name``, ``<<: *name``), which the YAML reader has already expanded
    (docs/groups.md, "Templates"); what refers to them is copied, so nothing is shared."""
    for key in [k for k in data if k == "templates" or str(k).startswith("x-")]:
        del data[key]
    return _unshared(data)


class PhaseParams(Params):
    """One phase of a run: it lasts ``steps`` ticks or ``laps`` laps of the route, whichever first."""

    name: str = Field("run", description="label of the phase in metrics and figures")
    steps: int | None = Field(None, ge=0, description="ticks in this phase")
    laps: float | None = Field(None, ge=0, description="laps of the device's route in this phase")
    max_steps: int | None = Field(None, ge=1, description="stop after this many ticks even if laps are not done")
    learning: bool = Field(True, description="false freezes every group's learning in this phase")
    evaluate: bool = Field(False, description="measure the trajectory against the route in this phase (e_t, e_p ...)")
    set: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="group parameters changed when the phase starts: {group: {param: value}}")


class ReportParams(Params):
    """One entry of ``run.report``: a figure for metrics.json and the progress bar, read from an output."""

    output: str = Field(..., description="'group' or 'group.output' (its first neuron is read)")
    reduce: Literal["last", "mean", "max", "sum"] = Field("last", description="how ticks are summarised")
    phases: list[str] | None = Field(None, description="only ticks of these phases (default: all)")


class SnapshotParams(Params):
    """``run.snapshot``: an image output saved as ``panorama.png`` at the end of a run."""

    image: str = Field(..., description="a 2-D image output (e.g. camera.image), drawn in grey")
    points: str | None = Field(None, description="an (N, 2) row/column output (e.g. poi.points) marked on the "
                                                 "image; rows with a negative coordinate are skipped")


class BasinParams(Params):
    """``run.basin``: the grid of starts of ``neurosim basin`` and of the teachers experiment.

    The command line's ``--grid/--headings/--steps`` (``--basin-*`` for the experiment) override
    it. The defaults suit the 2-D world; a rendered camera costs a panorama per start and tick, so
    a PyBullet network sets a coarse grid here.
    """

    grid: int = Field(10, ge=1, description="starts per side of the grid over the world")
    headings: int = Field(4, ge=1, description="headings per grid point")
    steps: int = Field(2000, ge=1, description="ticks each start is run")

    def given(self, grid: int | None, headings: int | None, steps: int | None) -> "BasinParams":
        """This grid with the command line's values put in where they were given."""
        flags = {"grid": grid, "headings": headings, "steps": steps}
        return self.model_copy(update={k: v for k, v in flags.items() if v})


class RunParams(Params):
    """The ``run:`` section: how long a run lasts and in which phases."""

    steps: int = Field(1000, ge=0, description="ticks of a run that has no phases")
    device: str | None = Field(None, description="device whose laps and pose are measured (default: the first)")
    phases: list[PhaseParams] = Field(default_factory=list, description="successive phases")
    report: dict[str, ReportParams] = Field(default_factory=dict, description="figures to report: name -> entry")
    centres: str | None = Field(None, description="a one-hot output (e.g. places.winner): trajectory.png marks "
                                                  "the mean position of each of its winners")
    snapshot: SnapshotParams | None = Field(None, description="the last value of an image output (and points "
                                                              "on it) written to panorama.png")
    basin: BasinParams = Field(default_factory=BasinParams, description="grid of starts of the basin analysis")


@dataclass
class GroupSpec:
    name: str
    cls: type
    params: Any
    loc: Loc


@dataclass
class LinkSpec:
    index: int
    cls: type
    params: Any
    src: str
    output: str
    dst: str
    port: str
    loc: Loc

    @property
    def name(self) -> str:
        return f"{self.src}.{self.output}->{self.dst}.{self.port}"


@dataclass
class NetworkSpec:
    path: Path
    name: str
    description: str
    dt: float
    seed: int
    devices: dict[str, tuple[type, Any, Loc]]
    groups: dict[str, GroupSpec]
    links: list[LinkSpec]
    record: list[tuple[str, str, Loc]]
    run: RunParams
    data: dict = field(repr=False)  # the resolved file, plain

    @property
    def base_dir(self) -> Path:
        return self.path.parent

    def resolved_yaml(self) -> str:
        return yaml.safe_dump(self.data, sort_keys=False, default_flow_style=None)

    def digest(self) -> str:
        return hashlib.sha256(self.resolved_yaml().encode()).hexdigest()[:16]

    def with_seed(self, seed: int) -> "NetworkSpec":
        """The same network with another seed, in its resolved file too."""
        return replace(self, seed=int(seed), data={**self.data, "seed": int(seed)})


# --------------------------------------------------------------------------------------------
def _kind(obj) -> str:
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


def _require_mapping(obj, what: str, where: Loc) -> dict:
    """``obj`` if it is a mapping; an empty LocDict at ``where`` if it is absent (None).

    ``what`` names the value in messages, and is the error's key when it is one word (a section)."""
    if obj is None:
        obj = LocDict()
        obj.loc, obj.key_locs = where, {}
    if not isinstance(obj, dict):
        raise NetworkError(f"{what} must be a mapping, got {_kind(obj)}", loc_of(obj, default=where),
                           key=None if " " in what else what)
    return obj


def _require_list(obj, what: str, where: Loc) -> list:
    """``obj`` if it is a list; an empty LocList at ``where`` if it is absent (None); see _require_mapping."""
    if obj is None:
        obj = LocList()
        obj.loc, obj.item_locs = where, []
    if not isinstance(obj, list):
        raise NetworkError(f"{what} must be a list, got {_kind(obj)}", loc_of(obj, default=where),
                           key=None if " " in what else what)
    return obj


def apply_override(data: dict, assignment: str) -> None:
    """Apply ``a.b.c=value`` (value parsed as YAML) to ``data`` in place."""
    where = Loc("--set")
    if "=" not in assignment:
        raise NetworkError(f"expected KEY=VALUE, got {assignment!r}", where, key=assignment)
    path, _, text = assignment.partition("=")
    path = path.strip()
    try:
        value = load_text(text, f"--set {path}")
    except NetworkError as exc:
        raise NetworkError(exc.message, where, key=path) from None
    node: Any = data
    parts = path.split(".")
    if parts[0] == "templates" or parts[0].startswith("x-"):
        raise NetworkError("templates cannot be changed with --set (their anchors are expanded when the file "
                           "is read): set the groups or links that use them", where, key=path)
    if parts[0] not in TOP_KEYS:
        raise NetworkError(f"no top-level key {parts[0]!r}{closest(parts[0], TOP_KEYS)}", where, key=path)
    if parts[0] == "include":
        raise NetworkError("include cannot be changed with --set (includes are expanded first)", where, key=path)
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            try:
                idx = int(part)
                node[idx]
            except (ValueError, IndexError):
                raise NetworkError(f"no item {part!r} in a list of {len(node)}", where, key=path) from None
            if last:
                node[idx] = value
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
    plugins = _require_list(plugins, "plugins", where)
    for i, mod in enumerate(plugins):
        if not isinstance(mod, str):
            raise NetworkError(f"a plugin is a module name, got {_kind(mod)}",
                               plugins.where(i) if isinstance(plugins, LocList) else where, key="plugins")
        try:
            importlib.import_module(mod)
        except Exception as exc:  # noqa: BLE001 - any failure to import is the user's to fix
            raise NetworkError(f"cannot import plugin module {mod!r}: {exc}",
                               plugins.where(i) if isinstance(plugins, LocList) else where, key="plugins") from None


def _prefixed(name: str, prefix: str, local: set) -> str:
    group = name.split(".", 1)[0]
    return f"{prefix}/{name}" if group in local else name


def _expand_includes(data: dict, path: Path, stack: tuple) -> None:
    """Replace ``include:`` items by their groups/links/record, renamed ``prefix/name``."""
    items = _require_list(data.get("include"), "include", loc_of(data, "include", data.loc))
    data.pop("include", None)
    for i, item in enumerate(items):
        iloc = items.where(i) if isinstance(items, LocList) else data.loc
        if isinstance(item, str):
            item = {"file": item, "prefix": Path(item).stem}
        item = _require_mapping(item, "an include item", iloc)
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
        frag = _require_mapping(frag, "an included file", Loc(str(target)))
        for key in frag:
            if key not in FRAGMENT_KEYS and not str(key).startswith("x-"):
                raise NetworkError(f"key not allowed in an included fragment{closest(key, FRAGMENT_KEYS)}",
                                   loc_of(frag, key), key=str(key))
        frag = _without_templates(frag)
        _import_plugins(frag.get("plugins"), loc_of(frag, "plugins", frag.loc))
        _expand_includes(frag, target, (*stack, target))
        prefix = str(item.get("prefix", target.stem))
        fgroups = _require_mapping(frag.get("groups"), "groups", loc_of(frag, "groups", frag.loc))
        local = set(fgroups)
        groups = data["groups"] = _require_mapping(data.get("groups"), "groups", loc_of(data, "groups", data.loc))
        for gname, g in fgroups.items():
            new = f"{prefix}/{gname}"
            if new in groups:
                raise NetworkError(f"included group {new!r} clashes with a group of the same name",
                                   loc_of(fgroups, gname), key=new)
            groups[new] = g
            groups.key_locs[new] = loc_of(fgroups, gname)
        links = data["links"] = _require_list(data.get("links"), "links", loc_of(data, "links", data.loc))
        flinks = _require_list(frag.get("links"), "links", loc_of(frag, "links", frag.loc))
        for j, link in enumerate(flinks):
            link = _require_mapping(link, "a link", flinks.where(j) if isinstance(flinks, LocList) else frag.loc)
            for key in ("from", "to"):
                if isinstance(link.get(key), str):
                    link[key] = _prefixed(link[key], prefix, local)
            links.append(link)
            if isinstance(links, LocList):
                links.item_locs.append(link.loc)
        rec = data["record"] = _require_list(data.get("record"), "record", loc_of(data, "record", data.loc))
        frec = _require_list(frag.get("record"), "record", loc_of(frag, "record", frag.loc))
        for j, r in enumerate(frec):
            rec.append(_prefixed(r, prefix, local) if isinstance(r, str) else r)
            if isinstance(rec, LocList):
                rec.item_locs.append(frec.where(j) if isinstance(frec, LocList) else frag.loc)


def _split_ref(ref: Any, what: str, where: Loc, groups: dict[str, GroupSpec], key: str) -> tuple[str, str]:
    if not isinstance(ref, str) or not ref:
        raise NetworkError(f"{what} must be 'group' or 'group.output'", where, key=key)
    gname, _, output = ref.partition(".")
    if gname not in groups:
        raise NetworkError(f"no group named {gname!r}{closest(gname, groups)}", where, key=key)
    cls = groups[gname].cls
    output = output or cls.outputs[0]
    if output not in cls.outputs:
        raise NetworkError(f"group {gname!r} ({cls.type_name}) has no output {output!r}"
                           f"{closest(output, cls.outputs)}; outputs: {', '.join(cls.outputs)}", where, key=key)
    return gname, output


def load_network(path: str | Path, overrides: list[str] | tuple = ()) -> NetworkSpec:
    """Read, resolve and check a network file.

    Parameters
    ----------
    path : path-like
        The network file.
    overrides : list of str
        ``a.b.c=value`` assignments (``--set``), applied after includes are expanded.
    """
    registry.load_builtins()
    path = Path(path)
    data = load_file(path)
    if not isinstance(data, dict):
        raise NetworkError("a network file must be a mapping with 'groups' and 'links'",
                           loc_of(data, default=Loc(str(path), 1, 1)))
    top = data.loc
    for key in data:
        if key not in TOP_KEYS and not str(key).startswith("x-"):
            raise NetworkError(f"unknown top-level key{closest(key, TOP_KEYS)}; the keys are: {', '.join(TOP_KEYS)} "
                               "(and x-... keys for anchors)", data.where(key), key=str(key))
    data = _without_templates(data)
    _expand_includes(data, path, (path.resolve(),))
    for ov in overrides:
        apply_override(data, ov)
    _import_plugins(data.get("plugins"), loc_of(data, "plugins", top))

    name = data.get("name", path.stem)
    dt = data.get("dt", 1.0)
    seed = data.get("seed", 0)
    if not isinstance(dt, (int, float)) or isinstance(dt, bool) or dt <= 0:
        raise NetworkError(f"dt must be a positive number (got {dt!r})", loc_of(data, "dt", top), key="dt")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise NetworkError(f"seed must be a non-negative integer (got {seed!r})", loc_of(data, "seed", top), key="seed")

    # devices ---------------------------------------------------------------------------------
    devices: dict[str, tuple[type, Any, Loc]] = {}
    raw_devices = _require_mapping(data.get("devices"), "devices", loc_of(data, "devices", top))
    for dname, d in raw_devices.items():
        dloc = loc_of(raw_devices, dname, top)
        d = _require_mapping(d, f"device {dname!r}", dloc)
        dtype = d.get("type")
        if not isinstance(dtype, str) or dtype not in registry.DEVICE_TYPES:
            raise NetworkError(f"unknown device type {dtype!r}{closest(dtype, registry.DEVICE_TYPES)}; "
                               f"known: {', '.join(sorted(registry.DEVICE_TYPES))}", loc_of(d, "type", dloc), key="type")
        cls = registry.DEVICE_TYPES[dtype]
        opts = LocDict({k: v for k, v in d.items() if k != "type"})
        opts.loc, opts.key_locs = getattr(d, "loc", dloc), getattr(d, "key_locs", {})
        params = validate(cls.Params, opts, f"device {dname!r} ({dtype})", dloc)
        if isinstance(getattr(params, "file", None), str) and (path.parent / params.file).exists():
            # a device's file is relative to the network file; the resolved copy names it absolutely
            d["file"] = str((path.parent / params.file).resolve())
        devices[str(dname)] = (cls, params, dloc)

    # groups ----------------------------------------------------------------------------------
    groups: dict[str, GroupSpec] = {}
    raw_groups = _require_mapping(data.get("groups"), "groups", loc_of(data, "groups", top))
    if not raw_groups:
        raise NetworkError("a network needs at least one group", loc_of(data, "groups", top), key="groups")
    for gname, g in raw_groups.items():
        gloc = loc_of(raw_groups, gname, top)
        gname = str(gname)
        if "." in gname or not gname:
            raise NetworkError("a group name must be non-empty and contain no '.'", gloc, key=gname)
        g = _require_mapping(g, f"group {gname!r}", gloc)
        gtype = g.get("type")
        if gtype is None:
            raise NetworkError(f"group {gname!r} has no 'type'", gloc, key=gname)
        if not isinstance(gtype, str) or gtype not in registry.GROUP_TYPES:
            raise NetworkError(f"unknown group type {gtype!r}{closest(gtype, registry.GROUP_TYPES)} "
                               "(`neurosim groups` lists them)", loc_of(g, "type", gloc), key="type")
        cls = registry.GROUP_TYPES[gtype]
        opts = LocDict({k: v for k, v in g.items() if k != "type"})
        opts.loc, opts.key_locs = getattr(g, "loc", gloc), getattr(g, "key_locs", {})
        params = validate(cls.Params, opts, f"group {gname!r} ({gtype})", gloc)
        if params.device is not None and params.device not in devices:
            raise NetworkError(f"no device named {params.device!r}{closest(params.device, devices)}",
                               loc_of(g, "device", gloc), key="device")
        groups[gname] = GroupSpec(gname, cls, params, gloc)

    # links -----------------------------------------------------------------------------------
    links: list[LinkSpec] = []
    raw_links = _require_list(data.get("links"), "links", loc_of(data, "links", top))
    fan_in: dict[tuple[str, str], LinkSpec] = {}
    for i, link in enumerate(raw_links):
        lloc = raw_links.where(i) if isinstance(raw_links, LocList) else top
        link = _require_mapping(link, "a link", lloc)
        kind = link.get("kind", "one_to_one")
        if not isinstance(kind, str) or kind not in registry.LINK_KINDS:
            raise NetworkError(f"unknown link kind {kind!r}{closest(kind, registry.LINK_KINDS)}; "
                               f"known: {', '.join(sorted(registry.LINK_KINDS))}", loc_of(link, "kind", lloc), key="kind")
        cls = registry.LINK_KINDS[kind]
        for req in ("from", "to"):
            if req not in link:
                raise NetworkError(f"a link needs '{req}'", lloc, key=req)
        params = validate(cls.Params, link, f"link {i + 1} ({kind})", lloc)
        src, output = _split_ref(params.from_, "'from'", loc_of(link, "from", lloc), groups, "from")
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

    # cycles with no delay ----------------------------------------------------------------------
    graph = nx.DiGraph()
    graph.add_nodes_from(groups)
    for ls in links:
        if ls.params.delay == 0 and groups[ls.dst].cls.ports[ls.port].at == "update":
            graph.add_edge(ls.src, ls.dst, link=ls)
    try:
        cycle = nx.find_cycle(graph)
    except nx.NetworkXNoCycle:
        cycle = None
    if cycle:
        names = " -> ".join([cycle[0][0], *(e[1] for e in cycle)])
        first = graph.edges[cycle[0][0], cycle[0][1]]["link"]
        raise NetworkError(f"cycle with no delay: {names} (give one of its links 'delay: 1')", first.loc, key="links")

    # record ----------------------------------------------------------------------------------
    record = []
    raw_rec = _require_list(data.get("record"), "record", loc_of(data, "record", top))
    for i, r in enumerate(raw_rec):
        rloc = raw_rec.where(i) if isinstance(raw_rec, LocList) else top
        g, o = _split_ref(r, "a record entry", rloc, groups, "record")
        record.append((g, o, rloc))

    run_raw = data.get("run")
    run = validate(RunParams, _require_mapping(run_raw, "run", loc_of(data, "run", top)), "run", loc_of(data, "run", top))
    if run.device is not None and run.device not in devices:
        raise NetworkError(f"no device named {run.device!r}{closest(run.device, devices)}",
                           loc_of(run_raw, "device", top), key="run.device")
    for rname, rep in run.report.items():
        _split_ref(rep.output, f"run.report.{rname}", loc_of(run_raw, "report", top), groups, f"run.report.{rname}")
    if run.centres:
        _split_ref(run.centres, "run.centres", loc_of(run_raw, "centres", top), groups, "run.centres")
    if run.snapshot:
        snap_raw = run_raw.get("snapshot") if isinstance(run_raw, dict) else None
        for key in ("image", "points"):
            if getattr(run.snapshot, key):
                _split_ref(getattr(run.snapshot, key), f"run.snapshot.{key}",
                           loc_of(snap_raw, key, loc_of(run_raw, "snapshot", top)), groups, f"run.snapshot.{key}")
    for i, ph in enumerate(run.phases):
        for gname, changes in ph.set.items():
            if gname not in groups:
                raise NetworkError(f"phase {ph.name!r} sets parameters of an unknown group {gname!r}"
                                   f"{closest(gname, groups)}", loc_of(run_raw, "phases", top), key="run.phases")
            model = groups[gname].cls.Params
            bad = [k for k in changes if k not in model.model_fields]
            if bad:
                raise NetworkError(f"phase {ph.name!r}: unknown parameter {bad[0]!r} of group {gname!r}"
                                   f"{closest(bad[0], model.model_fields)}", loc_of(run_raw, "phases", top),
                                   key="run.phases")
            # the values too, so that a bad one stops the load rather than the run when the phase starts
            merged = LocDict({**groups[gname].params.model_dump(by_alias=True), **changes})
            merged.loc, merged.key_locs = loc_of(run_raw, "phases", top), {}
            validate(model, merged, f"phase {ph.name!r} sets group {gname!r}", merged.loc)

    resolved = plain(data)
    return NetworkSpec(path=path, name=str(name), description=str(data.get("description", "")), dt=float(dt),
                       seed=int(seed), devices=devices, groups=groups, links=links, record=record, run=run,
                       data=copy.deepcopy(resolved))
