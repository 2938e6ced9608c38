"""Dynamic neural fields: neural_field (Amari dynamics on a ring)."""
from __future__ import annotations

import numpy as np
from scipy.special import expit

from neurosim.group import Group, GroupParams, Port
from neurosim.params import MAX_COUNT, MAX_SPAN, Field
from neurosim.registry import group_type


def ring_kernel(p) -> np.ndarray:
    """The lateral kernel ``w(d)`` for ring distances ``d = 0 .. size-1`` (in neurons, circular)."""
    i = np.arange(p.size)
    d = np.minimum(i, p.size - i).astype(float)
    return (p.w_exc * np.exp(-d ** 2 / (2 * p.sigma_exc ** 2))
            - p.w_inh * np.exp(-d ** 2 / (2 * p.sigma_inh ** 2)) - p.w_global)


@group_type("neural_field")
class NeuralField(Group):
    """An Amari neural field on a ring of ``size`` neurons (Amari 1977, eq. 1), Euler-stepped.

    ``tau du/dt = -u + h + s + sum_j w(i - j) f(u_j)``, so each update
    ``u <- u + (dt / tau) (-u + h + s + (w * f(u)))`` where s is the input, ``*`` the circular
    convolution (by FFT), ``f(u) = 1 / (1 + exp(-beta u))`` and the lateral kernel, with d the
    ring distance in neurons, is the difference of Gaussians with global inhibition
    ``w(d) = w_exc exp(-d^2 / (2 sigma_exc^2)) - w_inh exp(-d^2 / (2 sigma_inh^2)) - w_global``.
    u starts at the resting level h. Outputs ``f`` (the default) and ``u``.

    ``noise`` q adds ``q sqrt(dt / tau) xi`` to each update, xi standard normal drawn from the
    group's RNG (Euler-Maruyama of ``tau du = (...) dt + q sqrt(tau) dW``): without lateral
    interaction and input, u then fluctuates about h with standard deviation
    ``q / sqrt(2 - dt / tau)``, close to ``q / sqrt(2)`` whatever dt.
    """

    class Params(GroupParams):
        size: int = Field(..., ge=1, le=MAX_COUNT, description="number of neurons on the ring")
        tau: float = Field(10.0, gt=0.0, le=MAX_SPAN, description="time constant (same unit as dt)")
        dt: float = Field(1.0, gt=0.0, le=MAX_SPAN, description="Euler step; dt / tau above 1 overshoots")
        h: float = Field(-2.0, description="resting level")
        beta: float = Field(4.0, gt=0.0, le=MAX_SPAN, description="slope of the sigmoid f")
        w_exc: float = Field(1.0, ge=0.0, le=MAX_SPAN, description="lateral excitation strength")
        sigma_exc: float = Field(2.0, gt=0.0, le=MAX_SPAN, description="lateral excitation width (neurons)")
        w_inh: float = Field(0.0, ge=0.0, le=MAX_SPAN, description="lateral inhibition strength")
        sigma_inh: float = Field(6.0, gt=0.0, le=MAX_SPAN, description="lateral inhibition width (neurons)")
        w_global: float = Field(0.0, ge=0.0, le=MAX_SPAN,
                                description="global inhibition (subtracted for every active neuron)")
        noise: float = Field(0.0, ge=0.0, le=MAX_SPAN, description="q: strength of the Gaussian noise on u (0: none)")

    ports = {"input": Port("input", required=False, multiple=True, doc="stimulus s, shape (size,)")}
    outputs = ("f", "u")
    shape_params = ("size",)

    def port_shape(self, port):
        return (self.p.size,)

    def output_shapes(self, inputs):
        return {"f": (self.p.size,), "u": (self.p.size,)}

    def reset(self, batch):
        super().reset(batch)
        p = self.p
        self.params_changed(frozenset(), 0)
        self.u = np.full((batch, p.size), p.h)
        self.out["u"] = self.u
        self.out["f"] = expit(p.beta * self.u)

    def params_changed(self, keys, tick):
        self._w_hat = np.fft.rfft(ring_kernel(self.p))
        self._k = self.p.dt / self.p.tau

    def update(self, x):
        p = self.p
        lateral = np.fft.irfft(np.fft.rfft(self.out["f"], axis=1) * self._w_hat, n=p.size, axis=1)
        drive = p.h + lateral
        s = x.get("input")
        if s is not None:
            drive = drive + s
        self.u = self.u + self._k * (drive - self.u)
        if p.noise > 0:
            self.u = self.u + p.noise * np.sqrt(self._k) * self.rng.standard_normal(self.u.shape)
        self.out["u"] = self.u
        self.out["f"] = expit(p.beta * self.u)
