"""The built-in link kinds (Promethe's): one_to_one, one_to_all, one_to_neighborhood, random, modulation."""
from __future__ import annotations

import numpy as np

from neurosim.errors import ShapeError
from neurosim.links.base import Link, LinkParams
from neurosim.params import Field
from neurosim.registry import link_kind


@link_kind("one_to_one")
class OneToOne(Link):
    """Neuron i of the source drives neuron i of the target, times a scalar ``weight``.

    ``out = weight * x``; source and port shapes must match (when the port declares one).
    A learnable one_to_one link has one weight per neuron, starting at ``weight``.
    """

    class Params(LinkParams):
        weight: float = Field(1.0, description="scalar gain (initial per-neuron weight when learnable)")

    def build(self, src_shape, port_shape):
        if port_shape is not None and tuple(port_shape) != tuple(src_shape):
            raise ShapeError(f"one_to_one needs equal shapes, source {tuple(src_shape)} vs port {tuple(port_shape)}")
        if self.spec.learn:
            self.W = np.full(src_shape, self.p.weight)
        return tuple(src_shape)

    def forward(self, x):
        self.pre = x
        if self.W is not None:
            return x * self.W
        return x if self.p.weight == 1.0 else x * self.p.weight


@link_kind("one_to_all")
class OneToAll(Link):
    """Every source neuron drives every target neuron: ``out = x_flat @ W.T`` with ``W`` of shape
    ``(n_target, n_source)``, reshaped to the port's shape."""

    Params = LinkParams

    def build(self, src_shape, port_shape):
        port_shape = self.need_port_shape(port_shape, "one_to_all")
        self._shape = port_shape
        self.W = self.init_weights((int(np.prod(port_shape)), int(np.prod(src_shape))))
        return port_shape

    def forward(self, x):
        self.pre = x
        b = x.shape[0]
        y = x.reshape(b, -1) @ self.W.T
        return y.reshape(b, *self._shape)
