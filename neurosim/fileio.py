"""Writing files so that nothing is ever half-written (docs/reliability.md).

Every file neurosim writes goes to a temporary file beside its destination and is renamed over it
(``os.replace``, atomic on POSIX): a reader, a crash or a signal sees the old file or the new one,
never a part. Files get mode 0644 (``tempfile.mkstemp`` would leave 0600). A destination under
a path that is a regular file is refused with a NetworkError, not a NotADirectoryError.

Every file neurosim reads (network files, includes, worlds, weights, signal and ``init`` files)
goes through :func:`read_input`: a FIFO, a device (``/dev/zero``) or a file larger than a limit is
refused before it is read, so that it cannot hang the command or fill the memory.
"""
from __future__ import annotations

import contextlib
import errno
import hashlib
import io
import json
import math
import os
import signal
import stat
import tempfile
import threading
from pathlib import Path

import numpy as np

from neurosim.errors import Loc, NetworkError
from neurosim.limits import human, memory_limit
from neurosim.signals import stopping_signals

MODE = 0o644
#: Largest text file (YAML) read: a network or world file is a few kilobytes; the YAML reader takes
#: about a second a megabyte.
MAX_TEXT = 8 * 1024 ** 2


def read_input(path: str | Path, limit: int = MAX_TEXT, why: str = "for a YAML file") -> bytes:
    """The content of the regular file ``path``, if it has at most ``limit`` bytes.

    Parameters
    ----------
    path : path-like
        The file to read.
    limit : int
        Its largest size in bytes (:data:`MAX_TEXT` for YAML; :func:`read_data` for data files).
    why : str
        What the limit is, for the message.

    Raises
    ------
    OSError
        With a ``strerror`` to show: a missing file, a FIFO, a device or a directory (which would
        block or never end), a file over ``limit``.
    """
    info = regular_file(path)

    def too_big(size: int) -> OSError:
        return OSError(errno.EFBIG, f"the file has {human(size)}, more than the {human(limit)} allowed {why}",
                       str(path))
    if info.st_size > limit:
        raise too_big(info.st_size)
    chunks, size = [], 0
    # read on if it grows (a /proc file has size 0), up to the limit; without blocking: a file
    # that waits for data (/proc/kmsg) is refused instead of hanging the command
    with open(os.open(path, os.O_RDONLY | os.O_NONBLOCK), "rb", buffering=0) as f:
        while True:
            try:
                chunk = f.read(min(max(info.st_size, 1 << 16), limit + 1 - size))
            except BlockingIOError:
                chunk = None
            if chunk is None:
                raise OSError(errno.EAGAIN, "the file waits for data to read (a kernel or device file)", str(path))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
            if size > limit:
                raise too_big(size)
    return b"".join(chunks)


def regular_file(path: str | Path) -> os.stat_result:
    """The ``os.stat`` of ``path``; ``OSError`` if it is not a regular file (a FIFO, a device or a
    directory, which an open or a read would block on or never end). A stat does not block."""
    info = os.stat(path)
    if not stat.S_ISREG(info.st_mode):
        raise OSError(errno.EINVAL, "not a regular file (a FIFO, a device or a directory)", str(path))
    return info


def read_data(path: str | Path) -> bytes:
    """:func:`read_input` for a data file (NPY, NPZ, CSV): at most the memory limit."""
    return read_input(path, memory_limit(), "(the memory limit; raise it with --max-memory)")


def read_npy(path: str | Path) -> np.ndarray:
    """The array of an NPY file ``path`` (no pickle), as floats.

    Raises ``OSError`` as :func:`read_data` does, ``ValueError``
    for a file that is not NPY (a text file, an ``.npz`` archive) or an array that is not of
    real numbers (strings, objects, complex numbers, whose imaginary part would be dropped).
    """
    raw = read_data(path)
    if not raw.startswith(b"\x93NUMPY"):
        raise ValueError("not an NPY file" + (" (an .npz archive?)" if raw.startswith(b"PK") else "")
                         + ": save the array with numpy.save")
    data = np.load(io.BytesIO(raw), allow_pickle=False)
    if data.dtype.kind not in "biuf":
        raise ValueError(f"it holds {data.dtype} values, not real numbers")
    return np.asarray(data, dtype=float)


