"""Generic operations on activities: product (gating), concat, select, and a noise source.

``product`` and ``concat`` take their inputs on named ports ``a``, ``b``, ``c`` ... (one link
each), so the order of the operands is the order of the port names, whatever the order of the
links in the file. The links into one port of any group are summed by the engine; a product of
several links therefore needs one port per factor.
"""
from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import model_validator

from neurosim.errors import ShapeError
from neurosim.group import Group, GroupParams, Port
from neurosim.groups.core import summed_shape
from neurosim.params import MAX_COUNT, MAX_SPAN, Field
from neurosim.registry import group_type

_NAMES = "abcdefgh"


def _operand_ports(required: int, what: str) -> dict[str, Port]:
    return {n: Port("input", required=i < required, doc=f"operand {i + 1} of the {what}")
            for i, n in enumerate(_NAMES)}


def _connected(inputs: dict) -> list[tuple[str, tuple | None]]:
    """``(port, shape)`` of the connected operand ports, in port-name order."""
    return [(n, None if inputs[n][0] is None else tuple(inputs[n][0])) for n in _NAMES if inputs.get(n)]


@group_type("product")
class Product(Group):
    """The elementwise product of its inputs, ``out = a * b * c ...`` (Promethe's ``f_multiply``).

    Operands come on ports ``a`` and ``b`` (required) and ``c`` .. ``h`` (optional), one link
    each. They have the same shape, except that an operand of shape ``(1,)`` is a scalar gate
    that multiplies every neuron (``out = g * x``). An input of zeros shuts the output.
    """

    ports = _operand_ports(2, "product")
    outputs = ("out",)

    def output_shapes(self, inputs):
        shapes = _connected(inputs)
        if any(s is None for _, s in shapes):
            return None
        full = {s for _, s in shapes if s != (1,)}
        if len(full) > 1:
            raise ShapeError("the operands of a product have the same shape (or (1,), a gate), got "
                             + ", ".join(f"{n} {s}" for n, s in shapes))
        return {"out": full.pop() if full else (1,)}

    def update(self, x):
        out = None
        for n in _NAMES:
            if n in x:
                out = x[n] if out is None else out * x[n]
        self.out["out"] = np.broadcast_to(out, (self.batch, *self.shapes["out"])).copy()


@group_type("concat")
class Concat(Group):
    """The inputs flattened and put end to end, in port order: ``out = [a, b, c, ...]``
    (Promethe's ``f_concatenation``).

    Ports ``a`` (required) and ``b`` .. ``h`` (optional), one link each; the order is the
    alphabetical order of the ports, not the order of the links in the file. Each operand is
    flattened (C order: row by row), so ``a`` (2, 3) and ``b`` (4,) give ``out`` (10,) with
    ``out[0:6] = a.ravel()`` and ``out[6:10] = b``. With ``axis: k`` the operands are not
    flattened but joined along their axis k, their other axes equal: ``a`` (5, 36) and ``b``
    (5, 9) with ``axis: 1`` give (5, 45), row i of ``out`` row i of ``a`` then row i of ``b``
    (each point's azimuth code then its elevation code).
    """

    class Params(GroupParams):
        axis: int | None = Field(None, ge=0, le=MAX_COUNT,
                                 description="join along this axis of the per-sample operands "
                                             "(default: flatten them)")

    ports = _operand_ports(1, "concatenation")
    outputs = ("out",)
    shape_params = ("axis",)             # the shape of the output

    def output_shapes(self, inputs):
        shapes = _connected(inputs)
        if any(s is None for _, s in shapes):
            return None
        k = self.p.axis
        if k is None:
            return {"out": (sum(int(np.prod(s)) for _, s in shapes),)}
        rest = {(len(s), s[:k] + s[k + 1:]) for _, s in shapes}
        if any(len(s) <= k for _, s in shapes) or len(rest) > 1:
            listed = ", ".join(f"{n} {s}" for n, s in shapes)
            raise ShapeError(f"concat along axis {k} needs operands of the same rank, equal but on axis {k}; "
                             f"got {listed}")
        first = shapes[0][1]
        return {"out": (*first[:k], sum(s[k] for _, s in shapes), *first[k + 1:])}

    def update(self, x):
        b, k = self.batch, self.p.axis
        if k is None:
            self.out["out"] = np.concatenate([x[n].reshape(b, -1) for n in _NAMES if n in x], axis=1)
        else:
            self.out["out"] = np.concatenate([x[n] for n in _NAMES if n in x], axis=k + 1)


