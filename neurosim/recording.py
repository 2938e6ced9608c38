"""Recording what a device gave the network, tick by tick (``neurosim run --record-sensors``).

:class:`RecordingDevice` stands in front of a device and keeps, for every tick, what the groups
read from it: the observation (``observe()``, the first call of the tick), the pose read before
the device advanced (what a simulated trainer saw) and the pose after it advanced (the motion).
:func:`save` writes them to ``sensors.npz`` in the run directory (no pickle):

* ``meta``: JSON ``{"devices": {name: {"type", "summary", "ticks"}}}``;
* ``<dev>/obs_ticks`` ``(N,)``: the ticks with an observation; for each observation key ``k``,
  ``<dev>/obs/<k>/index`` ``(N,)`` into ``<dev>/obs/<k>/frames`` (distinct consecutive frames
  only: a camera repeats its image between two frames), stored as ``frames_u8`` when every value
  is a uint8 grey level over 255 (exactly restored by :func:`neurosim.devices.ros2.messages.to_float`);
* ``<dev>/pose0`` (after the reset), ``<dev>/pre_ticks`` and ``<dev>/pre``, ``<dev>/post`` ``(T, B, 3)``.

:mod:`neurosim.devices.replay` plays such a file back.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from neurosim.devices.ros2.messages import to_float, to_uint8


class RecordingDevice:
    """A device with everything it gives the network recorded (any other attribute is the device's)."""

    def __init__(self, inner):
        self.inner = inner
        self._clear()

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def _clear(self) -> None:
        self.t = -1
        self.obs_ticks: list[int] = []
        self.obs: dict[str, list] = {}
        self.pre: dict[int, np.ndarray] = {}
        self.post: list = []
        self.pose0 = None
        self._advanced = False

    def _try_pose(self):
        try:
            return np.array(self.inner.pose(), dtype=float, copy=True)
        except NotImplementedError:
            return None

    def reset(self, seed, batch=1, poses=None):
        self.inner.reset(seed, batch, poses)
        self._clear()
        self.pose0 = self._try_pose()

    def invalidate(self):
        self.t += 1
        self._advanced = False
        self.inner.invalidate()

    def observe(self):
        obs = self.inner.observe()
        if self.t >= 0 and (not self.obs_ticks or self.obs_ticks[-1] != self.t):
            self.obs_ticks.append(self.t)
            for k, v in obs.items():
                frames = self.obs.setdefault(k, [])
                v = np.asarray(v)
                if frames and frames[-1][0].shape == v.shape and np.array_equal(frames[-1][0], v):
                    frames.append((frames[-1][0], frames[-1][1]))
                else:
                    frames.append((v.copy(), (frames[-1][1] + 1) if frames else 0))
        return obs

    def pose(self):
        p = self.inner.pose()
        if self.t >= 0 and not self._advanced and self.t not in self.pre:
            self.pre[self.t] = np.array(p, dtype=float, copy=True)
        return p

    def advance(self, dt):
        self.inner.advance(dt)
        self._advanced = True
        self.post.append(self._try_pose())

    def arrays(self, name: str) -> dict[str, np.ndarray]:
        out = {f"{name}/obs_ticks": np.asarray(self.obs_ticks, np.int64)}
        for k, frames in self.obs.items():
            index = np.asarray([i for _, i in frames], np.int64)
            distinct = [f for j, (f, i) in enumerate(frames) if j == 0 or i != frames[j - 1][1]]
            stack = np.stack(distinct)
            out[f"{name}/obs/{k}/index"] = index
            u8 = to_uint8(stack) if stack.dtype == np.float32 else None
            if u8 is not None and np.array_equal(to_float(u8), stack):
                out[f"{name}/obs/{k}/frames_u8"] = u8
            else:
                out[f"{name}/obs/{k}/frames"] = stack
        if self.pose0 is not None:
            out[f"{name}/pose0"] = self.pose0
            out[f"{name}/pre_ticks"] = np.asarray(sorted(self.pre), np.int64)
            out[f"{name}/pre"] = np.asarray([self.pre[t] for t in sorted(self.pre)]).reshape(-1, *self.pose0.shape)
            n = len(self.post)
            out[f"{name}/post"] = np.asarray(self.post[:n]).reshape(n, *self.pose0.shape)
        return out


def save(path, devices: dict) -> None:
    """Write the recordings of ``devices`` (name -> :class:`RecordingDevice`) to ``path``."""
    arrays, meta = {}, {"devices": {}}
    for name, dev in devices.items():
        if not isinstance(dev, RecordingDevice):
            continue
        ticks = len(dev.post)
        meta["devices"][name] = {"type": dev.inner.type_name, "summary": dev.inner.summary(), "ticks": ticks}
        arrays.update(dev.arrays(name))
    arrays["meta"] = np.array(json.dumps(meta))
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, **arrays)          # camera frames compress well
    os.replace(tmp, path)
