"""Weights files (``weights.npz``): reading them safely and saying what they were trained on.

A weights file holds :meth:`Engine.state_dict` (numeric arrays) and ``meta:`` strings: the
network's name and hash, for each device the SHA-256 of the files it read (its world, its robot),
the SHA-256 of each signal's and link's file (``meta:file:<key>``) and a hash of its layout (its summary: size, landmarks, objects, route). :func:`read` refuses, with a NetworkError naming the file, anything that is
not such an archive (truncated, a bad CRC, a ``.npy``, pickled objects, strings or NaN where
numbers belong); :func:`mismatches` lists what differs from the network it is loaded into, for a
warning (the shapes are checked by :meth:`Engine.load_state_dict`).
"""
from __future__ import annotations

import copy
import hashlib
import io
import json
import zipfile
from pathlib import Path

import numpy as np

from neurosim.device import Device
from neurosim.errors import Loc, NetworkError, ShapeError
from neurosim.fileio import read_data, sha256
from neurosim.limits import check_bytes
from neurosim.rundir import data_files, file_slots


def network_hash(spec) -> str:
    """Hash of the resolved network without what a run may change freely (its seed, where its
    devices' (:attr:`~neurosim.device.Device.file_params`), signals' and links' files are: their contents are hashed apart, see
    :func:`provenance`; its devices' :attr:`~neurosim.device.Device.execution_params`)."""
    from neurosim.registry import DEVICE_TYPES, load_builtins
    load_builtins()
    data = copy.deepcopy({k: v for k, v in spec.data.items() if k != "seed"})
    for slot in file_slots(data).values():
        slot["file"] = "<file>"

    def free(d) -> set:
        cls = DEVICE_TYPES.get((d or {}).get("type"))
        return {*getattr(cls, "file_params", Device.file_params).values(), *getattr(cls, "execution_params", ())}
    data["devices"] = {n: {k: v for k, v in (d or {}).items() if k not in free(d)}
                       for n, d in (data.get("devices") or {}).items()}
    return hashlib.sha256(repr(data).encode()).hexdigest()[:16]


def device_files(engine) -> dict[str, dict[str, Path]]:
    """``{device: {name: path}}`` of the files each device read (:meth:`Device.files`)."""
    return {name: dict(dev.files()) for name, dev in engine.devices.items()}


def provenance(engine) -> dict[str, np.ndarray]:
    """The ``meta:`` entries saved with the weights: network name and hash, each device's files and hashes."""
    meta = {"meta:network": np.array(engine.spec.name), "meta:network_hash": np.array(network_hash(engine.spec))}
    for key, path in data_files(engine.spec.data).items():
        meta[f"meta:file:{key}"] = np.array(sha256(path))
    for dev, files in device_files(engine).items():
        for name, path in files.items():
            meta[f"meta:device:{dev}:{name}"] = np.array(sha256(path))
    for dev, d in engine.devices.items():
        meta[f"meta:device:{dev}:layout"] = np.array(layout_hash(d))
    return meta


def layout_hash(device) -> str:
    """Hash of what a device's world looks like to a network (its summary: size, landmarks, objects, route)."""
    return hashlib.sha256(json.dumps(device.summary(), sort_keys=True, default=str).encode()).hexdigest()[:16]


def read(path: str | Path) -> dict[str, np.ndarray]:
    """The arrays of a weights file, checked: a NetworkError (file named) for anything else."""
    path = Path(path)
    where = Loc(str(path))
    try:
        f = np.load(io.BytesIO(read_data(path)), allow_pickle=False)
    except OSError as exc:
        raise NetworkError(f"cannot read weights: {exc.strerror or exc}", where) from None
    except (ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise NetworkError(f"cannot read weights (truncated or corrupt?): {exc}", where) from None
    if not isinstance(f, np.lib.npyio.NpzFile):
        raise NetworkError("not a weights file: a single .npy array, expected an .npz archive "
                           "(as `neurosim run` writes weights.npz)", where)
    try:
        with f:
            check_bytes(sum(i.file_size for i in f.zip.infolist()), "reading this weights file")
            state = {k: f[k] for k in f.files}
    except ShapeError as exc:
        raise NetworkError(str(exc), where) from None
    except (OSError, ValueError, EOFError, MemoryError, zipfile.BadZipFile, KeyError) as exc:
        raise NetworkError(f"cannot read weights (truncated or corrupt?): {exc}", where) from None
    for key, arr in state.items():
        if key.startswith("meta:"):
            if arr.dtype.kind != "U":
                raise NetworkError("a meta: entry must be a string", where, key=key)
        elif arr.dtype.kind not in "biuf":
            raise NetworkError(f"weights must be numbers, got dtype {arr.dtype}", where, key=key)
        elif arr.dtype.kind == "f" and not _finite_as_float64(arr):
            raise NetworkError("weights hold NaN or infinite values (as 64-bit floats, which the network uses)",
                               where, key=key)
    return state


def _finite_as_float64(arr: np.ndarray) -> bool:
    """Whether ``arr`` is finite once converted to float64, as it is loaded (a long double of 1e4000
    is finite, and infinite once converted)."""
    with np.errstate(over="ignore"):
        return bool(np.all(np.isfinite(arr.astype(np.float64))))


def mismatches(state: dict[str, np.ndarray], engine) -> list[str]:
    """What the weights were trained on that differs from ``engine`` (empty when all agree or unknown)."""
    out = []
    saved = state.get("meta:network_hash")
    if saved is not None and str(saved) != network_hash(engine.spec):
        out.append(f"they were trained with another network file ({state.get('meta:network', '?')}, "
                   f"hash {saved}; this one {network_hash(engine.spec)})")
    for key, path in data_files(engine.spec.data).items():
        saved = state.get(f"meta:file:{key}")
        if saved is not None and str(saved) != sha256(path):
            out.append(f"they were trained with another {key} (sha256 {str(saved)[:12]}; {path} has "
                       f"{sha256(path)[:12]})")
    for dev, files in device_files(engine).items():
        layout = state.get(f"meta:device:{dev}:layout")
        same_layout = layout is not None and str(layout) == layout_hash(engine.devices[dev])
        for name, p in files.items():
            key = f"meta:device:{dev}:{name}"
            if key in state and str(state[key]) != sha256(p):
                what = ("the same layout (size, landmarks, objects, route)" if same_layout and name == "world"
                        else "the same shapes, another world")
                out.append(f"device {dev!r}: they were trained on another {name} file (sha256 {str(state[key])[:12]}; "
                           f"{p} has {sha256(p)[:12]}): {what}")
    return out
