"""``neurosim live`` and ``neurosim run --serve``: a run with its page."""
from __future__ import annotations

import signal
import sys
import threading

from neurosim.live.info import static_info
from neurosim.live.server import LiveServer
from neurosim.live.session import Session


def serve(run, host: str = "127.0.0.1", port: int = 8765, speed: float | None = None, paused: bool = False,
          stay: bool = False, load=None, laps=None, steps=None) -> Session:
    """Execute ``run`` with its page at ``http://host:port/``.

    The run goes on in this (the main) thread, exactly as ``neurosim run``: Ctrl-C stops it
    between two ticks and saves the run directory, then re-raises ``KeyboardInterrupt``. With
    ``stay``, the page stays up after the last phase, until Ctrl-C.
    """
    session = Session(run, speed=speed, paused=paused, load=load, laps=laps, steps=steps)
    server = LiveServer(session, static_info(run), host, port).start()
    print(f"live page: {server.url}  (Ctrl-C stops and saves the run directory {run.out})", file=sys.stderr,
          flush=True)
    try:
        run.execute()
        session.finish()
        session.frames.emit(session.status)
        if stay:
            print(f"the run has finished and is saved in {run.out}; the page stays up until Ctrl-C",
                  file=sys.stderr, flush=True)
            _wait_for_sigint(session)
    finally:
        session.finish()                    # an interrupted run too: what was queued is answered
        session.close()
        server.stop()
    return session


def _wait_for_sigint(session) -> None:
    """Keep the page's last frames up until Ctrl-C."""
    done = threading.Event()
    previous = signal.signal(signal.SIGINT, lambda *a: done.set())
    try:
        while not done.wait(0.25):
            session.frames.emit(session.status)
    finally:
        signal.signal(signal.SIGINT, previous)
