"""A network file, loaded and checked: the public entry point.

``load_network(path_or_mapping, overrides)`` (:mod:`neurosim.loader`) gives a
:class:`~neurosim.spec.NetworkSpec` (:mod:`neurosim.spec`), whose ``run`` section is declared in
:mod:`neurosim.runspec`; :class:`neurosim.engine.Engine` builds it.
"""
from neurosim.loader import TOP_KEYS, apply_override, load_network
from neurosim.runspec import BasinParams, PhaseParams, ReportParams, RunParams, SnapshotParams
from neurosim.spec import GroupSpec, LinkSpec, NetworkSpec

__all__ = ["TOP_KEYS", "apply_override", "load_network", "BasinParams", "PhaseParams", "ReportParams",
           "RunParams", "SnapshotParams", "GroupSpec", "LinkSpec", "NetworkSpec"]
