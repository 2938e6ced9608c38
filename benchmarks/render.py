"""The panorama of the main job's PyBullet device: the render as it was vs as it is, same process.

Run:  PYTHONPATH=. .venv/bin/python benchmarks/render.py [--panoramas 40] [--repeats 4]
      [--world robots/worlds/room_10x7.yaml] [--workers 1]

Three ways to make the same panoramas, at the same poses (spread along the world's route, one
robot), interleaved repeat by repeat so that all see the same load:

* ``before``: the render loop and the stitch as they were (kept here): six ``getCameraImage``,
  the views' RGB channels concatenated, grey, remapped, ``astype(float32) * (1/255)``;
* ``in process``: ``PyBulletRobot.render`` with ``render_workers: 0`` (the buffered stitch);
* ``workers``: ``PyBulletRobot.render`` with ``render_workers: N`` (the views shared with N
  worker processes).

Checks that the three give the same panoramas bit for bit, then prints per panorama the wall time
and the CPU time of all the processes involved (this one's ``time.process_time`` plus the workers'
user + system time from ``/proc``), and the ratios to ``before``, per repeat and their median;
then the stitch alone, as it was vs as it is, on the same six views.
"""
from __future__ import annotations

import neurosim  # noqa: F401  (first: one BLAS thread, see neurosim/__init__.py)

import argparse
import math
import os
import sys
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from neurosim.devices.pybullet_robot import PyBulletRobot  # noqa: E402
from neurosim.devices.pybullet_robot.render_pool import render_views  # noqa: E402


