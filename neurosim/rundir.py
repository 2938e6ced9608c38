"""Run directories: one run each, self-contained, complete or absent (docs/reliability.md).

* **One run per directory.** :class:`RunDir` takes an exclusive ``fcntl.flock`` on the directory
  itself for the whole run (the kernel drops it when the process dies, so no stale lock survives
  a crash, and no lock file is left); a second run into the same directory is refused. An analysis
  of a run directory (``basin``, ``field``, ``replay``) holds a shared one (:func:`reading`): it
  refuses a run still under way there, and a run into it (``--force``) is refused meanwhile. A directory
  that holds an earlier run (:func:`is_run`) is refused too, unless ``force``, which deletes the
  files that run wrote (:func:`run_entries`) and nothing else; a directory that holds anything
  else is always refused: nothing of the user's is ever deleted.
* **Self-contained.** The files each device read (its world, its robot) are copied into
  ``inputs/<device>/``, a signal's or a link's file into ``inputs/<key>/``, with their SHA-256 in
  ``inputs.json``; ``neurosim basin RUN_DIR`` (and field, replay) runs on the copies and warns
  when an original has changed since (:func:`input_overrides`).
* **Complete or absent.** Every file is written atomically (neurosim/fileio.py) and
  ``metrics.json`` is written last: a directory with ``metrics.json`` is a complete run.
"""
from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import json.scanner
import os
import re
import sys
from pathlib import Path, PurePosixPath

from neurosim.errors import Loc, NetworkError
from neurosim.fileio import check_output, read_input, sha256, write_bytes, write_text
from neurosim.yamlio import load_file

INPUTS = "inputs.json"
WHERE = Loc("--out")
#: the first line of a run's network.yaml (the hash follows): what marks a directory as a neurosim run
HEADER = "# resolved network file; sha256[:16] = "
#: the files a run directory may hold: a run's (neurosim/run.py), a live session's, the analyses', a
#: sweep task's; besides them only ``inputs/`` (the copies inputs.json lists) and ``replay/`` (a run)
FILES = frozenset({"network.yaml", "metrics.json", "record.npz", "weights.npz", "trajectory.png", "panorama.png",
                   "sensors.npz", INPUTS, "inputs.jsonl", "weights_start.npz", "basin.json", "basin.png",
                   "field.json", "field.png", "task.json"})


class RunDir:
    """The lock on a run directory, taken by :meth:`acquire` and dropped by :meth:`release`."""

    def __init__(self, path: str | Path, force: bool = False):
        self.path = Path(path)
        self.force = force
        self._fd: int | None = None

    def acquire(self) -> "RunDir":
        """Create the directory and lock it; a NetworkError if it is in use or holds anything (with
        ``force``: anything but an earlier run, whose files are then deleted)."""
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
            raise NetworkError(f"the run directory {self.path} is in use by another run or an analysis of it "
                               "(basin, field, replay); give another --out", WHERE) from None
        self._fd = fd
        try:
            self._clear()
        except BaseException:
            self.release()
            raise
        return self

    def _clear(self) -> None:
        """Refuse a directory that holds anything but an earlier run; with ``force``, delete that run."""
        names = sorted(p.name for p in self.path.iterdir())
        if not names:
            return
        if not is_run(self.path):
            raise NetworkError(f"the run directory {self.path} holds files that are not a neurosim run "
                               f"({_listing(names)}); give another --out (--force clears only an earlier run)",
                               WHERE)
        own, others = run_entries(self.path)
        if others:
            raise NetworkError(f"the run directory {self.path} holds an earlier run and files that are not its "
                               f"own ({_listing([str(p.relative_to(self.path)) for p in others])}); move them "
                               "or give another --out (--force clears only a run's own files)", WHERE)
        if not self.force:
            raise NetworkError(f"the run directory {self.path} already holds a run; give another --out, or "
                               "--force to clear it first", WHERE)
        if self.path.is_symlink():
            raise NetworkError(f"the run directory {self.path} is a symbolic link; --force does not clear "
                               "through one: give the directory it points to as --out", WHERE)
        for p in own:                                   # each directory after its content
            p.rmdir() if p.is_dir() else p.unlink()

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)          # closing drops the flock
            self._fd = None


