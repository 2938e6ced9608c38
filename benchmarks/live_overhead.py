"""What the live page costs the main job: ``neurosim run --serve`` against ``neurosim run``.

Three runs of ``scripts/perac_nav.yaml`` (the main job, PyBullet with its camera), side by side
in this process and interleaved, ``--ticks`` each, ``--repeats`` times:

* plain   - :class:`neurosim.run.Run`, as ``neurosim run``;
* served  - the same with its live page served (``run --serve``), no page open;
* watched - the same with a page open in headless Chromium showing the panorama, the world, the
  network's activities, and four groups' outputs (``where``, ``places.activity``, ``vigilance``,
  ``what.activity``), the browser drawing every frame it gets.

Each figure is the best over the repeats of the tick loop's wall time (``Run.wall``), its ratio
to plain the overhead asked for. On a machine shared with other jobs the browser's CPU is taken
from the run's share, so the CPU time of this process (the run, the server's thread, the frames)
and of the browser's processes during the run are given too: they do not depend on the load.
Run from the repository: ``python benchmarks/live_overhead.py``.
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


def _children(pid: int) -> list[int]:
    """Every process below ``pid`` (from /proc)."""
    parent = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                parent[int(d.name)] = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                pass
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        kids = [c for c, pp in parent.items() if pp == p]
        out += kids
        todo += kids
    return out


def tree_cpu() -> float:
    """CPU seconds used so far by the processes this one started (the browser)."""
    total = 0
    for pid in _children(os.getpid()):
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            total += int(fields[11]) + int(fields[12])          # utime + stime
        except (OSError, IndexError, ValueError):
            pass
    return total / os.sysconf("SC_CLK_TCK")


def timed(fn, *args):
    """``fn(*args)`` with the CPU seconds of this process and of the browser during ``run.execute``."""
    cpu0, kids0 = time.process_time(), tree_cpu()
    run = fn(*args)
    run.cpu, run.browser_cpu = time.process_time() - cpu0 - run.setup_cpu, tree_cpu() - kids0 - run.setup_kids
    return run


def plain(ticks, out):
    cpu0, kids0 = time.process_time(), tree_cpu()
    run = Run(load_network(NET), out=out, steps=ticks, quiet=True)
    run.setup_cpu, run.setup_kids = time.process_time() - cpu0, tree_cpu() - kids0
    run.execute()
    return run


def served(ticks, out, browser=None):
    cpu0, kids0 = time.process_time(), tree_cpu()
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
        run.setup_cpu, run.setup_kids = time.process_time() - cpu0, tree_cpu() - kids0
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
    cpu = {k: float("inf") for k in best}
    browser_cpu = 0.0
    drawn = None
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS)
        for r in range(args.repeats):
            for name in best:
                out = Path(tmp) / f"{name}{r}"
                run = (timed(plain, args.ticks, out) if name == "plain" else
                       timed(served, args.ticks, out, browser if name == "watched" else None))
                best[name] = min(best[name], run.wall)
                cpu[name] = min(cpu[name], run.cpu)
                if name == "watched":
                    browser_cpu = max(browser_cpu, run.browser_cpu / run.wall)
                drawn = getattr(run, "frames_drawn", drawn)
                print(f"  repeat {r + 1} {name:8s} {run.wall:6.2f} s  ({args.ticks / run.wall:5.1f} ticks/s)  "
                      f"CPU {run.cpu:6.2f} s, browser {run.browser_cpu:5.2f} s", flush=True)
        browser.close()
    ms = {k: 1000 * v / args.ticks for k, v in best.items()}
    print(f"perac_nav, {args.ticks} ticks, best of {args.repeats} (cores: {os.cpu_count()}, "
          f"load average {os.getloadavg()[0]:.1f}):")
    print(f"  plain run             {ms['plain']:6.2f} ms/tick")
    print(f"  --serve, no page      {ms['served']:6.2f} ms/tick  overhead {100 * (ms['served'] / ms['plain'] - 1):+.1f} %")
    print(f"  --serve, page open    {ms['watched']:6.2f} ms/tick  overhead {100 * (ms['watched'] / ms['plain'] - 1):+.1f} %"
          f"  (frames drawn in the last run: {drawn})")
    print(f"  CPU of this process per tick: plain {1000 * cpu['plain'] / args.ticks:.2f} ms, "
          f"no page {1000 * cpu['served'] / args.ticks:.2f} ms ({100 * (cpu['served'] / cpu['plain'] - 1):+.1f} %), "
          f"page open {1000 * cpu['watched'] / args.ticks:.2f} ms ({100 * (cpu['watched'] / cpu['plain'] - 1):+.1f} %); "
          f"the browser used {browser_cpu:.2f} CPU seconds per second")


if __name__ == "__main__":
    main()
