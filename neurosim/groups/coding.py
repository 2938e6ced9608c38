"""Population coding: population_code (a value on ``size`` tuned neurons) and decode (its inverse)."""
from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import model_validator

from neurosim.group import NO_LEARNING, Group, GroupParams, Port
from neurosim.wrap import wrap180, wrap360
from neurosim.params import MAX_COUNT, MAX_SPAN, Field
from neurosim.registry import group_type


class CodeParams(GroupParams):
    """The parameters a code and its decoder share."""

    size: int = Field(..., ge=2, le=MAX_COUNT, description="number of neurons")
    sigma: float = Field(..., gt=0.0, le=MAX_SPAN,
                         description="tuning width (gaussian) or half-width (triangular), in value units")
    tuning: Literal["gaussian", "triangular"] = Field("gaussian", description="tuning curve")
    circular: bool = Field(False, description="an angle in degrees over [0, 360): neuron k prefers k * 360 / size")
    range: tuple[float, float] = Field((0.0, 1.0), description="not circular: [lo, hi], preferred values evenly "
                                                                "spaced from lo (first neuron) to hi (last)")

    @model_validator(mode="after")
    def _range_order(self):
        if self.range[1] <= self.range[0]:
            raise ValueError(f"range must be [lo, hi] with lo < hi (got {list(self.range)})")
        return self


def preferred(p: CodeParams) -> np.ndarray:
    """The preferred value of each neuron."""
    if p.circular:
        return np.arange(p.size) * 360.0 / p.size
    return np.linspace(p.range[0], p.range[1], p.size)


@group_type("population_code")
class PopulationCode(Group):
    """A scalar (or an angle) coded on ``size`` neurons with tuning curves.

    ``out_k = g(d_k)`` with ``d_k = v - v_k`` the distance to neuron k's preferred value ``v_k``
    (for an angle, the signed circular difference in [-180, 180) degrees, :func:`neurosim.wrap.wrap180`), and
    ``g(d) = exp(-d^2 / (2 sigma^2))`` (gaussian) or ``max(0, 1 - |d| / sigma)`` (triangular).
    Neuron k prefers ``v_k = k * 360 / size`` (circular) or ``lo + k (hi - lo) / (size - 1)``.
    """

    Params = CodeParams
    ports = {"input": Port("input", multiple=True, doc="the value, shape (1,) (several links are summed: "
                                                   "a reading plus its noise)")}
    outputs = ("out",)
    shape_params = ("size",)

    def port_shape(self, port):
        return (1,)

    def output_shapes(self, inputs):
        return {"out": (self.p.size,)}

    def reset(self, batch):
        super().reset(batch)
        self.params_changed(frozenset(), 0)

    def params_changed(self, keys, tick):
        self._pref = preferred(self.p)

    def update(self, x):
        d = x["input"] - self._pref                   # (B, 1) - (size,) -> (B, size)
        if self.p.circular:
            d = wrap180(d)                            # into [-180, 180)
        if self.p.tuning == "gaussian":
            self.out["out"] = np.exp(-d * d / (2.0 * self.p.sigma ** 2))
        else:
            self.out["out"] = np.maximum(0.0, 1.0 - np.abs(d) / self.p.sigma)


@group_type("decode")
class Decode(Group):
    """The value a population code stands for (the inverse of ``population_code``).

    ``population_vector``: for a circular code, the angle of ``sum_k a_k (cos v_k, sin v_k)``
    in [0, 360) degrees (0 when the vector is null); otherwise the weighted mean
    ``sum_k a_k v_k / sum_k a_k`` (the middle of the range when ``sum_k a_k = 0``; near the ends
    of the range the truncated code biases it towards the middle). ``argmax``: the preferred
    value of the most active neuron (the lowest index on ties). ``sigma`` and ``tuning`` are
    accepted so that a decoder can be written with the same parameters as its code.
    """

    class Params(CodeParams):
        sigma: float = Field(1.0, gt=0.0, le=MAX_SPAN, description="unused (the code's width)")
        method: Literal["population_vector", "argmax"] = Field("population_vector", description="decoding")

    ports = {"input": Port("input", multiple=True, doc="the population code, shape (size,)")}
    outputs = ("out",)
    shape_params = ("size",)
    inert_params = {"learning": NO_LEARNING, "sigma": "accepted to match the code, not used to decode",
                    "tuning": "accepted to match the code, not used to decode"}

    def port_shape(self, port):
        return (self.p.size,)

    def output_shapes(self, inputs):
        return {"out": (1,)}

    def reset(self, batch):
        super().reset(batch)
        self.params_changed(frozenset(), 0)

    def params_changed(self, keys, tick):
        v = preferred(self.p)
        self._pref = v
        if self.p.circular:
            self._cs = np.stack([np.cos(np.radians(v)), np.sin(np.radians(v))], axis=1)  # (size, 2)

    def update(self, x):
        a = x["input"]
        if self.p.method == "argmax":
            self.out["out"] = self._pref[a.argmax(axis=1)][:, None]
        elif self.p.circular:
            c, s = (a @ self._cs).T
            self.out["out"] = wrap360(np.degrees(np.arctan2(s, c)))[:, None]
        else:
            total = a.sum(axis=1, keepdims=True)
            mid = 0.5 * (self.p.range[0] + self.p.range[1])
            safe = np.where(total == 0.0, 1.0, total)
            self.out["out"] = np.where(total == 0.0, mid, (a @ self._pref)[:, None] / safe)
