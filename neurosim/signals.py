"""The signals that stop a command as Ctrl-C does (docs/reliability.md, section 2)."""
from __future__ import annotations

import signal


def stopping_signals() -> tuple[int, ...]:
    """SIGINT, SIGTERM and SIGHUP (the terminal closed), but a SIGHUP that is ignored stays ignored
    (``nohup``: the command goes on)."""
    return (signal.SIGINT, signal.SIGTERM) + (() if signal.getsignal(signal.SIGHUP) == signal.SIG_IGN
                                              else (signal.SIGHUP,))
