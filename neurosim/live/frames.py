"""The frames the page draws, made in the run's thread between two ticks, at most at a rate per view.

A frame is binary: a little-endian ``uint32`` header length, a JSON header (``view``, ``tick``,
``parts``: ``[name, dtype, shape]`` each), padded to 4 bytes, then each part's bytes (``f32`` or
``u8``, each padded to 4 bytes). Views: ``world`` (poses, trajectory, place centres),
``panorama`` (image as grey bytes, points of interest), ``group:<group>.<output>`` (batch 0 of an
output), ``activity`` (one figure per group, for the network drawing). ``status`` is a JSON text
frame. Only views some page shows are made; the server keeps only the latest of each.
"""
from __future__ import annotations

import json
import math
import struct
import sys
import time

import numpy as np

# frames per second: enough to watch, little enough for a browser on a shared 2-core machine. The
# rates divide each other and every view is due on the same wall-clock grid (multiples of its
# period), so the frames of one moment leave together and the page paints them at once: at most
# 8 paints a second, not one per frame.
RATES = {"world": 8.0, "panorama": 4.0, "activity": 4.0, "status": 4.0, "group": 4.0}
MAX_TRAJECTORY = 4000      # points of the trajectory sent (decimated evenly beyond)


def pack(header: dict, parts: list[tuple[str, np.ndarray]]) -> bytes:
    """A binary frame: header + the parts (float arrays as ``f32``, uint8 arrays as ``u8``)."""
    blobs, desc = [], []
    for name, arr in parts:
        arr = np.ascontiguousarray(arr, dtype=np.uint8 if arr.dtype == np.uint8 else np.float32)
        b = arr.tobytes()
        blobs.append(b + b"\0" * (-len(b) % 4))
        desc.append([name, "u8" if arr.dtype == np.uint8 else "f32", list(arr.shape)])
    head = json.dumps({**header, "parts": desc}).encode()
    head += b" " * (-(len(head) + 4) % 4)
    return struct.pack("<I", len(head)) + head + b"".join(blobs)


def unpack(frame: bytes) -> tuple[dict, dict[str, np.ndarray]]:
    """The inverse of :func:`pack` (for tests and tools)."""
    (n,) = struct.unpack_from("<I", frame)
    header = json.loads(frame[4:4 + n])
    off, parts = 4 + n, {}
    for name, dtype, shape in header["parts"]:
        dt = np.uint8 if dtype == "u8" else np.float32
        size = int(np.prod(shape)) * np.dtype(dt).itemsize
        parts[name] = np.frombuffer(frame, dt, int(np.prod(shape)), off).reshape(shape)
        off += size + (-size % 4)
    return header, parts


def panorama_refs(spec) -> tuple[str, str | None] | None:
    """The image output (and points on it) the panorama view shows: ``run.snapshot``, else a camera's."""
    snap = spec.run.snapshot
    if snap is not None:
        return snap.image, snap.points
    cams = [n for n, g in spec.groups.items() if g.cls.type_name == "panorama_camera"]
    pois = [n for n, g in spec.groups.items() if g.cls.type_name == "points_of_interest"]
    return (cams[0], pois[0] if pois else None) if cams else None


