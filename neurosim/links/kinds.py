"""The built-in link kinds (Promethe's): one_to_one, one_to_all, one_to_neighborhood, random, modulation."""
from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import field_validator, model_validator
from scipy.ndimage import correlate

from neurosim.errors import ShapeError
from neurosim.links.base import Link, LinkParams, take_columns
from neurosim.params import MAX_COUNT, MAX_SPAN, Field, check_rows
from neurosim.registry import link_kind


@link_kind("one_to_one")
class OneToOne(Link):
    """Neuron i of the source drives neuron i of the target, times a scalar ``weight``.

    ``out = weight * x``; source and port shapes must match (when the port declares one).
    A learnable one_to_one link has one weight per neuron, starting at ``weight`` (or drawn as
    ``init`` says when ``init`` is given): ``out = W * x``.
    """

    class Params(LinkParams):
        weight: float = Field(1.0, description="scalar gain (initial per-neuron weight when learnable)")

    def build(self, src_shape, port_shape):
        if port_shape is not None and tuple(port_shape) != tuple(src_shape):
            raise ShapeError(f"one_to_one needs equal shapes, source {tuple(src_shape)} vs port {tuple(port_shape)}")
        if self.spec.learn:
            self.W = (np.full(src_shape, self.p.weight) if self.spec.init is None
                      else self.init_weights(tuple(src_shape)))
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
    matrix = True

    @property
    def W(self):
        return self._W

    @W.setter
    def W(self, value):
        # W.T kept as a view, made once per new W rather than each tick (a change in place shows in it)
        self._W, self._WT = value, None if value is None else value.T
        # batches from this size on look for a one-hot input (see _one_hot); smaller ones multiply
        self._sparse_batch = None if value is None else -(-self.SPARSE_WORK // max(value.size, 1))
        self._plain_below = self._sparse_batch if value is not None and self._vectors else 0   # vectors, B small

    def build(self, src_shape, port_shape):
        port_shape = self.need_port_shape(port_shape, "one_to_all")
        self._shape = port_shape
        self._vectors = len(port_shape) == 1 and len(src_shape) == 1   # the common case
        self.W = self.init_weights((int(np.prod(port_shape)), int(np.prod(src_shape))))
        return port_shape

    #: Products of at least this many multiply-adds (batch x sources x targets) look for a sparse input.
    SPARSE_WORK = 1 << 18

    def forward(self, x):
        self.pre = x
        b = x.shape[0]
        if b < self._plain_below:                        # the common case, first
            return x @ self._WT
        flat = x if self._vectors else x.reshape(b, -1)
        out = self._one_hot(flat) if b >= self._sparse_batch else None
        if out is None:
            out = flat @ self._WT
        return out if self._vectors else out.reshape(b, *self._shape)

    def _one_hot(self, flat):
        """``flat @ W.T`` for an input with at most one non-zero per sample (a winner's one-hot),
        else None.

        Row b is then ``v_b W[:, i_b]`` (v_b its non-zero, at i_b; 0 for an all-zero row), the one
        term of the product's sum that is not an exact zero, so the same numbers as the product:
        ``+ 0.0`` gives the product's +0 where ``v_b W[k, i_b]`` is -0, and with a non-finite
        weight (0 x inf is NaN in the product) the product is used.
        """
        if flat.dtype != np.float64 or self._WT.dtype != np.float64:
            return None
        idx = flat.argmax(axis=1)                         # the non-zero when it is positive
        val = flat[np.arange(len(flat)), idx]
        # (flat != 0 counted: the same count, and a third of the time of counting the floats themselves)
        if np.count_nonzero(val) != np.count_nonzero(flat != 0) or not np.isfinite(self._WT).all():
            return None                                   # two non-zeros in a sample, or a negative one
        out = self._WT[idx]
        out *= val[:, None]
        out += 0.0
        return out


@link_kind("one_to_neighborhood")
class OneToNeighborhood(Link):
    """A kernel ``K`` slid over a 1-D or 2-D map: ``out[i] = weight * sum_k K[k] x[i + k - c]``.

    ``c`` is the kernel's centre (its size must be odd on each axis), so an explicit kernel
    ``[a, b, c]`` gives ``out[i] = a x[i-1] + b x[i] + c x[i+1]`` (a correlation). Source and
    target have the same map shape. ``gaussian``: ``K[d] = exp(-|d|^2 / (2 sigma^2))`` (peak 1)
    for offsets ``|d_axis| <= radius`` (default ``ceil(3 sigma)``); ``box``: ``K[d] = 1`` for
    ``|d_axis| <= radius`` (default 1). On an axis of n neurons the kernel reaches at most n - 1
    neurons away (every neuron): a wider default radius stops there, a radius given wider than
    every axis is refused. ``wrap: true`` joins opposite edges (a ring or torus);
    otherwise the map is padded with zeros. When learnable, ``W`` is the kernel ``weight * K``
    (shared by all positions); otherwise ``W`` is None and the kernel is fixed. ``init`` is not
    used: the kernel gives the weights.
    """

    class Params(LinkParams):
        kernel: Literal["gaussian", "box"] | list[float] | list[list[float]] = Field(
            "gaussian", description="gaussian, box, or explicit weights (a list, or a list of rows for 2-D)")
        sigma: float = Field(1.0, gt=0.0, le=MAX_SPAN, description="gaussian: width in neurons")
        radius: int | None = Field(None, ge=0, le=MAX_COUNT, description="half-size of gaussian/box kernels in neurons")
        weight: float = Field(1.0, description="gain multiplying the kernel")
        wrap: bool = Field(False, description="wrap around at the edges")

        @field_validator("kernel")
        @classmethod
        def _rectangular(cls, kernel):
            check_rows(kernel if isinstance(kernel, list) else None, "a kernel")
            return kernel

    def _kernel(self, shape: tuple) -> np.ndarray:
        p = self.p
        if isinstance(p.kernel, list):
            k = np.asarray(p.kernel, dtype=float)
            if k.ndim != len(shape):
                raise ShapeError(f"a {k.ndim}-D kernel on a {len(shape)}-D map")
            if any(n % 2 == 0 for n in k.shape):
                raise ShapeError(f"the kernel needs an odd size on each axis (got {k.shape})")
            return k * p.weight
        if p.radius is not None and p.radius >= max(shape):
            raise ShapeError(f"radius {p.radius} is wider than the map {shape}: a radius of {max(shape) - 1} "
                             "already reaches every neuron")
        r = p.radius if p.radius is not None else 1 if p.kernel == "box" else math.ceil(3 * p.sigma)
        radii = [min(r, n - 1) for n in shape]          # beyond n - 1 on an axis: nothing more to reach
        if p.kernel == "box":
            return np.full([2 * ri + 1 for ri in radii], p.weight)
        g = [np.exp(-(np.arange(-ri, ri + 1, dtype=float) / p.sigma) ** 2 / 2) for ri in radii]
        return p.weight * (g[0] if len(shape) == 1 else np.outer(g[0], g[1]))

    def build(self, src_shape, port_shape):
        src_shape = tuple(src_shape)
        if port_shape is not None and tuple(port_shape) != src_shape:
            raise ShapeError(f"one_to_neighborhood needs equal map shapes, source {src_shape} "
                             f"vs port {tuple(port_shape)}")
        if len(src_shape) not in (1, 2):
            raise ShapeError(f"one_to_neighborhood works on 1-D or 2-D maps, not {src_shape}")
        self.kernel = self._kernel(src_shape)
        if self.spec.learn:
            self.W = self.kernel
        self._mode = "wrap" if self.p.wrap else "constant"
        return src_shape

    def forward(self, x):
        self.pre = x
        k = self.W if self.W is not None else self.kernel
        return correlate(x, k[None], mode=self._mode, cval=0.0)


@link_kind("random")
class Random(Link):
    """Sparse fixed random connectivity: ``out = x_flat @ W.T``, ``W = init * mask``.

    ``mask`` (n_target, n_source) is drawn once from the link's RNG: each connection with
    probability ``p``, or exactly ``n`` distinct sources per target neuron; then the weights
    are drawn as ``init`` says and zeroed outside the mask. :meth:`apply_delta` multiplies a
    change by ``mask`` (its ``columns``), so learning keeps the connectivity.
    """

    matrix = True

    class Params(LinkParams):
        p: float | None = Field(None, ge=0.0, le=1.0, description="probability of each connection")
        n: int | None = Field(None, ge=1, le=MAX_COUNT, description="number of sources per target neuron")

        @model_validator(mode="after")
        def _p_or_n(self):
            if (self.p is None) == (self.n is None):
                raise ValueError("a random link needs exactly one of 'p' and 'n'")
            return self

    def build(self, src_shape, port_shape):
        port_shape = self.need_port_shape(port_shape, "random")
        self._shape = port_shape
        shape = (int(np.prod(port_shape)), int(np.prod(src_shape)))
        if self.p.n is not None:
            if self.p.n > shape[1]:
                raise ShapeError(f"n = {self.p.n} sources per neuron, but the source has only {shape[1]}")
            chosen = np.argsort(self.rng.random(shape), axis=1)[:, :self.p.n]
            self.mask = np.zeros(shape, dtype=bool)
            np.put_along_axis(self.mask, chosen, True, axis=1)
        else:
            self.mask = self.rng.random(shape) < self.p.p
        self.W = self.init_weights(shape) * self.mask
        return port_shape

    def forward(self, x):
        self.pre = x
        b = x.shape[0]
        return (x.reshape(b, -1) @ self.W.T).reshape(b, *self._shape)

    def _masked(self, dW, columns=None):
        return dW * take_columns(self.mask, columns)


@link_kind("modulation")
class Modulation(Link):
    """One number per sample from the whole source: ``gain`` times its ``max``, ``mean``, ``sum``,
    or the ``value`` of neuron ``index`` (flat index). Delivers shape ``(1,)``; no weights.

    ``gain`` plays the part of the norm of a Promethe link (``norme``): ``out = gain * max(x)``
    for ``reduce: max``; a negative gain inverts the modulation.
    """

    class Params(LinkParams):
        reduce: Literal["max", "mean", "sum", "value"] = Field("max", description="how the source becomes one number")
        index: int = Field(0, ge=0, le=MAX_COUNT, description="value: which source neuron (flat index)")
        gain: float = Field(1.0, description="multiplies the number (Promethe's link norm)")

    def build(self, src_shape, port_shape):
        if port_shape is not None and tuple(port_shape) != (1,):
            raise ShapeError(f"a modulation link delivers (1,), the port takes {tuple(port_shape)}")
        if self.spec.learn:
            raise ShapeError("a modulation link has no weights to learn")
        n = int(np.prod(src_shape))
        if self.p.reduce == "value" and self.p.index >= n:
            raise ShapeError(f"index {self.p.index} is outside the source ({n} neurons)")
        self._reduce = self.p.reduce
        self._i = self.p.index
        return (1,)

    def forward(self, x):
        self.pre = x
        flat = x.reshape(x.shape[0], -1)
        r = self._reduce
        if r == "value":
            out = flat[:, self._i:self._i + 1].copy()
        elif r == "max":
            out = flat.max(axis=1, keepdims=True)
        elif r == "mean":
            out = flat.mean(axis=1, keepdims=True)
        else:
            out = flat.sum(axis=1, keepdims=True)
        return out if self.p.gain == 1.0 else out * self.p.gain
