"""What the live page costs the main job: ``neurosim run --serve`` against ``neurosim run``.

Three runs of ``scripts/perac_nav.yaml`` (the main job, PyBullet with its camera), side by side
in this process, ``--ticks`` each, ``--repeats`` times, the order rotated from one repeat to the next:

* plain   - :class:`neurosim.run.Run`, as ``neurosim run``;
* served  - the same with its live page served (``run --serve``), no page open;
* watched - the same with a page open in Debian's headless Chromium, as a person opens it (a plain
  browser process on the page's address, ``?plot=`` naming four groups' outputs: ``where``,
  ``places.activity``, ``vigilance``, ``what.activity``), showing the panorama, the world, the
  network's activities and those four plots, and drawing every frame it gets. No automation is
  attached to it: a DevTools connection (Playwright) would itself copy every websocket frame to its
  driver, which a person's browser does not do.

The figure asked for is each run's tick-loop wall time (``Run.wall``) against the plain run *of the
same repeat*, the median over the repeats (wall times on a shared machine drift by 30 % from one
minute to the next; a ratio of runs a few seconds apart does not). The best of each is given too,
and the CPU time of this process (the run, the server's thread, the frames) and of the browser
during the run. Run from the repository: ``python benchmarks/live_overhead.py``.
"""
from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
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
    """``fn(*args)``, with the CPU seconds of this process during ``run.execute``."""
    cpu0 = time.process_time()
    run = fn(*args)
    run.cpu = time.process_time() - cpu0 - run.setup_cpu
    return run


def plain(ticks, out):
    cpu0 = time.process_time()
    run = Run(load_network(NET), out=out, steps=ticks, quiet=True)
    run.setup_cpu, run.browser_cpu = time.process_time() - cpu0, 0.0
    run.execute()
    return run


def open_page(url: str, profile: Path) -> subprocess.Popen:
    """A headless Chromium showing ``url``, as a person's browser (its own process group)."""
    return subprocess.Popen(["/usr/bin/chromium", "--headless", *CHROMIUM_ARGS, f"--user-data-dir={profile}",
                             "--window-size=1600,1000", url],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)


def close_page(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(10)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def served(ticks, out, watched=False):
    cpu0 = time.process_time()
    run = Run(load_network(NET), out=out, steps=ticks, quiet=True)
    session = Session(run)
    server = LiveServer(session, static_info(run), "127.0.0.1", 0).start()
    page = None
    try:
        if watched:
            page = open_page(server.url + "?plot=" + ",".join(PLOTS), Path(str(out) + "-profile"))
            end = time.monotonic() + 30
            while len(session.frames.views) < 4 + len(PLOTS) and time.monotonic() < end:
                time.sleep(0.05)
            assert "panorama" in session.frames.views and len(session.frames.views) == 4 + len(PLOTS), \
                session.frames.views
        run.setup_cpu, kids0, sent0 = time.process_time() - cpu0, tree_cpu(), dict(server.sent)
        run.execute()
        run.browser_cpu = tree_cpu() - kids0            # the browser is still open here
        if watched:
            sent = {v: n - sent0.get(v, 0) for v, n in server.sent.items()}
            assert sent.get("panorama", 0) > 0 and all(sent.get(f"group:{r if '.' in r else r + '.' + _first(run, r)}", 0) > 0
                                                       for r in PLOTS), sent
            run.frames_sent = sent
    finally:
        if page is not None:
            close_page(page)
        session.close()
        server.stop()
    return run


def _first(run, group):
    return run.engine.groups[group].outputs[0]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ticks", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)

    names = ["plain", "served", "watched"]
    wall = {k: [] for k in names}
    cpu = {k: [] for k in names}
    browser_cpu, sent = [], None
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeats):
            for name in names[r % 3:] + names[:r % 3]:            # rotated: no kind always first
                out = Path(tmp) / f"{name}{r}"
                run = timed(plain, args.ticks, out) if name == "plain" else timed(served, args.ticks, out, name == "watched")
                wall[name].append(run.wall)
                cpu[name].append(run.cpu)
                if name == "watched":
                    browser_cpu.append(run.browser_cpu / run.wall)
                    sent = run.frames_sent
                print(f"  repeat {r + 1} {name:8s} {run.wall:6.2f} s  ({args.ticks / run.wall:5.1f} ticks/s)  "
                      f"CPU {run.cpu:6.2f} s, browser {run.browser_cpu:5.2f} s", flush=True)

    def ratio(name, of=wall):
        rs = sorted(a / b for a, b in zip(of[name], of["plain"]))
        return 100 * (statistics.median(rs) - 1), 100 * (rs[0] - 1), 100 * (rs[-1] - 1)

    ms = {k: 1000 * min(v) / args.ticks for k, v in wall.items()}
    print(f"perac_nav, {args.ticks} ticks, {args.repeats} repeats (cores: {os.cpu_count()}, "
          f"load average {os.getloadavg()[0]:.1f}); overhead = median over the repeats of wall / plain wall "
          f"(range), best ms/tick")
    print(f"  plain run             {ms['plain']:6.2f} ms/tick")
    for name, label in (("served", "--serve, no page  "), ("watched", "--serve, page open")):
        med, lo, hi = ratio(name)
        cmed, _, _ = ratio(name, cpu)
        print(f"  {label}    {ms[name]:6.2f} ms/tick  overhead {med:+.1f} % ({lo:+.1f} to {hi:+.1f}); "
              f"CPU of this process {cmed:+.1f} %")
    print(f"  the browser used {statistics.median(browser_cpu):.2f} CPU seconds per second "
          f"(median); frames sent in the last run: {sent}")


if __name__ == "__main__":
    main()
