"""Errors a user can cause, each with the place in a file to look at."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Loc:
    """A place in a file: name, line and column (1-based; 0 when unknown)."""

    file: str = "<network>"
    line: int = 0
    col: int = 0

    def __str__(self) -> str:
        if self.line:
            return f"{self.file}:{self.line}:{self.col}"
        return self.file


class NetworkError(Exception):
    """A mistake in a network, world or weights file, or on the command line.

    The command line prints it as ``file:line:col: error: [key] message`` and exits with status 2.
    """

    def __init__(self, message: str, loc: Loc | None = None, key: str | None = None):
        super().__init__(message)
        self.message = message
        self.loc = loc or Loc()
        self.key = key

    def __str__(self) -> str:
        key = f"'{self.key}': " if self.key else ""
        return f"{self.loc}: error: {key}{self.message}"


class DeviceStopped(NetworkError):
    """A device ended the run (a robot's connection lost for good, a recording at its end); the run
    saved what it gathered. The command line prints it and exits with status 3."""

    def __init__(self, reason: str, tick: int):
        super().__init__(f"the run stopped at tick {tick}: {reason}", Loc("device"))
        self.tick = tick


class Diverged(DeviceStopped):
    """The network's weights, state or outputs went NaN or infinite: the run stopped at the check that
    found it and saved what it gathered (status ``diverged``; the command line exits with status 3)."""

    def __init__(self, names: list[str], tick: int):
        shown = ", ".join(names[:3]) + (" ..." if len(names) > 3 else "")
        NetworkError.__init__(self, f"the run diverged by tick {tick}: {shown} hold NaN or infinite values; "
                              "stopped there", Loc("run"))
        self.tick, self.names = tick, names


class ShapeError(ValueError):
    """Raised by a group or link when the shapes it is given do not fit; the loader adds the place."""


class InitError(ShapeError):
    """Raised by a link whose ``init`` cannot give its weights (an unreadable file, a wrong shape)."""