@group_type("select")
class Select(Group):
    """Some rows (or indices) of its input (the role of Promethe's ``f_extract_neurons``).

    Along ``axis`` of the per-sample input (0: rows), ``index`` picks one position (an int: that
    axis disappears, so row 2 of an (L, A) map is an (A,) vector) or several (a list, kept in
    the given order: shape (len(list), A); one neuron of a vector is ``(1,)``, not a 0-d scalar,
    so ``index: 0`` of a (5,) vector feeds a one-neuron port); ``range: [start, stop]`` or ``[start, stop, step]``
    picks a Python slice. Negative indices count from the end. ``flatten: true`` flattens the
    input first, so that ``index`` and ``range`` are flat (C order) indices.
    """

    class Params(GroupParams):
        index: int | Annotated[list[int], Field(min_length=1)] | None = Field(
            None, description="one position (the axis is dropped) or a non-empty list")
        range: list[int] | None = Field(None, min_length=2, max_length=3,
                                        description="[start, stop] or [start, stop, step] (a slice)")
        axis: int = Field(0, ge=0, le=MAX_COUNT, description="the axis to select along (0: rows)")
        flatten: bool = Field(False, description="flatten the input first (flat indices)")

        @model_validator(mode="after")
        def _one_selection(self):
            if (self.index is None) == (self.range is None):
                raise ValueError("select needs exactly one of 'index' and 'range'")
            if self.range is not None and len(self.range) == 3 and self.range[2] == 0:
                raise ValueError("the step of a range cannot be 0")
            return self

    ports = {"input": Port("input", multiple=True, doc="the activity to select from (any shape)")}
    outputs = ("out",)
    shape_params = ("flatten",)          # the rank of the output

    def _key(self):
        """What to take along ``axis``: a slice, an int or an index array (read from the parameters
        each time, so a change between ticks takes effect on the next)."""
        p = self.p
        if p.range is not None:
            return slice(*p.range)
        return p.index if isinstance(p.index, int) else np.array(p.index, dtype=int)

    def output_shapes(self, inputs):
        shape = summed_shape(inputs["input"])
        if shape is None:
            return None
        p = self.p
        shape = (int(np.prod(shape)),) if p.flatten else tuple(shape)
        if p.axis >= len(shape):
            raise ShapeError(f"axis {p.axis} of an input of shape {shape}")
        n = shape[p.axis]
        if p.range is not None:
            m = len(range(*self._key().indices(n)))
            if m == 0:
                raise ShapeError(f"range {p.range} selects nothing out of {n}")
            return {"out": shape[:p.axis] + (m,) + shape[p.axis + 1:]}
        idx = [p.index] if isinstance(p.index, int) else p.index
        bad = [i for i in idx if not -n <= i < n]
        if bad:
            raise ShapeError(f"index {bad[0]} is outside axis {p.axis} of size {n} (input {shape})")
        kept = () if isinstance(p.index, int) else (len(idx),)
        # one neuron of a vector is (1,), like every other one-neuron output (not a 0-d scalar)
        return {"out": shape[:p.axis] + kept + shape[p.axis + 1:] or (1,)}

    def update(self, x):
        u = x["input"]
        if self.p.flatten:
            u = u.reshape(len(u), -1)
        where = (slice(None),) * (self.p.axis + 1) + (self._key(),)
        self.out["out"] = np.array(u[where], dtype=float).reshape(len(u), *self.shapes["out"])


@group_type("noise")
class Noise(Group):
    """A noise source: ``size`` independent draws each run, Gaussian ``N(mean, std^2)`` or uniform
    on ``[low, high)``.

    The draws come from the group's own RNG (seeded from the network seed and the group's name),
    so the same seed gives the same noise, bit for bit, and a reset run repeats it. Each run
    draws one ``(B, size)`` array.
    """

    class Params(GroupParams):
        dist: Literal["gaussian", "uniform"] = Field("gaussian", description="distribution of each draw")
        size: int = Field(1, ge=1, le=MAX_COUNT, description="number of neurons")
        mean: float = Field(0.0, description="gaussian: mean")
        std: float = Field(1.0, ge=0.0, le=MAX_SPAN, description="gaussian: standard deviation")
        low: float = Field(0.0, description="uniform: lower bound")
        high: float = Field(1.0, description="uniform: upper bound (excluded)")

        @model_validator(mode="after")
        def _bounds(self):
            if self.dist == "uniform" and self.high < self.low:
                raise ValueError(f"high ({self.high}) is below low ({self.low})")
            return self

    outputs = ("out",)
    shape_params = ("size",)

    def output_shapes(self, inputs):
        return {"out": (self.p.size,)}

    def update(self, x):
        p, shape = self.p, (self.batch, self.p.size)
        if p.dist == "gaussian":
            self.out["out"] = self.rng.normal(p.mean, p.std, shape)
        elif math.isfinite(p.high - p.low):
            self.out["out"] = self.rng.uniform(p.low, p.high, shape)
        else:   # a span beyond the largest float, which numpy refuses: the same draws, without the overflow
            u = self.rng.random(shape)
            self.out["out"] = p.low * (1.0 - u) + p.high * u