def stitch_before(cam, views) -> np.ndarray:
    """``Panorama.stitch`` as it was: concatenate the RGB channels, grey, remap, scale."""
    strip = np.concatenate([v[..., :3] for v in views], axis=1)
    grey = cv2.cvtColor(np.ascontiguousarray(strip, dtype=np.uint8), cv2.COLOR_RGB2GRAY)
    pano = cv2.remap(grey, cam.map_x, cam.map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return pano.astype(np.float32) * np.float32(1.0 / 255.0)


def render_before(dev) -> np.ndarray:
    """``PyBulletRobot.render`` before the buffered stitch and the render workers (one robot)."""
    pb, cid, cam = dev.pb, dev.cid, dev.camera
    far = dev.world.camera.far or 3.0 * max(dev.world.room.size)
    proj = pb.computeProjectionMatrixFOV(fov=cam.fov_v, aspect=cam.aspect, nearVal=dev.world.camera.near,
                                         farVal=far, physicsClientId=cid)
    out = np.empty((len(dev.robots), cam.height, cam.width), np.float32)
    for i, (x, y, h) in enumerate(dev._pose):
        eye = [x, y, dev.spec.camera_height]
        views = []
        for centre in cam.centres:
            a = math.radians(h + centre)
            view = pb.computeViewMatrix(eye, [x + math.cos(a), y + math.sin(a), eye[2]], [0, 0, 1],
                                        physicsClientId=cid)
            img = pb.getCameraImage(cam.view_w, cam.view_h, view, proj, renderer=pb.ER_TINY_RENDERER,
                                    flags=pb.ER_NO_SEGMENTATION_MASK, shadow=0,
                                    lightDirection=[0.4, 0.7, 1.0], physicsClientId=cid)
            views.append(np.reshape(np.asarray(img[2], np.uint8), (cam.view_h, cam.view_w, 4)))
        out[i] = stitch_before(cam, views)
    return out


def proc_cpu(pid: int) -> float:
    """User + system CPU seconds of a live process."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--world", default=str(ROOT / "robots" / "worlds" / "room_10x7.yaml"))
    ap.add_argument("--panoramas", type=int, default=40, help="panoramas per repeat and way")
    ap.add_argument("--repeats", type=int, default=4)
    ap.add_argument("--workers", type=int, default=1, help="render_workers of the third way")
    args = ap.parse_args(argv)

    world = Path(args.world).resolve()
    devs = {}
    for key, workers in (("before", 0), ("in process", 0), ("workers", args.workers)):
        dev = PyBulletRobot("robot", PyBulletRobot.Params(file=str(world), render_workers=workers), str(world.parent))
        dev.reset(0, 1)
        dev.render()                                    # first render: the workers start, buffers
        devs[key] = dev
    pts = devs["before"].route().points
    poses = []
    for i in range(args.panoramas):
        a, b = pts[i % len(pts)], pts[(i + 1) % len(pts)]
        x, y = a + ((0.37 * i) % 1.0) * (b - a)
        poses.append((x, y, (37.0 * i) % 360.0))

    wall = {k: [] for k in devs}
    cpu = {k: [] for k in devs}
    last = {}
    for _ in range(args.repeats):
        for key, dev in devs.items():
            kids = [p.pid for p in dev._pool.procs] if dev._pool is not None else []
            c0, k0, t0 = time.process_time(), sum(map(proc_cpu, kids)), time.perf_counter()
            panos = []
            for pose in poses:
                dev._pose = np.array([pose])
                panos.append(render_before(dev) if key == "before" else dev.render())
            t = time.perf_counter() - t0
            c = time.process_time() - c0 + sum(map(proc_cpu, kids)) - k0
            wall[key].append(1000.0 * t / len(poses))
            cpu[key].append(1000.0 * c / len(poses))
            last[key] = np.array(panos)
    # the stitch alone, on the six views of one pose: as it was vs as it is, interleaved
    dev = devs["in process"]
    cam = dev.camera
    far = dev.world.camera.far or 3.0 * max(dev.world.room.size)
    proj = dev.pb.computeProjectionMatrixFOV(fov=cam.fov_v, aspect=cam.aspect, nearVal=dev.world.camera.near,
                                             farVal=far, physicsClientId=dev.cid)
    x, y, h = poses[0]
    z = dev.spec.camera_height
    views = render_views(dev.pb, dev.cid, cam.view_w, cam.view_h, proj,
                         [dev.pb.computeViewMatrix([x, y, z], [x + math.cos(math.radians(h + c)),
                                                               y + math.sin(math.radians(h + c)), z], [0, 0, 1],
                                                   physicsClientId=dev.cid) for c in cam.centres])
    st = {"before": [], "now": []}
    out = np.empty((cam.height, cam.width), np.float32)
    for _ in range(args.repeats):
        for key, fn in (("before", lambda: stitch_before(cam, views)), ("now", lambda: cam.stitch(views, out=out))):
            c0 = time.process_time()
            for _ in range(200):
                fn()
            st[key].append(1000.0 * (time.process_time() - c0) / 200)
    stitch_same = np.array_equal(stitch_before(cam, views), cam.stitch(views))
    for dev in devs.values():
        dev.close()
    same = stitch_same and all(np.array_equal(last["before"], last[k]) for k in last)
    print(f"{world.name}: {args.panoramas} panoramas x {args.repeats} repeats, "
          f"{len(devs['before'].camera.centres)} views of {devs['before'].camera.view_w} x "
          f"{devs['before'].camera.view_h}; the same panoramas bit for bit: {same}")
    for key in devs:
        w, c = np.array(wall[key]), np.array(cpu[key])
        rw = w / np.array(wall["before"])
        rc = c / np.array(cpu["before"])
        print(f"  {key:<11} wall {np.round(w, 1)} ms/panorama (x{np.median(rw):.2f} of before, per repeat "
              f"{np.round(rw, 2)}); CPU of all processes {np.round(c, 1)} ms (x{np.median(rc):.2f})")
    print(f"  the stitch alone (CPU, 200 calls a repeat): before {np.round(st['before'], 2)} ms, now "
          f"{np.round(st['now'], 2)} ms (x{np.median(np.array(st['now']) / np.array(st['before'])):.2f})")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
