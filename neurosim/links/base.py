"""The interface of a link kind.

A link carries the output of one group to a port of another. It owns its weights (``W``, or
``None`` for a kind without weights) and, when ``learn: true``, the target group's learning rule
changes them. Each tick the engine calls :meth:`Link.forward` with the source output
``(B, *src_shape)`` (read ``delay`` ticks back when the link is delayed); the link stores it as
``pre`` and returns what it delivers, ``(B, *out_shape)``.

A subclass declares ``Params`` (its own options: a subclass of :class:`LinkParams`, the keys
every link has; the default is LinkParams itself) and implements ``build(src_shape, port_shape)`` — check shapes (raise
:class:`~neurosim.errors.ShapeError`), create ``W`` with :meth:`init_weights` and return the
delivered per-sample shape — and ``forward``.

A link is given, when it is built, its own RNG (``rng``, seeded from the network seed and its
ends, for :meth:`init_weights`), its ``name`` and the network file's directory (``base_dir``, for
``init: {file: ...}``); nothing is written on it later.

What a learning group may use (and nothing else):

* ``learnable`` — the link was declared ``learn: true``;
* ``matrix`` — a class attribute: ``W`` is ``(n_target, n_source)`` and the link delivers
  ``W @ x_flat``, so a rule that computes a ΔW from post- and presynaptic activities (lms, hebb,
  lms_vigilance) can learn it;
* ``pre`` — the presynaptic activity ``(B, *src_shape)`` the link read this tick;
* ``W`` — the weights, to read (a decay term, Oja's rule);
* :meth:`apply_delta` — the one way to change the weights, all of them or some columns (see
  :func:`support`). A kind whose weights have a structure to keep (the sparsity mask of
  ``random``) overrides ``_masked``.
"""
from __future__ import annotations

from pathlib import Path
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import model_validator

from neurosim.errors import InitError, ShapeError
from neurosim.fileio import read_npy
from neurosim.limits import check_shape
from neurosim.params import MAX_COUNT, Field, Params, check_rows


#: Largest initial weight (in absolute value): beyond it, a tick's products overflow to infinity.
MAX_WEIGHT = 1e6
_WEIGHT = dict(ge=-MAX_WEIGHT, le=MAX_WEIGHT)


class InitSpec(Params):
    """How a link's weights start: ``init: zeros``, ``init: {dist: normal, std: 0.1}``, or given
    explicitly: ``init: {matrix: [[1, 0], [0, 1]]}`` or ``init: {file: w.npy}`` (a NumPy array,
    relative to the network file's directory). An explicit matrix has exactly the shape of the
    link's weights (one_to_all: ``(n_target, n_source)``). Weights lie within ±:data:`MAX_WEIGHT`."""

    dist: Literal["zeros", "constant", "uniform", "normal"] = Field("constant", description="distribution")
    value: float = Field(1.0, **_WEIGHT, description="constant: the value")
    low: float = Field(0.0, **_WEIGHT, description="uniform: lower bound")
    high: float = Field(1.0, **_WEIGHT, description="uniform: upper bound (>= low)")
    mean: float = Field(0.0, **_WEIGHT, description="normal: mean")
    std: float = Field(0.1, ge=0.0, le=MAX_WEIGHT, description="normal: standard deviation")
    matrix: list[Annotated[float, Field(**_WEIGHT)]] | list[list[Annotated[float, Field(**_WEIGHT)]]] | None = Field(
        None, description="the weights themselves (rows of equal length)")
    file: str | None = Field(None, description="an .npy file holding the weights")

    @model_validator(mode="after")
    def _explicit(self):
        if self.matrix is not None and self.file is not None:
            raise ValueError("init takes a matrix or a file, not both")
        if (self.matrix is not None or self.file is not None) and "dist" in self.model_fields_set:
            raise ValueError("init takes a dist or explicit weights (matrix, file), not both")
        check_rows(self.matrix, "an init matrix")
        if self.low > self.high:
            raise ValueError(f"uniform: low ({self.low:g}) must not be above high ({self.high:g})")
        return self


