"""A live server in a subprocess (``neurosim live``, free loopback port) and a headless Chromium.

The browser is Debian's ``/usr/bin/chromium`` driven by Playwright; it is never downloaded. If it
is missing the browser tests fail (they do not skip): CI must install it (``apt-get install
chromium``).
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run"]


class LiveProcess:
    """``neurosim live FILE --port 0 --out DIR ...`` with its URL read from its first line."""

    def __init__(self, out: Path, *args: str, network: str = "scripts/perac_live.yaml"):
        env = dict(os.environ, PYTHONPATH=str(ROOT), PYTHONUNBUFFERED="1")
        self.out = out
        self.proc = subprocess.Popen([sys.executable, "-m", "neurosim.cli", "live", str(ROOT / network),
                                      "--port", "0", "--out", str(out), *args],
                                     stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, cwd=ROOT)
        line = self.proc.stderr.readline()
        m = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        if not m:
            self.proc.kill()
            raise AssertionError(f"the live server did not start: {line}{self.proc.stderr.read()}")
        self.port = int(m.group(1))
        self.url = f"http://127.0.0.1:{self.port}/"

    def interrupt(self, timeout: float = 20.0) -> tuple[int, str]:
        """Ctrl-C (SIGINT), as a user would; returns the exit status and what it printed on stderr."""
        self.proc.send_signal(signal.SIGINT)
        rc = self.proc.wait(timeout)
        return rc, self.proc.stderr.read()

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(10)


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    proc = LiveProcess(tmp_path_factory.mktemp("live") / "run", "--speed", "20")
    yield proc
    proc.kill()


@pytest.fixture(scope="module")
def browser():
    if not os.path.exists(CHROMIUM):
        pytest.fail(f"{CHROMIUM} is missing: install Debian's chromium package (the live page's tests need it)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


def wait_for(predicate, timeout: float = 5.0, every: float = 0.05):
    """Poll ``predicate`` until it returns something true (returned) or ``timeout`` seconds pass."""
    end = time.monotonic() + timeout
    while True:
        v = predicate()
        if v:
            return v
        if time.monotonic() > end:
            raise AssertionError(f"condition not met within {timeout} s")
        time.sleep(every)
