"""Writing files so that nothing is ever half-written (docs/reliability.md).

Every file neurosim writes goes to a temporary file beside its destination and is renamed over it
(``os.replace``, atomic on POSIX): a reader, a crash or a signal sees the old file or the new one,
never a part. Files get mode 0644 (``tempfile.mkstemp`` would leave 0600). A destination under
a path that is a regular file is refused with a NetworkError, not a NotADirectoryError.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np

from neurosim.errors import Loc, NetworkError

MODE = 0o644


def check_output(path: str | Path, key: str, directory: bool = False, what: str = "directory") -> Path:
    """``path`` if it can be written (as a file, or with ``directory`` as a directory), else a NetworkError.

    The nearest existing ancestor must be a writable directory, and ``path`` itself, when it
    exists, a directory if ``directory`` (``what`` names it in messages), else not a directory.
    The error is reported at the command-line option ``key`` (``-o``, ``--out``).
    """
    path = Path(path)
    action = f"cannot create the {what} {path}" if directory else f"cannot write {path}"
    if path.exists():
        if directory != path.is_dir():
            kind = "a file, not a directory" if directory else "a directory"
            raise NetworkError(f"{action}: it is {kind}", Loc(key))
        return path
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise NetworkError(f"{action}: {parent} is a file, not a directory", Loc(key))
            if not os.access(parent, os.W_OK | os.X_OK) or not _can_create(parent):
                raise NetworkError(f"{action}: {parent} is not writable", Loc(key))
            break
    return path


def _can_create(directory: Path) -> bool:
    """Whether a file can be made in ``directory`` (root passes ``os.access`` even where no file can be
    made: ``/proc``, a read-only file system), found by making a temporary one."""
    try:
        with tempfile.TemporaryFile(dir=directory):
            return True
    except OSError:
        return False


def _atomic(path: Path, write) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it over ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + path.suffix, dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, MODE)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    return _atomic(Path(path), lambda tmp: Path(tmp).write_bytes(data))


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_bytes(path, text.encode("utf-8"))


def save_npz(path: str | Path, arrays: dict[str, np.ndarray]) -> Path:
    """``np.savez`` to ``path`` atomically (no pickle: object arrays are refused by the reader)."""
    return _atomic(Path(path), lambda tmp: np.savez(tmp, **arrays))


def save_figure(fig, path: str | Path, **kwargs) -> Path:
    """``fig.savefig`` to ``path`` atomically (the format from the file's suffix)."""
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    return _atomic(path, lambda tmp: fig.savefig(tmp, format=fmt, **kwargs))


def sha256(path: str | Path) -> str:
    """The SHA-256 of a file's content, in hex."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
