"""scripts/demo_field.yaml written by hand in numpy: the reference the engine is timed against.

The same arithmetic, group by group, in one loop: two sawtooth angles, their circular Gaussian
codes, the Amari field (FFT lateral term, Euler step, sigmoid), two population-vector decoders,
and LMS (forward W x, then dW = rate (d - s) x). Its constants are read from the built engine
so the two compute the same thing; `check` compares them after a run.
"""
from __future__ import annotations

import numpy as np
from scipy.special import expit


class HandWritten:
    def __init__(self, engine):
        g = engine.groups
        self.period = g["angle"].p.period
        self.amp = g["angle"].p.amplitude
        self.off_ahead = g["angle_ahead"].p.offset
        self.pref = np.arange(36) * 10.0
        self.sigma = g["code"].p.sigma
        f = g["field"]
        self.w_hat, self.k, self.h, self.beta = f._w_hat, f._k, f.p.h, f.p.beta
        self.gain = next(link for link in engine.links if link.name.startswith("code.out->field")).p.weight
        self.cs = np.stack([np.cos(np.radians(self.pref)), np.sin(np.radians(self.pref))], axis=1)
        self.rate = g["assoc"].p.rate
        self.reset()

    def reset(self):
        self.t = 0
        self.u = np.zeros((1, 36))
        self.f = np.zeros((1, 36))
        self.W = np.zeros((36, 36))

    def code(self, angle):
        d = angle - self.pref
        d = 180.0 - np.mod(180.0 - d, 360.0)
        return np.exp(-d * d / (2.0 * self.sigma ** 2))

    def decode(self, a):
        c, s = (a @ self.cs).T
        return np.degrees(np.arctan2(s, c)) % 360.0

    def run(self, n):
        for _ in range(n):
            phi = (self.t % self.period) / self.period
            angle = np.array([[self.amp * phi]])
            ahead = np.array([[self.amp * phi + self.off_ahead]])
            self.t += 1
            code, code_ahead = self.code(angle), self.code(ahead)
            lateral = np.fft.irfft(np.fft.rfft(self.f, axis=1) * self.w_hat, n=36, axis=1)
            self.u = self.u + self.k * (self.h + lateral + self.gain * code - self.u)
            self.f = expit(self.beta * self.u)
            self.field_angle = self.decode(self.f)
            s = code @ self.W.T
            self.assoc_angle = self.decode(s)
            self.W += self.rate * np.outer(code_ahead[0] - s[0], code[0])