@contextlib.contextmanager
def reading(run_dir: Path):
    """Hold a shared lock on the run directory ``run_dir`` (if it is one) while an analysis reads it and
    writes its results: a run still under way there (its exclusive lock, :class:`RunDir`) is refused
    with a NetworkError, rather than analysed as an incomplete run, and a run into it is refused meanwhile."""
    try:
        fd = os.open(run_dir, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:                              # not a directory: the analysis says what it is
        yield
        return
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            raise NetworkError("a run is under way in this directory: wait for it to end, or stop it (Ctrl-C "
                               "saves what it has)", Loc(str(run_dir))) from None
        yield
    finally:
        os.close(fd)                             # closing drops the flock


def _listing(names: list[str]) -> str:
    return ", ".join(names[:4]) + (f" and {len(names) - 4} more" if len(names) > 4 else "")


def is_run(path: Path) -> bool:
    """Whether the directory ``path`` holds a neurosim run: a ``network.yaml`` (a file, not a link)
    whose first line is the run's :data:`HEADER`."""
    net = path / "network.yaml"
    if net.is_symlink() or not net.is_file():
        return False
    try:
        with open(net, "rb") as f:
            return f.readline().startswith(HEADER.encode())
    except OSError:
        return False


def _temporary(name: str, own: set[str]) -> bool:
    """Whether ``name`` is the temporary file of one of ``own`` that a write cut by SIGKILL left
    (:mod:`neurosim.fileio`: ``.<name>.<random>.tmp<suffix>``)."""
    m = re.fullmatch(r"\.(.+)\.\w+\.tmp(\.\w+)?", name)
    return m is not None and m.group(1) in own and (m.group(2) or "") == Path(m.group(1)).suffix


def run_entries(path: Path) -> tuple[list[Path], list[Path]]:
    """The entries of the run directory ``path`` that neurosim wrote, each directory after its content
    (what ``--force`` deletes), and the others (what it must not).

    A run's own entries are the :data:`FILES`, the copies ``inputs.json`` lists under ``inputs/`` with
    the directories that hold them, ``replay/`` when it is empty or holds a run (a replay's: its own
    entries), and the temporary files of any of them. A symbolic link is never a run's: neurosim
    writes none.
    """
    own: list[Path] = []
    others: list[Path] = []
    try:
        copies = {path / f["copy"] for files in read_inputs(path).values() for f in files}
    except NetworkError:                       # an unreadable inputs.json: no copy is known
        copies = set()

    def sort(folder: Path, names: set[str], subfolder) -> None:
        for p in sorted(folder.iterdir()):
            if p.is_symlink():
                others.append(p)
            elif p.is_dir() and subfolder(p):
                own.append(p)                  # after its content, which subfolder() sorted
            elif p.is_file() and (p.name in names or _temporary(p.name, names)):
                own.append(p)
            else:
                others.append(p)

    def inputs(folder: Path) -> bool:          # inputs/ and the folders in it: the copies only
        sort(folder, {c.name for c in copies if c.parent == folder}, inputs)
        return True

    def top(folder: Path) -> bool:
        if folder.name == "inputs":
            return inputs(folder)
        if folder.name == "replay" and (is_run(folder) or not any(folder.iterdir())):
            sub_own, sub_others = run_entries(folder)
            own.extend(sub_own)
            others.extend(sub_others)
            return True
        return False

    sort(path, set(FILES), top)
    return own, others


def read_inputs(run_dir: Path) -> dict[str, list[dict]]:
    """The ``inputs.json`` of a run directory, checked: for each device, its files' ``role``, ``copy``
    (a path under ``inputs/``), ``original`` and ``sha256``; empty when there is none (a run directory
    from before it, or devices that read no file). A NetworkError names the file otherwise."""
    path = run_dir / INPUTS
    where = Loc(str(path))
    if not path.exists():
        return {}
    record = _read_json(path)
    if not isinstance(record, dict):
        raise NetworkError(f"expected an object with a list of files per device, got {_json_type(record)}", where)
    for dev, files in record.items():
        if not (isinstance(files, list) and all(
                isinstance(f, dict) and all(isinstance(f.get(k), str) for k in ("role", "copy", "original", "sha256"))
                for f in files)):
            raise NetworkError("expected a list of files, each with the strings role, copy, original and sha256",
                               where, key=dev)
        for f in files:
            parts = PurePosixPath(f["copy"]).parts
            if parts[:1] != ("inputs",) or ".." in parts:
                raise NetworkError(f"the copy {f['copy']!r} is not under the run's inputs/", where, key=dev)
    return record


def read_metrics(run_dir: Path) -> dict | None:
    """The ``metrics.json`` of a run directory; None when it has none (an incomplete run: killed before
    its save ended, docs/reliability.md); a NetworkError naming it when it cannot be read or is not
    an object."""
    path = run_dir / "metrics.json"
    if not path.exists():
        return None
    metrics = _read_json(path)
    if not isinstance(metrics, dict):
        raise NetworkError(f"expected the run's metrics (an object), got {_json_type(metrics)}", Loc(str(path)))
    return metrics


class DuplicateKey(json.JSONDecodeError):
    """A key given twice in a JSON object (``json.loads`` would keep the last)."""

    def __init__(self, key: str, text: str, pos: int):
        super().__init__(f"duplicate key {key!r}", text, pos)
        self.key = key


def _object(s_and_end, strict, scan_once, object_hook, object_pairs_hook, memo=None):
    """json.decoder.JSONObject that refuses a key given twice (DuplicateKey at its second value)."""
    starts = []

    def scan(text, idx):                       # called for each value of this object (not of those in it)
        starts.append(idx)
        return scan_once(text, idx)

    pairs, end = json.decoder.JSONObject(s_and_end, strict, scan, None, list, memo)
    seen = set()
    for (key, _), at in zip(pairs, starts):
        if key in seen:
            raise DuplicateKey(key, s_and_end[0], at)
        seen.add(key)
    return dict(pairs), end


class _Decoder(json.JSONDecoder):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parse_object = _object
        self.scan_once = json.scanner.py_make_scanner(self)   # the C scanner ignores parse_object


def loads(text: str, **kwargs):
    """``json.loads`` that refuses duplicate keys, as YAML files are refused (``**kwargs``: its own)."""
    return json.loads(text, cls=_Decoder, **kwargs)


def _read_json(path: Path):
    """The JSON value in ``path``; a NetworkError naming it (with the line and column of a syntax error)."""
    try:
        return loads(read_input(path).decode("utf-8"))
    except DuplicateKey as exc:
        raise NetworkError(exc.msg, Loc(str(path), exc.lineno, exc.colno), key=exc.key) from None
    except json.JSONDecodeError as exc:
        raise NetworkError(f"not JSON: {exc.msg}", Loc(str(path), exc.lineno, exc.colno)) from None
    except RecursionError:
        raise NetworkError("not a run's JSON: nested too deep", Loc(str(path))) from None
    except (OSError, ValueError) as exc:       # a FIFO, a device, a directory, too big, unreadable, not UTF-8
        raise NetworkError(f"cannot read it: {getattr(exc, 'strerror', None) or exc}", Loc(str(path))) from None


def _json_type(value) -> str:
    return {list: "a list", str: "a string", bool: "a boolean", type(None): "null"}.get(type(value), "a number")


def warn_edited(run_dir: Path) -> None:
    """A warning (stderr) when a run directory's ``network.yaml`` no longer matches the hash on its
    first line (:data:`HEADER`): it was edited since the run, and what reads it reads the edit."""
    try:
        first, _, rest = read_input(run_dir / "network.yaml").decode("utf-8").partition("\n")
    except (OSError, ValueError):
        return                                   # unreadable: the loader says so, at its place
    if not first.startswith(HEADER):
        return
    stated, actual = first[len(HEADER):].strip(), hashlib.sha256(rest.encode()).hexdigest()[:16]
    if stated != actual:
        print(f"warning: {run_dir / 'network.yaml'} was edited since the run (its first line says {stated}, its "
              f"content hashes to {actual}): the edited network is used", file=sys.stderr)


def file_slots(data: dict) -> dict[str, dict]:
    """The mappings of a resolved network whose ``file`` names a file it reads besides its devices',
    by the ``--set`` key of that file: a signal's ``groups.NAME.file`` (also
    ``run.phases.I.set.NAME.file``) and a link's ``links.I.init.file``."""
    slots = {}
    for name, g in (data.get("groups") or {}).items():
        slots[f"groups.{name}.file"] = g
    for i, link in enumerate(data.get("links") or []):
        slots[f"links.{i}.init.file"] = link.get("init") if isinstance(link, dict) else None
    for i, ph in enumerate((data.get("run") or {}).get("phases") or []):
        for name, changes in ((ph.get("set") or {}) if isinstance(ph, dict) else {}).items():
            slots[f"run.phases.{i}.set.{name}.file"] = changes
    return {key: d for key, d in slots.items() if isinstance(d, dict) and isinstance(d.get("file"), str)}


def data_files(data: dict) -> dict[str, str]:
    """``{--set key: path}`` of the files of :func:`file_slots` that exist (the loader names them
    absolutely)."""
    return {key: d["file"] for key, d in file_slots(data).items() if Path(d["file"]).is_file()}


def copy_inputs(out: Path, engine) -> dict:
    """Copy the files the network reads into ``out/inputs/`` and write ``inputs.json`` (hashes,
    originals), when there are any.

    Each device's files go to ``inputs/<device>/``: the world to ``worlds/<name>``, the others
    beside ``worlds/``; the copies are the originals' bytes (a copied world still names its robot
    file as the original did: in a subfolder, absolute). A signal's or a link's file
    (:func:`data_files`) goes to ``inputs/<key>/<name>``, listed under its key (a device name has no
    '.'). :func:`input_overrides` points the network at each copy.
    """
    record = {}

    def copy(src, rel: Path, role: str) -> dict:
        src = Path(src).resolve()
        write_bytes(out / rel / src.name, src.read_bytes())
        return {"role": role, "copy": str(rel / src.name), "original": str(src), "sha256": sha256(out / rel / src.name)}

    for dev, d in engine.devices.items():
        files = [copy(src, Path("inputs") / dev / ("worlds" if role == "world" else ""), role)
                 for role, src in d.files().items()]
        if files:
            record[dev] = files
    for key, src in data_files(engine.spec.data).items():
        record[key] = [copy(src, Path("inputs") / key, "data")]
    if record:
        write_text(out / INPUTS, json.dumps(record, indent=2))
    return record


def input_overrides(run_dir: Path, devices: bool = True) -> list[str]:
    """``--set`` assignments that point a run directory's network at its own copies of its files
    (with ``devices=False``, of its signals' and links' files only: another world is given).

    Warns (stderr) when an original file has changed or gone since the run; refuses a copy whose
    content no longer matches its recorded hash. A run directory from before inputs.json: no change.
    """
    path = run_dir / INPUTS
    sets = []
    names = _devices(run_dir)
    for owner, files in read_inputs(run_dir).items():
        data = "." in owner                   # a signal's or a link's file, by its key (copy_inputs)
        if not (data or devices):
            continue
        if not data and names is not None and owner not in names:
            raise NetworkError(f"the run's network.yaml has no device named {owner!r}", Loc(str(path)), key=owner)
        for f in files:
            copy = run_dir / f["copy"]
            if not copy.is_file() or sha256(copy) != f["sha256"]:
                raise NetworkError(f"the run's copy {f['copy']} is missing or was modified (sha256 differs "
                                   "from inputs.json)", Loc(str(path)), key=owner)
            orig = Path(f["original"])
            what = f"the file of {owner}" if data else f"the {f['role']} file of device {owner!r}"
            if not orig.is_file():
                print(f"warning: {orig} ({what}) is gone; using the run's copy {copy}", file=sys.stderr)
            elif sha256(orig) != f["sha256"]:
                print(f"warning: {orig} ({what}) has changed since the run; using the run's copy {copy}",
                      file=sys.stderr)
            param = owner if data else _file_params(names, owner).get(f["role"])
            if param is not None:
                sets.append(f"{param if data else f'devices.{owner}.{param}'}={json.dumps(str(copy.resolve()))}")
    return sets


def _devices(run_dir: Path) -> dict | None:
    """``{name: type}`` of the devices of a run's network.yaml; None when it cannot be read (loading it
    says why)."""
    try:
        data = load_file(run_dir / "network.yaml")
    except NetworkError:
        return None
    devices = data.get("devices") if isinstance(data, dict) else None
    return {n: (d or {}).get("type") if isinstance(d, dict) else None
            for n, d in devices.items()} if isinstance(devices, dict) else {}


def _file_params(names: dict | None, device: str) -> dict[str, str]:
    """The parameters that name a device's files, by role (:attr:`Device.file_params` of its type)."""
    from neurosim.device import Device
    from neurosim.registry import DEVICE_TYPES, load_builtins
    load_builtins()
    return getattr(DEVICE_TYPES.get((names or {}).get(device)), "file_params", Device.file_params)
