"""Learning groups: lms (Widrow-Hoff) and hebb (Hebbian with decay, or Oja's rule).

Both output their input, ``s = sum of the input links`` (a learnable one_to_all link already
delivers ``W x``), and change the weights ``W`` (n_target, n_source) of their learnable
matrix input links (``Link.matrix``: one_to_all, random) in learn(), from the presynaptic
activity ``pre`` each link last read (batch 1), through ``Link.apply_delta`` (which keeps a
random link's sparsity). When few of ``pre`` are non-zero (a one-hot place), only their columns
are computed and changed (``neurosim.links.base.support``): the same weights, less work.
"""
from __future__ import annotations

from typing import Literal

import numpy as np

from neurosim.errors import NetworkError
from neurosim.group import Group, GroupParams, Port
from neurosim.links.base import support, take_columns
from neurosim.params import MAX_COUNT, MAX_SPAN, Field
from neurosim.registry import group_type


def _outer(post: np.ndarray, pre: np.ndarray, cols) -> np.ndarray:
    """``post pre^T`` (n_post, n_pre), or only its columns ``cols`` (n_post, len(cols)).

    A winner's one column of 1 is ``post`` itself (``post x 1`` is exact), copied without the
    multiplication (:func:`support` gives a slice only for a finite ``post``)."""
    if isinstance(cols, slice) and pre[cols.start] == 1.0:
        return post[:, None].copy()
    return post[:, None] * take_columns(pre, cols)


class _Learner(Group):
    """Shared parts: output = input, and the check that there are weights to learn."""

    outputs = ("out",)
    shape_params = ("size",)
    inert_params = {}

    def port_shape(self, port):
        return (1,) if port == "modulation" else (self.p.size,)

    def output_shapes(self, inputs):
        return {"out": (self.p.size,)}

    def reset(self, batch):
        super().reset(batch)
        self._learned = [link for link in self.links["input"] if link.learnable]
        what = f"group {self.name!r} ({self.type_name})"
        if not self._learned:
            raise NetworkError(f"{what} learns the weights of its input links, but none is learnable: "
                               "give a one_to_all (or random) input link 'learn: true'")
        for link in self._learned:
            if not link.matrix:
                raise NetworkError(f"{what} cannot learn the {link.type_name} link {link.name}: "
                                   "it learns only links whose weights are a matrix (one_to_all, random)")

    def update(self, x):
        self.out["out"] = x["input"]

    def _rate(self, x) -> float:
        m = x.get("modulation")
        return self.p.rate if m is None else self.p.rate * float(m[0, 0])


@group_type("lms")
class LMS(_Learner):
    """Widrow-Hoff least mean squares (Widrow & Hoff 1960).

    ``s = W x`` (the input); learn(): ``dW_ij = rate * m * (d_i - s_i) * x_j`` for each learnable
    input link, with d the ``desired`` signal, x the link's presynaptic activity and m the
    optional ``modulation`` (1 when unconnected).
    """

    class Params(GroupParams):
        size: int = Field(..., ge=1, le=MAX_COUNT, description="number of neurons")
        rate: float = Field(0.1, ge=0.0, le=MAX_SPAN, description="learning rate")

    ports = {
        "input": Port("input", multiple=True, doc="s = W x, through learnable one_to_all links"),
        "desired": Port("desired", at="learn", doc="the target d, shape (size,)"),
        "modulation": Port("modulation", required=False, at="learn", doc="multiplies the rate, shape (1,)"),
    }

    def learn(self, x):
        err = (x["desired"] - self.out["out"])[0]          # batch 1: the one sample
        r = self._rate(x)
        for link in self._learned:
            pre = link.pre.reshape(-1)
            cols = support(pre, err)                    # a one-hot x changes one column
            dW = _outer(err, pre, cols)                  # the outer product (d - s) x^T, then the rate
            dW *= r
            link.apply_delta(dW, cols)


@group_type("hebb")
class Hebb(_Learner):
    """Hebbian learning with weight decay, or Oja's rule (Oja 1982).

    ``y = W x`` (the input); learn(), for each learnable input link, with x its presynaptic
    activity and m the optional ``modulation`` (1 when unconnected):
    ``hebb``: ``dW_ij = rate * m * y_i * x_j - decay * W_ij``;
    ``oja``: ``dW_ij = rate * m * y_i * (x_j - y_i * W_ij) - decay * W_ij`` (each target
    neuron's weight vector tends to unit norm along the first principal component).
    """

    class Params(GroupParams):
        size: int = Field(..., ge=1, le=MAX_COUNT, description="number of neurons")
        rate: float = Field(0.01, ge=0.0, le=MAX_SPAN, description="learning rate")
        decay: float = Field(0.0, ge=0.0, le=MAX_SPAN, description="weight decay per learning step")
        rule: Literal["hebb", "oja"] = Field("hebb", description="hebb (with decay) or oja")

    ports = {
        "input": Port("input", multiple=True, doc="y = W x, through learnable one_to_all links"),
        "modulation": Port("modulation", required=False, at="learn", doc="multiplies the rate, shape (1,)"),
    }

    def learn(self, x):
        y = self.out["out"][0]
        r = self._rate(x)
        decay = self.p.decay
        for link in self._learned:
            pre = link.pre.reshape(-1)
            cols = None
            if self.p.rule == "hebb":
                cols = None if decay else support(pre, y)      # the decay changes every weight
                dW = r * _outer(y, pre, cols)
            else:
                dW = r * y[:, None] * (pre[None, :] - y[:, None] * link.W)
            if decay:
                dW -= decay * link.W
            link.apply_delta(dW, cols)
