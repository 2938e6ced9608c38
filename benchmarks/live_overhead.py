"""What the live page costs the main job: ``neurosim run --serve`` against ``neurosim run``.

Three runs of ``scripts/perac_nav.yaml`` (the main job, PyBullet with its camera), side by side
in this process and interleaved, ``--ticks`` each, ``--repeats`` times:

* plain   - :class:`neurosim.run.Run`, as ``neurosim run``;
* served  - the same with its live page served (``run --serve``), no page open;
* watched - the same with a page open in headless Chromium showing the panorama, the world, the
  network's activities, and four groups' outputs (``where``, ``places.activity``, ``vigilance``,
  ``what.activity``), the browser drawing every frame it gets.

Each figure is the best wall time of the tick loop (``Run.wall``) over the repeats; the overhead
is the ratio to plain. Run from the repository: ``python benchmarks/live_overhead.py``.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from neurosim.live.info import static_info  # noqa: E402
from neurosim.live.server import LiveServer  # noqa: E402
from neurosim.live.session import Session  # noqa: E402
from neurosim.network import load_network  # noqa: E402
from neurosim.run import Run  # noqa: E402

NET = ROOT / "scripts/perac_nav.yaml"
PLOTS = ["where", "places.activity", "vigilance", "what.activity"]
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run"]


def plain(ticks, out):
    run = Run(load_network(NET), out=out, steps=ticks, quiet=True)
    run.execute()
    return run


def served(ticks, out, browser=None):
    run = Run(load_network(NET), out=out, steps=ticks, quiet=True)
    session = Session(run)
    server = LiveServer(session, static_info(run), "127.0.0.1", 0).start()
    page = None
    try:
        if browser is not None:
            page = browser.new_page(viewport={"width": 1600, "height": 1000})
            page.goto(server.url)
            page.wait_for_function("liveState.ws !== null")
            for ref in PLOTS:
                page.evaluate(f"addPlot({ref!r})")
            end = time.monotonic() + 10
            while len(session.frames.views) < 4 + len(PLOTS) and time.monotonic() < end:
                time.sleep(0.05)
            assert "panorama" in session.frames.views and len(session.frames.views) == 4 + len(PLOTS)
        run.execute()
        if page is not None:
            counts = page.evaluate("liveState.counts")
            assert counts.get("panorama", 0) > 0 and all(counts.get(f"group:{r if '.' in r else r + '.' + _first(run, r)}", 0) > 0
                                                         for r in PLOTS), counts
            run.frames_drawn = counts
    finally:
        if page is not None:
            page.close()
        session.close()
        server.stop()
    return run


def _first(run, group):
    return run.engine.groups[group].outputs[0]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ticks", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    best = {"plain": float("inf"), "served": float("inf"), "watched": float("inf")}
    drawn = None
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
        for r in range(args.repeats):
            for name in best:
                out = Path(tmp) / f"{name}{r}"
                run = (plain(args.ticks, out) if name == "plain" else
                       served(args.ticks, out, browser if name == "watched" else None))
                best[name] = min(best[name], run.wall)
                drawn = getattr(run, "frames_drawn", drawn)
                print(f"  repeat {r + 1} {name:8s} {run.wall:6.2f} s  ({args.ticks / run.wall:5.1f} ticks/s)", flush=True)
        browser.close()
    ms = {k: 1000 * v / args.ticks for k, v in best.items()}
    print(f"perac_nav, {args.ticks} ticks, best of {args.repeats} (cores: {os.cpu_count()}):")
    print(f"  plain run             {ms['plain']:6.2f} ms/tick")
    print(f"  --serve, no page      {ms['served']:6.2f} ms/tick  overhead {100 * (ms['served'] / ms['plain'] - 1):+.1f} %")
    print(f"  --serve, page open    {ms['watched']:6.2f} ms/tick  overhead {100 * (ms['watched'] / ms['plain'] - 1):+.1f} %"
          f"  (frames drawn in the last run: {drawn})")


if __name__ == "__main__":
    main()