class LinkParams(Params):
    """Keys every link has."""

    from_: str = Field(..., alias="from", description="source: 'group' (default output) or 'group.output'")
    to: str = Field(..., description="target group")
    port: str | None = Field(None, description="target port (default: the group's first port)")
    kind: str = Field("one_to_one", description="link kind")
    learn: bool = Field(False, description="the target's learning rule may change these weights")
    init: InitSpec | Literal["zeros", "constant", "uniform", "normal"] | None = Field(
        None, description="initial weights: a dist name, or {dist, value, low, high, mean, std}, or "
                          "{matrix: [[...]]} or {file: w.npy} (default: zeros when learnable, else constant 1)")
    delay: int = Field(0, ge=0, le=MAX_COUNT, description="read the source's output from this many ticks earlier")

    model_config = dict(Params.model_config, populate_by_name=True)


class Link:
    """Base class of link kinds (see the module docstring)."""

    type_name: ClassVar[str] = ""
    Params: ClassVar[type[LinkParams]] = LinkParams
    #: ``W`` is (n_target, n_source) and the link delivers ``W @ x_flat`` (see the module docstring).
    matrix: ClassVar[bool] = False

    def __init__(self, spec: LinkParams, options: Params, rng: np.random.Generator, name: str = "",
                 base_dir: str = "."):
        self.spec = spec
        self.p = options
        #: Its own generator (seeded from the network seed and the link's ends), for init_weights.
        self.rng = rng
        #: Its name in weights files and messages (``src.output->dst.port``, ``#k`` when repeated).
        self.name = name
        #: Directory of the network file, for ``init: {file: ...}``.
        self.base_dir = str(base_dir)
        self.W: np.ndarray | None = None
        self.pre: np.ndarray | None = None
        self.out_shape: tuple = ()

    @property
    def learnable(self) -> bool:
        return self.spec.learn

    def build(self, src_shape: tuple, port_shape: tuple | None) -> tuple:
        raise NotImplementedError

    def forward(self, x: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def apply_delta(self, dW: np.ndarray, columns: np.ndarray | slice | None = None) -> None:
        """Change the weights by ``dW``: ``W <- W + dW``, in place (a view of ``W`` a kind keeps,
        such as one_to_all's ``W.T``, follows).

        ``dW`` has the shape of ``W``, or, with ``columns`` (source indices, or a slice), the shape
        of ``W[:, columns]``: only those columns change. A rule whose change is zero outside a
        few columns (an outer product with a one-hot presynaptic activity, see :func:`support`)
        gives only those, the same numbers without the work on the others.

        Raises ``ValueError`` for a link without weights or a ``dW`` of another shape.
        """
        W = self.W
        if W is None:
            raise ValueError(f"the {self.type_name} link {self.name} has no weights to change")
        dW = np.asarray(dW, dtype=float)
        target = W if columns is None else W[:, columns]     # a slice: a view; indices: a copy
        if dW.shape != target.shape:
            raise ValueError(f"a change of shape {dW.shape} for the weights {target.shape} of {self.name}")
        if columns is None:
            W += self._masked(dW)
        elif isinstance(columns, slice):                      # the view changes W in place
            target += self._masked(dW, columns)
        else:
            W[:, columns] = target + self._masked(dW, columns)

    def _masked(self, dW: np.ndarray, columns: np.ndarray | slice | None = None) -> np.ndarray:
        """The part of ``dW`` (of all the weights, or of ``columns``) the link's structure allows
        (all of it, by default)."""
        return dW

    def init_weights(self, shape: tuple) -> np.ndarray:
        """Weights of ``shape`` drawn as ``init`` says, from this link's own RNG (refused above the memory limit)."""
        check_shape(shape, f"its weights {tuple(int(n) for n in shape)}")
        init = self.spec.init
        if init is None:
            init = InitSpec(dist="zeros" if self.spec.learn else "constant")
        elif isinstance(init, str):
            init = InitSpec(dist=init)
        if init.matrix is not None or init.file is not None:
            return self._explicit_weights(init, shape)
        if init.dist == "zeros":
            return np.zeros(shape)
        if init.dist == "constant":
            return np.full(shape, init.value)
        if init.dist == "uniform":
            return self.rng.uniform(init.low, init.high, size=shape)
        return self.rng.normal(init.mean, init.std, size=shape)

    def _explicit_weights(self, init: InitSpec, shape: tuple) -> np.ndarray:
        if init.matrix is not None:
            what, w = "init matrix", np.array(init.matrix, dtype=float)   # rectangular: InitSpec checks it
        else:
            path = Path(self.base_dir) / init.file          # an absolute path stays as it is
            what = f"init file {str(path)!r}"
            try:
                w = read_npy(path)
            except OSError as exc:
                raise InitError(f"cannot read {what}: {exc.strerror or exc}") from None
            except (ValueError, EOFError) as exc:
                raise InitError(f"cannot read {what}: {exc}") from None
            if not np.all(np.isfinite(w)):
                raise InitError(f"{what} holds NaN or infinite values")
        if w.shape != tuple(shape):
            raise InitError(f"{what} has shape {w.shape}; the weights of this link have shape {tuple(shape)}")
        if np.abs(w).max(initial=0.0) > MAX_WEIGHT:
            raise InitError(f"{what} holds weights beyond ±{MAX_WEIGHT:g}")
        return w

    @staticmethod
    def need_port_shape(port_shape, kind: str) -> tuple:
        if port_shape is None:
            raise ShapeError(f"a {kind} link needs a target port with a declared size "
                             "(this port takes whatever its source gives; use one_to_one)")
        return tuple(port_shape)


def check_kind(cls, name: str) -> None:
    """Refuse a link kind that breaks the contract (module docstring) when it is registered: a
    TypeError naming the kind and its class."""
    what = f"link kind {name!r} ({getattr(cls, '__module__', '?')}.{getattr(cls, '__qualname__', cls)!s})"
    if not (isinstance(cls, type) and issubclass(cls, Link)):
        raise TypeError(f"{what}: a link kind is a subclass of neurosim.links.base.Link")
    if not (isinstance(cls.Params, type) and issubclass(cls.Params, LinkParams)):
        raise TypeError(f"{what}: its Params must be a subclass of neurosim.links.base.LinkParams "
                        f"(the keys every link has: from, to, ...; got {cls.Params!r})")
    for method in ("build", "forward"):
        if getattr(cls, method) is getattr(Link, method):
            raise TypeError(f"{what}: it defines no {method}()")


#: A change is given by columns (:meth:`Link.apply_delta`) when at most this fraction of the
#: presynaptic activity is non-zero ...
SPARSE_FRACTION = 0.25
#: ... and the whole change has at least this many entries (below, the few numpy calls the
#: columns take cost more than the arithmetic they save: measured on a 36 x 200 matrix, the
#: columns of a one-hot input take about half the time of the whole product, on 36 x 50 more).
SPARSE_SIZE = 4096


def take_columns(a: np.ndarray, columns: np.ndarray | slice | None) -> np.ndarray:
    """``a`` restricted to ``columns`` of its last axis (all of it for None), as :func:`support`
    gives them."""
    return a if columns is None else a[..., columns]


def _finite(v: np.ndarray) -> bool:
    """``np.isfinite(v).all()``, without the reduction: no byte of the mask is False (0). About
    half its time on the 36 errors of an LMS tick (0.97 against 1.78 µs, a twentieth of the tick)."""
    return b"\x00" not in np.isfinite(v).tobytes()


def support(pre: np.ndarray, post: np.ndarray) -> np.ndarray | slice | None:
    """The columns a change ``post pre^T`` can make non-zero, when few: the indices where ``pre``
    (1-D) is non-zero (a slice when there is one, a winner's), or None for all of them: when more
    than :data:`SPARSE_FRACTION` of ``pre`` is non-zero or the product is small
    (:data:`SPARSE_SIZE`), and when ``post`` is not finite (``inf x 0`` is NaN in every column of
    the whole product).

    In the other columns every term of the product is an exact zero (``x * 0``), and adding it
    leaves a weight as it was, so a rule may compute and apply only these columns.
    """
    if pre.size * post.size < SPARSE_SIZE:
        return None
    cols = pre.nonzero()[0]
    if len(cols) > SPARSE_FRACTION * pre.size or not _finite(post):
        return None
    if len(cols) == 1:
        j = int(cols[0])
        return slice(j, j + 1)
    return cols