def json_text(data, indent: int | None = 2) -> str:
    """``data`` as strict JSON (RFC 8259, which any reader takes): NaN and the infinities, which it
    has no words for, become ``null``, and numpy numbers and arrays plain ones."""
    def plain(v):
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        if isinstance(v, np.ndarray):
            return plain(v.tolist())
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        if isinstance(v, (bool, np.bool_)):
            return bool(v)
        if isinstance(v, (int, np.integer)):
            return int(v)
        if isinstance(v, (float, np.floating)):
            return float(v) if math.isfinite(v) else None
        return v
    return json.dumps(plain(data), indent=indent, allow_nan=False)


def check_output(path: str | Path, key: str, directory: bool = False, what: str = "directory") -> Path:
    """``path`` if it can be written (as a file, or with ``directory`` as a directory), else a NetworkError.

    The nearest existing ancestor must be a writable directory, and ``path`` itself, when it
    exists, a writable directory if ``directory`` (``what`` names it in messages), else not a directory.
    The error is reported at the command-line option ``key`` (``-o``, ``--out``).
    """
    path = Path(path)
    action = f"cannot create the {what} {path}" if directory else f"cannot write {path}"
    try:
        exists = path.exists()
    except OSError as exc:                      # a name too long for the file system
        raise NetworkError(f"{action}: {exc.strerror.lower()}", Loc(key)) from None
    if exists:
        if directory != path.is_dir():
            kind = "a file, not a directory" if directory else "a directory"
            raise NetworkError(f"{action}: it is {kind}", Loc(key))
        if directory and not _writable(path):   # found now, not once a run has ticked
            raise NetworkError(f"cannot write into the {what} {path}: it is not writable", Loc(key))
        return path
    for link in [path] * directory + list(path.parents):
        if link.is_symlink() and not link.exists():   # dangling: mkdir would say only "File exists"
            raise NetworkError(f"{action}: {link} is a symbolic link to {os.readlink(link)}, which does not exist",
                               Loc(key))
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise NetworkError(f"{action}: {parent} is a file, not a directory", Loc(key))
            if not _writable(parent):
                raise NetworkError(f"{action}: {parent} is not writable", Loc(key))
            break
    return path


def _writable(directory: Path) -> bool:
    return os.access(directory, os.W_OK | os.X_OK) and _can_create(directory)


def _can_create(directory: Path) -> bool:
    """Whether a file can be made in ``directory`` (root passes ``os.access`` even where no file can be
    made: ``/proc``, a read-only file system), found by making a temporary one."""
    try:
        with tempfile.TemporaryFile(dir=directory):
            return True
    except OSError:
        return False


@contextlib.contextmanager
def signals_deferred():
    """Within: SIGINT, SIGTERM and SIGHUP are only noted, and the first one noted is raised again on
    leaving, to the command's own handler. For the files of one result (``basin.json`` and
    ``basin.png``): a signal between two of them would leave one new and the other an earlier run's.
    Outside the main thread (where no signal handler runs) nothing changes; an ignored signal stays so."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted = []
    sigs = [s for s in stopping_signals() if signal.getsignal(s) != signal.SIG_IGN]
    previous = {sig: signal.signal(sig, lambda signum, frame: noted.append(signum)) for sig in sigs}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if noted:
            signal.raise_signal(noted[0])


def _atomic(path: Path, write) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it over ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + path.suffix, dir=path.parent)
    except OSError as exc:              # a read-only file system: name the file, not its temporary's name
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, MODE)
        os.replace(tmp, path)
    except OSError as exc:              # a full disk names no file (numpy's, zipfile's writes): name it
        if exc.filename in (None, tmp):
            raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc
        raise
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