class Frames:
    """Makes the due frames of the views some page shows (``views``) and hands them to ``publish``."""

    def __init__(self, run):
        self.run = run
        self.engine = run.engine
        self.views: frozenset = frozenset()      # set by the server: the union of what the pages show
        self.publish = None                      # publish(view, payload), set by the server
        self._due: dict[str, float] = {}
        self._failed: set[str] = set()
        self._traj = np.zeros((1024, 2), np.float32)
        self._n = 0
        self._seen = [0, 0]                      # (log index, poses consumed in it)
        self._sums = np.zeros((0, 3))            # per place: sum x, sum y, count
        self._hits = 0
        self.panorama = panorama_refs(run.spec)
        self.order = list(run.spec.groups)

    def emit(self, status) -> None:
        """Make and publish every subscribed view whose period has passed."""
        views, publish = self.views, self.publish
        if not views or publish is None:
            return
        now = time.perf_counter()
        for view in views:
            if now < self._due.get(view, 0.0):
                continue
            rate = RATES.get(view.partition(":")[0], 4.0)
            self._due[view] = (math.floor(now * rate) + 1.0) / rate          # the next multiple of its period
            try:
                payload = status() if view == "status" else self.make(view)
            except Exception as exc:  # noqa: BLE001 - a view the page asked for must never stop the run
                if view not in self._failed:
                    self._failed.add(view)
                    print(f"warning: live view {view!r} cannot be shown: {exc!r}", file=sys.stderr)
                continue
            if payload is not None:
                publish(view, payload)

    def make(self, view: str):
        """One frame of ``view`` (bytes), or None when there is nothing to show."""
        head = {"view": view, "tick": int(self.engine.t)}
        if view == "world":
            return pack(head, self._world())
        if view == "panorama":
            if self.panorama is None:
                return None
            image, points = self.panorama
            img = np.asarray(self.engine.output(image))[0]
            parts = []
            if points:
                pts = np.asarray(self.engine.output(points))[0].reshape(-1, 2)
                parts.append(("points", pts[(pts >= 0).all(axis=1)]))
            parts.append(("image", (np.clip(img, 0.0, 1.0) * 255).astype(np.uint8)))
            return pack(head, parts)
        if view == "activity":
            act = [float(np.mean(np.abs(self.engine.groups[n].out[self.engine.groups[n].outputs[0]][0])))
                   if self.engine.groups[n].out else 0.0 for n in self.order]
            return pack(head, [("activity", np.nan_to_num(np.asarray(act)))])
        if view.startswith("group:"):
            return pack(head, [("value", np.nan_to_num(np.asarray(self.engine.output(view[6:]))[0]))])
        return None

    def _world(self) -> list:
        """Robot poses, the trajectory so far (of robot 0) and the place centres, from the run's logs."""
        run = self.run
        parts = []
        dev = run.device
        if dev is None:
            return parts
        try:
            parts.append(("pose", np.asarray(dev.pose(), float)))
        except NotImplementedError:
            return parts
        logs = run.logs
        while self._seen[0] < len(logs):
            poses = logs[self._seen[0]].poses
            new = poses[self._seen[1]:]
            if new:
                xy = np.asarray(new, np.float32).reshape(len(new), -1, 3)[:, 0, :2]   # robot 0
                while self._n + len(xy) > len(self._traj):
                    self._traj = np.concatenate([self._traj, np.zeros_like(self._traj)])
                self._traj[self._n:self._n + len(xy)] = xy
                self._n += len(xy)
                self._seen[1] += len(new)
            if self._seen[0] == len(logs) - 1:
                break
            self._seen = [self._seen[0] + 1, 0]
        n = self._n
        stride = max(1, int(np.ceil(n / MAX_TRAJECTORY)))
        traj = self._traj[:n][::stride]
        if n and (n - 1) % stride:
            traj = np.concatenate([traj, self._traj[n - 1:n]])
        parts.append(("trajectory", traj))
        hits = run.centre_hits
        if len(hits) > self._hits and len(hits) <= n:
            w = np.asarray(hits[self._hits:], int)
            xy = self._traj[self._hits:len(hits)]
            top = int(w.max()) + 1 if len(w) else 0
            if top > len(self._sums):
                self._sums = np.concatenate([self._sums, np.zeros((top - len(self._sums), 3))])
            ok = w >= 0
            np.add.at(self._sums, w[ok], np.column_stack([xy[ok], np.ones(ok.sum())]))
            self._hits = len(hits)
        seen = self._sums[:, 2] > 0
        parts.append(("centres", self._sums[seen, :2] / self._sums[seen, 2:]))
        return parts
