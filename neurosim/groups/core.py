"""Generic groups: constant, neurons (weighted sum through a transfer function)."""
from __future__ import annotations

from typing import Literal

import numpy as np

from neurosim.group import Group, GroupParams, Port
from neurosim.params import Field
from neurosim.registry import group_type


@group_type("constant")
class Constant(Group):
    """A constant output: ``value`` (a number, broadcast to ``size``, or a list)."""

    class Params(GroupParams):
        value: float | list[float] = Field(0.0, description="the value (a number or a list)")
        size: int = Field(1, ge=1, description="number of neurons when value is a number")

    outputs = ("out",)

    def output_shapes(self, inputs):
        v = self.p.value
        return {"out": (len(v),) if isinstance(v, list) else (self.p.size,)}

    def reset(self, batch):
        super().reset(batch)
        self.out["out"] = np.broadcast_to(np.asarray(self.p.value, float), (batch, *self.shapes["out"])).copy()

    def update(self, x):
        pass


TRANSFER = {
    "linear": lambda u, p: u,
    "threshold": lambda u, p: (u > p.threshold).astype(float),
    "sigmoid": lambda u, p: 1.0 / (1.0 + np.exp(-p.slope * (u - p.threshold))),
    "tanh": lambda u, p: np.tanh(p.slope * u),
    "relu": lambda u, p: np.maximum(u - p.threshold, 0.0),
}


@group_type("neurons")
class Neurons(Group):
    """``out = f(input + bias)``: the weighted sum of the input links through a transfer function.

    f is one of linear (u), threshold (1 if u > threshold), sigmoid (1/(1+exp(-slope (u-threshold)))),
    tanh (tanh(slope u)) and relu (max(u - threshold, 0)).
    """

    class Params(GroupParams):
        size: int = Field(1, ge=1, description="number of neurons")
        transfer: Literal["linear", "threshold", "sigmoid", "tanh", "relu"] = Field("linear", description="f")
        threshold: float = Field(0.0, description="threshold of threshold/sigmoid/relu")
        slope: float = Field(1.0, description="slope of sigmoid/tanh")
        bias: float = Field(0.0, description="added to the input")

    ports = {"input": Port("input", required=False, multiple=True, doc="summed inputs")}
    outputs = ("out",)

    def port_shape(self, port):
        return (self.p.size,)

    def output_shapes(self, inputs):
        return {"out": (self.p.size,)}

    def reset(self, batch):
        super().reset(batch)
        self._f = TRANSFER[self.p.transfer]

    def update(self, x):
        u = x.get("input")
        u = self.p.bias if u is None else (u + self.p.bias if self.p.bias else u)
        self.out["out"] = np.broadcast_to(self._f(u, self.p), (self.batch, self.p.size)) if np.ndim(u) == 0 \
            else self._f(u, self.p)
