"""A checked network: what :func:`neurosim.loader.load_network` gives and the engine builds.

Plain data: each group's type and validated parameters, each link's kind, source, target and
port, the devices, the recorded outputs, the ``run:`` section, and the resolved file.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from neurosim.errors import Loc, NetworkError
from neurosim.yamlio import closest
from neurosim.runspec import RunParams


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
