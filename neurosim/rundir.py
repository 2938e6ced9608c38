"""Run directories: one run each, self-contained, complete or absent (docs/reliability.md).

* **One run per directory.** :class:`RunDir` takes an exclusive ``fcntl.flock`` on the directory
  itself for the whole run (the kernel drops it when the process dies, so no stale lock survives
  a crash, and no lock file is left); a second run into the same directory is refused. A directory that already holds
  anything else is refused too, unless ``force``, which empties it first.
* **Self-contained.** The files each device read (its world, its robot) are copied into
  ``inputs/<device>/`` with their SHA-256 in ``inputs.json``; ``neurosim basin RUN_DIR`` runs on
  the copies and warns when an original has changed since (:func:`input_overrides`).
* **Complete or absent.** Every file is written atomically (neurosim/fileio.py) and
  ``metrics.json`` is written last: a directory with ``metrics.json`` is a complete run.
"""
from __future__ import annotations

import fcntl
import json
import os
import shutil
import sys
from pathlib import Path

from neurosim.errors import Loc, NetworkError
from neurosim.fileio import check_output, sha256, write_bytes, write_text

INPUTS = "inputs.json"
WHERE = Loc("--out")


class RunDir:
    """The lock on a run directory, taken by :meth:`acquire` and dropped by :meth:`release`."""

    def __init__(self, path: str | Path, force: bool = False):
        self.path = Path(path)
        self.force = force
        self._fd: int | None = None

    def acquire(self) -> "RunDir":
        """Create the directory and lock it; a NetworkError if it is in use or holds an earlier run."""
        check_output(self.path, "--out", directory=True, what="run directory")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.path, os.O_RDONLY | os.O_DIRECTORY)
        except OSError as exc:
            raise NetworkError(f"cannot create the run directory {self.path}: {exc.strerror}", WHERE) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise NetworkError(f"the run directory {self.path} is in use by another run; give another --out",
                               WHERE) from None
        self._fd = fd
        try:
            others = sorted(p.name for p in self.path.iterdir())
            if others and not self.force:
                raise NetworkError(f"the run directory {self.path} already holds a run ({', '.join(others[:4])}"
                                   f"{' ...' if len(others) > 4 else ''}); give another --out, or --force to "
                                   "clear it first", WHERE)
            for name in others:
                p = self.path / name
                shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
        except BaseException:
            self.release()
            raise
        return self

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)          # closing drops the flock
            self._fd = None


def copy_inputs(out: Path, engine) -> dict:
    """Copy each device's files into ``out/inputs/<device>/`` and write ``inputs.json`` (hashes, originals),
    when there are any.

    The world goes to ``inputs/<device>/worlds/<name>`` and the other files beside ``worlds/``, so a
    copied world finds its robot file the way the original did.
    """
    record = {}
    for dev, d in engine.devices.items():
        files = []
        for role, src in d.files().items():
            src = Path(src).resolve()
            rel = Path("inputs") / dev / ("worlds" if role == "world" else "") / src.name
            data = src.read_bytes()
            write_bytes(out / rel, data)
            files.append({"role": role, "copy": str(rel), "original": str(src), "sha256": sha256(out / rel)})
        if files:
            record[dev] = files
    if record:
        write_text(out / INPUTS, json.dumps(record, indent=2))
    return record


def input_overrides(run_dir: Path) -> list[str]:
    """``--set`` assignments that point a run directory's devices at its own copies of their files.

    Warns (stderr) when an original file has changed or gone since the run; refuses a copy whose
    content no longer matches its recorded hash. A run directory from before inputs.json: no change.
    """
    path = run_dir / INPUTS
    if not path.exists():
        return []
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise NetworkError(f"cannot read {INPUTS}: {exc}", Loc(str(path))) from None
    sets = []
    for dev, files in record.items():
        for f in files:
            copy = run_dir / f["copy"]
            if not copy.exists() or sha256(copy) != f["sha256"]:
                raise NetworkError(f"the run's copy {f['copy']} is missing or was modified (sha256 differs "
                                   "from inputs.json)", Loc(str(path)), key=dev)
            orig = Path(f["original"])
            if not orig.exists():
                print(f"warning: {orig} (the {f['role']} file of device {dev!r}) is gone; using the run's copy "
                      f"{copy}", file=sys.stderr)
            elif sha256(orig) != f["sha256"]:
                print(f"warning: {orig} (the {f['role']} file of device {dev!r}) has changed since the run; "
                      f"using the run's copy {copy}", file=sys.stderr)
            if f["role"] == "world":
                sets.append(f"devices.{dev}.file={json.dumps(str(copy.resolve()))}")
    return sets
