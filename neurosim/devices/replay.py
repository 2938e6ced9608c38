"""``replay``: a recorded run's sensor streams played back tick by tick (open loop).

It reads the ``sensors.npz`` that ``neurosim run --record-sensors`` wrote
(:mod:`neurosim.recording`) and gives, at tick ``t``, the observation the recorded device gave at
``t`` (or the latest one before, if the network reads at a tick where the recorded one did not),
the pose it gave before advancing (the trainer's view) and after (the motion), its route and its
summary. Commands are ignored: the motion is the recorded one. So an unchanged network gives the
recorded outputs bit for bit, and a changed one shows what it would have computed and learned on
the same session; its run directory holds its outputs beside the recording's.
"""
from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Optional

import numpy as np

from neurosim.device import Device, Sensor
from neurosim.devices.ros2.messages import to_float
from neurosim.errors import Loc, NetworkError
from neurosim.fileio import regular_file
from neurosim.limits import check_bytes
from neurosim.params import Field, Params
from neurosim.registry import device_type
from neurosim.route import LapCounter, Route


@device_type("replay")
class Replay(Device):
    """Plays back one device of a recorded run (see the module docstring). Batch 1 only."""

    class Params(Params):
        run: str = Field(..., description="the recorded run directory (or its sensors.npz), relative to the "
                                          "network file, else to the working directory")
        device: Optional[str] = Field(None, description="which recorded device (default: the only one)")

    def __init__(self, name: str, params, base_dir: str = "."):
        super().__init__(name, params, base_dir)
        path = Path(params.run)
        if not path.is_absolute():               # relative to the network file, else to the working directory
            path = next((p for p in (Path(base_dir) / path, path.resolve()) if p.exists()), Path(base_dir) / path)
        if path.is_dir():
            path = path / "sensors.npz"
        where = Loc(str(path))
        if not path.exists():
            raise NetworkError(f"no recording at {path} (record one with neurosim run --record-sensors)",
                               where, key="run")
        try:
            regular_file(path)                 # a FIFO would block np.load
            with np.load(path, allow_pickle=False) as f:
                check_bytes(sum(i.file_size for i in f.zip.infolist()), "reading this recording")
                data = {k: f[k] for k in f.files}
            meta = json.loads(str(data["meta"]))["devices"]
        except (OSError, ValueError, EOFError, KeyError, TypeError, AttributeError, MemoryError,
                zipfile.BadZipFile) as exc:
            # MemoryError: an array header that claims a shape its member does not hold (numpy allocates it first)
            raise NetworkError(f"cannot read the recording (not a sensors.npz, truncated or corrupt?): {exc}",
                               where, key="run") from None
        dev = params.device or (next(iter(meta)) if len(meta) == 1 else None)
        if dev not in meta:
            raise NetworkError(f"the recording holds devices {sorted(meta)}; say which with device:", where,
                               key="device")
        self.path, self.recorded = path, dev
        self.info = meta[dev]
        self.ticks = int(self.info["ticks"])
        pre = f"{dev}/"
        self.obs_ticks = data[pre + "obs_ticks"]
        self.obs = {}
        for key in data:
            if key.startswith(pre + "obs/") and key.endswith("/index"):
                k = key[len(pre + "obs/"):-len("/index")]
                u8 = data.get(f"{pre}obs/{k}/frames_u8")
                frames = to_float(u8) if u8 is not None else data[f"{pre}obs/{k}/frames"]
                self.obs[k] = (data[key], frames)
        self.pose0 = data.get(pre + "pose0")
        self.pre = dict(zip(data[pre + "pre_ticks"].tolist(), data[pre + "pre"])) if self.pose0 is not None else {}
        self.post = data.get(pre + "post")
        s = self.info["summary"]
        self._route = Route(s["route_points"], s.get("closed", True)) if s.get("route_points") else None
        self.t = -1

    def reset(self, seed: int, batch: int = 1, poses: np.ndarray | None = None) -> None:
        if batch != 1 or poses is not None:
            raise NetworkError("a replay plays one recorded robot: batch 1, from its recorded start", Loc(str(self.path)))
        super().reset(seed, batch, poses)
        self.t = -1
        self._advanced = False
        self._laps = (LapCounter(self._route, self.pose0[:, :2])
                      if self._route is not None and self.pose0 is not None else None)

    def invalidate(self) -> None:
        super().invalidate()
        self.t += 1
        self._advanced = False

    def sensors(self) -> dict[str, Sensor]:
        """The recorded device's sensors (as it declared them; from the frames in older recordings)."""
        declared = self.info.get("sensors")
        if declared is not None:
            return {k: Sensor(tuple(s["shape"]), s["every"]) for k, s in declared.items()}
        return {k: Sensor(tuple(frames.shape[2:])) for k, (_, frames) in self.obs.items()}

    def sense(self) -> dict[str, np.ndarray]:
        i = int(np.searchsorted(self.obs_ticks, self.t, side="right")) - 1
        if i < 0:
            raise NetworkError(f"the recording has no observation at or before tick {self.t}", Loc(str(self.path)))
        return {k: frames[index[i]].copy() for k, (index, frames) in self.obs.items()}

    def pose(self) -> np.ndarray:
        if self.pose0 is None:
            raise NotImplementedError
        t = min(self.t, self.ticks - 1)
        if t < 0:
            return self.pose0.copy()
        if self._advanced:
            return self.post[t].copy()
        if t in self.pre:
            return self.pre[t].copy()
        return (self.post[t - 1] if t > 0 else self.pose0).copy()

    def advance(self, dt: float) -> None:
        self._advanced = True
        if self._laps is not None and 0 <= self.t < self.ticks:
            self._laps.update(self.post[self.t][:, :2])

    def laps(self) -> np.ndarray:
        return self._laps.laps() if self._laps is not None else np.zeros(1)

    def route(self):
        return self._route

    def done(self) -> str | None:
        if self.t + 1 >= self.ticks:
            return f"the recording {self.path} ends after {self.ticks} ticks"
        return None

    def summary(self) -> dict:
        return dict(self.info["summary"])

    def metrics(self) -> dict:
        return {"replayed_from": str(self.path), "recorded_device": self.info["type"]}
