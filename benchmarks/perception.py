"""Where the time of a perac_nav tick goes: rendering, the vision groups, and the rest.

Run:  .venv/bin/python benchmarks/perception.py [--ticks 300] [--file scripts/perac_nav.yaml]
      [--world robots/worlds/room_small.yaml] [--set key=value ...]

One run of the network (learning on, the teacher of the file guiding, as in its first phase).
The methods are wrapped with timers here, in the benchmark (the engine has no timing code):

* rendering: the device's ``sense()`` (its ``render()`` of the panorama, once every
  ``camera.every`` ticks, plus the copy it hands out), and ``render()`` alone;
* vision: ``update`` of the groups of the Fig. 1 front-end (panorama_camera, points_of_interest,
  log_polar_views, landmarks, azimuth_code, merge), per group;
* the rest: everything else in ``Engine.step`` (the PerAc groups, learning, the device's
  ``advance()`` = the physics, reported on its own, and the engine's bookkeeping).

Prints the mean time per tick of each part, their shares, the perception rate (renders per
simulated and per wall second) and the ratio rendering / vision.
"""
from __future__ import annotations

import neurosim  # noqa: F401  (first: one BLAS thread, see neurosim/__init__.py)

import argparse
import json
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from neurosim.engine import Engine  # noqa: E402
from neurosim.network import load_network  # noqa: E402

VISION = ("panorama_camera", "points_of_interest", "log_polar_views", "landmarks", "azimuth_code", "merge")


def timed(fn, key, acc, calls):
    def wrapper(*a, **k):
        t0 = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            acc[key] += time.perf_counter() - t0
            calls[key] += 1
    return wrapper


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--file", default=str(ROOT / "scripts" / "perac_nav.yaml"))
    ap.add_argument("--ticks", type=int, default=300)
    ap.add_argument("--warmup", type=int, default=10, help="ticks run before timing (first renders, allocation)")
    ap.add_argument("--world", help="another world file for the network's device")
    ap.add_argument("--set", dest="sets", action="append", default=[], help="key=value, as neurosim run --set")
    args = ap.parse_args(argv)

    sets = list(args.sets)
    if args.world:
        sets.append(f"devices.robot.file={json.dumps(str(Path(args.world).resolve()))}")
    spec = load_network(args.file, sets)
    eng = Engine(spec)
    phases = spec.run.phases
    if phases:                                          # the first phase's settings (training)
        for gname, changes in phases[0].set.items():
            eng.set_params(gname, changes)
        eng.learning = phases[0].learning
    acc, calls = defaultdict(float), defaultdict(int)
    for name, dev in eng.devices.items():
        if hasattr(dev, "render"):
            dev.render = timed(dev.render, "render", acc, calls)
        dev.sense = timed(dev.sense, "sense", acc, calls)
        dev.advance = timed(dev.advance, "physics", acc, calls)
    vision = []
    for name, g in eng.groups.items():
        key = f"group:{name}"
        g.update = timed(g.update, key, acc, calls)
        if g.learn is not None:                                   # learning is counted in the rest
            g.learn = timed(g.learn, f"learn:{name}", acc, calls)
        if g.type_name in VISION:
            vision.append(name)
    eng.reset()                       # the engine's tick plan takes the timed methods from its reset
    eng.run(args.warmup)
    acc.clear()
    calls.clear()
    t0 = time.perf_counter()
    eng.run(args.ticks)
    total = time.perf_counter() - t0
    eng.close()

    n = args.ticks
    ms = lambda s: 1000.0 * s / n                           # noqa: E731 - per tick, ms
    # a group that reads the device (panorama_camera) triggers sense() inside its update: count
    # the sensing as rendering, not as that group's time
    sense = acc["sense"]
    vis = {g: acc[f"group:{g}"] for g in vision}
    for g in vision:
        if eng.groups[g].type_name == "panorama_camera":
            vis[g] = max(vis[g] - sense, 0.0)
    vision_t = sum(vis.values())
    rest = total - sense - vision_t
    renders = calls["render"]
    print(f"{spec.name}: {n} ticks in {total:.2f} s ({n / total:.1f} ticks/s, {1000 * total / n:.2f} ms/tick; "
          f"realtime factor {n * spec.dt / total:.2f})")
    print(f"  rendering (device sense)   {ms(sense):7.2f} ms/tick  {100 * sense / total:5.1f} %   "
          f"[render() alone {ms(acc['render']):.2f} ms/tick, {1000 * acc['render'] / max(renders, 1):.1f} ms "
          f"per panorama, {renders} panoramas]")
    print(f"  vision groups              {ms(vision_t):7.2f} ms/tick  {100 * vision_t / total:5.1f} %")
    for g in vision:
        print(f"    {g:<12} {eng.groups[g].type_name:<20} {ms(vis[g]):7.2f} ms/tick")
    physics = acc["physics"]
    print(f"  the rest                   {ms(rest):7.2f} ms/tick  {100 * rest / total:5.1f} %   "
          f"[physics (device advance) {ms(physics):.2f} ms/tick; other groups and learning "
          f"{ms(rest - physics):.2f} ms/tick]")
    print(f"  perception: {renders / (n * spec.dt):.2f} Hz simulated ({renders} renders in {n * spec.dt:.1f} s), "
          f"{renders / total:.2f} Hz wall")
    print(f"  ratio rendering / vision groups = {sense / vision_t:.2f}; "
          f"perception (rendering + vision) / rest = {(sense + vision_t) / max(rest, 1e-12):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
