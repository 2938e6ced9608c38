"""A source → group → recorder harness for testing one group type or link kind.

>>> out = drive("neurons", {"size": 2, "transfer": "relu"},
...             inputs={"input": np.array([[1.0, -1.0], [2.0, 0.5]])})
>>> out["out"][:, 0]          # (T, B, *shape): one row per tick
array([[1. , 0. ],
       [2. , 0.5]])

The inputs are fed by ``array_source`` groups (one per port) through links you choose, the
group under test runs in a real :class:`~neurosim.engine.Engine`, and every output is recorded
each tick.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from neurosim.engine import Engine
from neurosim.errors import Loc, NetworkError
from neurosim.group import Group, GroupParams, Port  # noqa: F401
from neurosim.loader import load_network
from neurosim.params import Field
from neurosim.registry import group_type

_DATA: dict[str, np.ndarray] = {}


@group_type("array_source")
class ArraySource(Group):
    """Test source: plays back an array ``(T, B, *shape)`` registered in :mod:`neurosim.testing`
    (one frame per tick, holding the last)."""

    class Params(GroupParams):
        key: str = Field(..., description="name of the registered array")

    outputs = ("out",)

    def output_shapes(self, inputs):
        return {"out": _DATA[self.p.key].shape[2:]}

    def reset(self, batch):
        super().reset(batch)
        self._t = 0

    def update(self, x):
        data = _DATA[self.p.key]
        self.out["out"] = np.array(data[min(self._t, len(data) - 1)], dtype=float)
        self._t += 1


def drive(type_name: str, params: dict | None = None, inputs: dict[str, Any] | None = None,
          links: dict[str, dict] | None = None, steps: int | None = None, learning: bool = True,
          batch: int = 1, devices: dict | None = None, seed: int = 0, engine_out: list | None = None):
    """Run one group of ``type_name`` fed by ``inputs`` and return its recorded outputs.

    Parameters
    ----------
    inputs : dict
        ``port -> array`` of shape ``(T, *shape)`` (batch 1) or ``(T, B, *shape)`` when ``batch > 1``.
        Several links into one port: use ``"port#2"`` as a second key.
    links : dict
        ``port -> link options`` (kind, weight, init, delay, learn ...); default one_to_one.
    steps : int
        Ticks to run (default: the longest input).
    devices : dict
        ``name -> device entry`` as in a network file (paths absolute).
    engine_out : list
        If given, the engine is appended to it (to inspect links and state afterwards).

    Returns
    -------
    dict
        ``output -> array (T, B, *shape)``.

    Raises
    ------
    NetworkError
        An input that is not an array of numbers ``(T, *shape)`` (``(T, B, *shape)``) with at
        least one tick, ``steps`` below 1, or a group that writes an output of another shape or
        kind than it declared (checked after the first tick, as a run does).
    """
    inputs = inputs or {}
    links = links or {}
    groups: dict[str, Any] = {"g": {"type": type_name, **(params or {})}}
    link_list = []
    for port_key, arr in inputs.items():
        arr = _input(port_key, arr, batch)
        if batch == 1:
            arr = arr[:, None, ...]
        key = f"{id(arr)}:{port_key}"
        _DATA[key] = arr
        src = "src_" + port_key.replace("#", "_")
        groups[src] = {"type": "array_source", "key": key}
        port = port_key.split("#")[0]
        link_list.append({"from": src, "to": "g", "port": port, **links.get(port_key, {})})
    net = {"name": f"drive_{type_name}", "seed": seed, "groups": groups, "links": link_list}
    if devices:
        net["devices"] = devices
    spec = load_network(net)
    if steps is None:
        steps = max((len(np.asarray(a)) for a in inputs.values()), default=1)
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise NetworkError(f"steps must be an integer >= 1 (got {steps!r})", Loc("drive"), key="steps")
    engine = Engine(spec, batch=batch, learning=learning and batch == 1)
    g = engine.groups["g"]
    rec: dict[str, list] = {o: [] for o in g.outputs}
    for _ in range(steps):
        engine.step()
        if engine.t == 1:                   # once: the group writes what it declared, as in a run
            engine.check_outputs()
        for o in g.outputs:
            rec[o].append(np.array(g.out[o], copy=True))
    if engine_out is not None:
        engine_out.append(engine)
    return {o: np.stack(v) for o, v in rec.items()}


def _input(port_key: str, arr, batch: int) -> np.ndarray:
    """``inputs[port_key]`` as a float array of at least one tick, ``(T, *shape)`` for batch 1 or
    ``(T, batch, *shape)``; a NetworkError naming the port otherwise."""
    try:
        a = np.asarray(arr, dtype=float)
    except (TypeError, ValueError) as exc:
        raise NetworkError(f"the input of port {port_key!r} is not an array of numbers: {exc}",
                           Loc("drive"), key=port_key) from None
    layout = "(T, *shape)" if batch == 1 else f"(T, B={batch}, *shape)"
    if a.ndim < (1 if batch == 1 else 2) or len(a) == 0 or (batch > 1 and a.shape[1] != batch):
        raise NetworkError(f"the input of port {port_key!r} has shape {a.shape}; it needs {layout}, one "
                           "row per tick and at least one tick", Loc("drive"), key=port_key)
    return a
