"""How much memory a network may take (docs/reliability.md).

A size of 10⁹ in a network file must not reach numpy and die with a MemoryError: the engine
refuses, with the place in the file, any network whose arrays (group outputs for the batch, link
weights, group state, delay buffers: :func:`footprint`) add up to more than :func:`memory_limit`. The limit is
``NEUROSIM_MAX_MEMORY`` (bytes, or a number with ``K``, ``M``, ``G`` or ``T``), which
``neurosim --max-memory`` sets; the default is 4 GB.
"""
from __future__ import annotations

import contextlib
import math
import os
import re
import sys

import numpy as np

from neurosim.errors import Loc, NetworkError, ShapeError

ENV = "NEUROSIM_MAX_MEMORY"
DEFAULT = 4 * 1024 ** 3
_UNITS = {"": 1, "K": 1024, "M": 1024 ** 2, "G": 1024 ** 3, "T": 1024 ** 4}
#: The largest size taken (2^62 bytes, 4194304T): the address-space cap set from it must fit the system's 63 bits
MAX = 2 ** 62


def parse_size(text: str) -> int:
    """``'512M'`` -> 536870912; a ValueError for anything that is not a positive size up to :data:`MAX`."""
    m = re.fullmatch(r"\s*([0-9]+(?:\.[0-9]*)?)\s*([KMGT]?)B?\s*", str(text), flags=re.IGNORECASE)
    if not m:
        raise ValueError(f"not a size: {text!r} (e.g. 2G, 512M, 1000000)")
    value = float(m.group(1)) * _UNITS[m.group(2).upper()]
    if not math.isfinite(value) or value < 1:
        raise ValueError(f"not a size: {text!r}")
    if value > MAX:
        raise ValueError(f"{text!r} is more than this system can address (at most {MAX // _UNITS['T']}T)")
    return int(value)


def memory_limit() -> int:
    """The limit in bytes: ``NEUROSIM_MAX_MEMORY`` or 4 GB; a NetworkError (at the variable's
    name) for a value that is not a size, as ``--max-memory`` refuses it."""
    text = os.environ.get(ENV)
    if text is None:
        return DEFAULT
    try:
        return parse_size(text)
    except ValueError as exc:
        raise NetworkError(str(exc), Loc(ENV)) from None


def human(nbytes: float) -> str:
    """``1536`` -> ``'1.5 KB'``."""
    for unit in ("B", "KB", "MB", "GB", "TB"):
        if nbytes < 1024 or unit == "TB":
            return f"{nbytes:.0f} B" if unit == "B" else f"{nbytes:.1f} {unit}"
        nbytes /= 1024
    return f"{nbytes:.1f} PB"


def check_bytes(nbytes: float, what: str) -> None:
    """A ShapeError when ``nbytes`` is over the limit (the caller adds the place in the file)."""
    limit = memory_limit()
    if nbytes > limit:
        raise ShapeError(f"{what} would take {human(nbytes)}, more than the limit of {human(limit)} "
                         f"(raise it with --max-memory or {ENV})")


def check_shape(shape: tuple, what: str, itemsize: int = 8) -> None:
    """:func:`check_bytes` for an array of ``shape`` (before it is allocated)."""
    check_bytes(float(np.prod([float(n) for n in shape])) * itemsize, what)


def _held(obj) -> int:
    """Bytes of the numpy arrays an object holds as attributes (in dicts and lists of them too), without copying."""
    total, seen = 0, set()
    stack = list(vars(obj).values())
    while stack:
        v = stack.pop()
        if isinstance(v, np.ndarray):
            if id(v) not in seen and v.base is None:
                seen.add(id(v))
                total += v.nbytes
        elif isinstance(v, dict):
            stack.extend(v.values())
        elif isinstance(v, (list, tuple)) and len(v) < 10000:
            stack.extend(v)
    return total


#: Bytes a small array takes besides its data (its header, and its place in a delay's deque).
ARRAY_OVERHEAD = sys.getsizeof(np.zeros(0)) + 8


def delay_buffers(engine) -> dict[str, int]:
    """Bytes of the delay ring buffers of an engine whose shapes are known: a delay of k ticks holds
    k arrays of its source's output for the batch, one buffer for each (source, output, delay),
    counted at the first link that has it (``link:<index>``)."""
    sizes: dict[str, int] = {}
    seen = set()
    for ls in engine.spec.links:
        key = (ls.src, ls.output, ls.params.delay)
        if ls.params.delay and key not in seen:
            seen.add(key)
            shape = engine.groups[ls.src].shapes[ls.output]
            per_tick = 8.0 * engine.batch * float(np.prod([float(n) for n in shape])) + ARRAY_OVERHEAD
            sizes[f"link:{ls.index}"] = int(min(per_tick * ls.params.delay, 2.0 ** 62))
    return sizes


def footprint(engine) -> dict[str, int]:
    """Bytes held by each group (outputs for the batch and state) and each link (weights and the
    delay buffer it reads, :func:`delay_buffers`) of a built engine."""
    sizes: dict[str, int] = {}
    for name, g in engine.groups.items():
        sizes[f"group:{name}"] = _held(g)
    delays = delay_buffers(engine)
    for ls, link in zip(engine.spec.links, engine.links):
        weights = int(link.W.nbytes) if link.W is not None else 0
        sizes[f"link:{ls.index}"] = weights + delays.get(f"link:{ls.index}", 0)
    return sizes


@contextlib.contextmanager
def allocation_guard():
    """Within this block, allocations beyond the limit fail at once with a MemoryError.

    The process's address space is capped (``RLIMIT_AS``) at what it uses now plus the limit, so
    that a group allocating its state for an absurd size fails fast instead of filling the memory;
    where that is not possible (not Linux, or already capped lower) the block runs unguarded.
    """
    try:
        import resource
        with open("/proc/self/statm") as f:
            used = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        cap = used + memory_limit()
        if (soft != resource.RLIM_INFINITY and soft <= cap) or (hard != resource.RLIM_INFINITY and hard < cap):
            raise ValueError("already capped")
        resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    except (ImportError, OSError, ValueError, OverflowError):
        yield
        return
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def explain(exc: BaseException) -> str:
    """The message of a ShapeError, or of a MemoryError with the limit and how to raise it."""
    if isinstance(exc, MemoryError):
        return (f"{exc or 'out of memory'} (the memory limit is {human(memory_limit())}; raise it with "
                f"--max-memory or {ENV})")
    return str(exc)
