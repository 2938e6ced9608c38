"""A checked network: what :func:`neurosim.loader.load_network` gives and the engine builds.

Plain data: each group's type and validated parameters, each link's kind, source, target and
port, the devices, the recorded outputs, the ``run:`` section, and the resolved file.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import networkx as nx

from neurosim.errors import Loc, NetworkError
from neurosim.yamlio import closest, dump
from neurosim.runspec import RunParams


def whole(value, what: str, low: int, where: Loc) -> int:
    """``value`` as an int when it is an integer (not a bool) of at least ``low``; a NetworkError
    naming ``what`` otherwise (a script's ``Engine(spec, batch=1.5)``, ``seed=-1``)."""
    import numpy as np
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < low:
        raise NetworkError(f"{what} must be >= {low}, an integer (got {value!r})", where)
    return int(value)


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
        return dump(self.data, sort_keys=False, default_flow_style=None)

    def digest(self) -> str:
        return hashlib.sha256(self.resolved_yaml().encode()).hexdigest()[:16]

    def run_device(self) -> str | None:
        """The name of the run's device: ``run.device``, else the first device, else None.

        Its laps end the phases, its pose is the trajectory, its route is what the metrics, the
        basin analysis and ``--world`` refer to.
        """
        return self.run.device or next(iter(self.devices), None)

    def update_graph(self) -> nx.DiGraph:
        """The zero-delay update graph of the network (see :func:`update_graph`)."""
        return update_graph(self.groups, self.links)

    def with_seed(self, seed: int) -> "NetworkSpec":
        """The same network with another seed, in its resolved file too."""
        seed = whole(seed, "the seed", 0, Loc(str(self.path)))
        return replace(self, seed=seed, data={**self.data, "seed": seed})


def update_graph(groups: dict[str, GroupSpec], links: list[LinkSpec]) -> nx.DiGraph:
    """The groups, with an edge ``src -> dst`` for each link that orders a tick's updates.

    A link orders them when it has no delay and goes into a port read in ``update`` (not one
    declared ``at="learn"``). The edge's ``link`` attribute is the (last) such LinkSpec. The
    loader refuses a cycle of it, the engine updates the groups in a topological order of it,
    ``neurosim graph`` draws its generations as columns.
    """
    graph = nx.DiGraph()
    graph.add_nodes_from(groups)
    for ls in links:
        if orders_update(groups, ls):
            graph.add_edge(ls.src, ls.dst, link=ls)
    return graph


def orders_update(groups: dict[str, GroupSpec], ls: LinkSpec) -> bool:
    """Whether link ``ls`` orders a tick's updates (an edge of :func:`update_graph`)."""
    return ls.params.delay == 0 and groups[ls.dst].cls.ports[ls.port].at == "update"


def split_ref(ref: Any, what: str, where: Loc, groups: dict[str, GroupSpec], key: str) -> tuple[str, str]:
    """``(group, output)`` of ``'group'`` or ``'group.output'``, checked against ``groups``."""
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
