"""Generic groups: constant, neurons (weighted sum through a transfer function), leaky_integrator,
signal, wta."""
from __future__ import annotations

import functools
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import model_validator

from neurosim.errors import ShapeError
from neurosim.fileio import read_data, read_npy
from neurosim.group import NO_LEARNING, Group, GroupParams, Port
from neurosim.params import MAX_COUNT, Field
from neurosim.registry import group_type


@group_type("constant")
class Constant(Group):
    """A constant output: ``value`` (a number, broadcast to ``size``, or a list)."""

    class Params(GroupParams):
        value: float | Annotated[list[float], Field(min_length=1)] = Field(
            0.0, description="the value (a number or a non-empty list)")
        size: int = Field(1, ge=1, le=MAX_COUNT, description="number of neurons when value is a number")

    outputs = ("out",)
    shape_params = ("size",)
    inert_params = {"learning": NO_LEARNING, "every": "the output never changes between runs",
                    "phase": "the output never changes between runs"}

    def output_shapes(self, inputs):
        v = self.p.value
        return {"out": (len(v),) if isinstance(v, list) else (self.p.size,)}

    def reset(self, batch):
        super().reset(batch)
        self.params_changed(frozenset({"value"}), 0)

    def params_changed(self, keys, tick):
        if "value" in keys:
            self.out["out"] = np.broadcast_to(np.asarray(self.p.value, float), (self.batch, *self.shapes["out"])).copy()

    def update(self, x):
        pass


def summed_shape(shapes: list) -> tuple | None:
    """The shape of a port whose links are summed: the one shape they all deliver (None while one
    is not known yet)."""
    if any(s is None for s in shapes):
        return None
    if len(set(shapes)) > 1:
        raise ShapeError("the links summed into one port must all deliver the same shape")
    return shapes[0]


@group_type("leaky_integrator")
class LeakyIntegrator(Group):
    """A trace of its input: ``out(t) = decay * out(t') + (1 - decay) * input(t)``, t' its last run.

    The group's own clock (``every``) sets what one step is: with ``every: 2`` it integrates one
    input every two ticks. ``decay`` 0 copies the input; the output starts at 0 (a step input
    reaches ``1 - decay^n`` after n runs). Any input shape; several links are summed.
    """

    class Params(GroupParams):
        decay: float = Field(0.5, ge=0.0, lt=1.0, description="fraction of the previous output kept per run")

    ports = {"input": Port("input", multiple=True, doc="the signal to integrate (any shape)")}
    outputs = ("out",)

    def output_shapes(self, inputs):
        shape = summed_shape(inputs["input"])
        return None if shape is None else {"out": shape}

    def update(self, x):
        a = self.p.decay
        self.out["out"] = a * self.out["out"] + (1.0 - a) * x["input"]


TRANSFER = {
    "linear": lambda u, p: u,
    "threshold": lambda u, p: (u > p.threshold).astype(float),
    "sigmoid": lambda u, p: 1.0 / (1.0 + np.exp(-p.slope * (u - p.threshold))),
    "tanh": lambda u, p: np.tanh(u) if p.slope == 1.0 else np.tanh(p.slope * u),
    "relu": lambda u, p: np.maximum(u - p.threshold, 0.0),
}


@group_type("neurons")
class Neurons(Group):
    """``out = f(input + bias)``: the weighted sum of the input links through a transfer function.

    f is one of linear (u), threshold (1 if u > threshold), sigmoid (1/(1+exp(-slope (u-threshold)))),
    tanh (tanh(slope u)) and relu (max(u - threshold, 0)). With no input link, u = bias.
    """

    class Params(GroupParams):
        size: int = Field(1, ge=1, le=MAX_COUNT, description="number of neurons")
        transfer: Literal["linear", "threshold", "sigmoid", "tanh", "relu"] = Field("linear", description="f")
        threshold: float = Field(0.0, description="threshold of threshold/sigmoid/relu")
        slope: float = Field(1.0, description="slope of sigmoid/tanh")
        bias: float = Field(0.0, description="added to the input")

    ports = {"input": Port("input", required=False, multiple=True, doc="summed inputs")}
    outputs = ("out",)
    shape_params = ("size",)

    def port_shape(self, port):
        return (self.p.size,)

    def output_shapes(self, inputs):
        return {"out": (self.p.size,)}

    def reset(self, batch):
        super().reset(batch)
        self.params_changed(frozenset({"transfer"}), 0)

    def params_changed(self, keys, tick):
        p = self.p
        if p.transfer == "linear":
            f = None
        elif p.transfer == "tanh" and p.slope == 1.0:
            f = np.tanh
        else:
            f = functools.partial(TRANSFER[p.transfer], p=p)
        bias = p.bias
        if not bias:
            self._f = f or (lambda u: u)
        else:
            self._f = (lambda u: u + bias) if f is None else (lambda u: f(u + bias))

    def update(self, x):
        u = x.get("input")
        self.out["out"] = self._f(self.zeros((self.p.size,)) if u is None else u)


def _phi(t, period):
    return (t % period) / period


WAVEFORMS = {  # w(t, period); out = offset + amplitude * w
    "sine": lambda t, T: np.sin(2 * np.pi * _phi(t, T)),
    "square": lambda t, T: 1.0 if _phi(t, T) < 0.5 else -1.0,
    "triangle": lambda t, T: 1.0 - abs(2.0 - 4.0 * _phi(t + T / 4, T)),  # in phase with the sine
    "sawtooth": lambda t, T: _phi(t, T),
    "ramp": lambda t, T: t / T,
    "step": lambda t, T: 1.0,
    "pulse": lambda t, T: 1.0,
}


def _csv_rows(text: str) -> np.ndarray:
    """The rows of a signal's CSV ``text`` (``#`` comments and blank lines skipped, an optional
    header line), ``(T, n)``; a ValueError naming the first line that is not comma-separated numbers."""
    rows = [(n, r) for n, r in enumerate(text.splitlines(), 1) if r.strip() and not r.lstrip().startswith("#")]
    header = rows[:1] if rows and not _is_numbers(rows[0][1]) else []
    rows = rows[len(header):]
    for n, r in rows:
        if not _is_numbers(r):
            raise ValueError(f"line {n} is not comma-separated numbers: {r[:100]!r}")
        if r.count(",") != rows[0][1].count(","):
            raise ValueError(f"line {n} has {r.count(',') + 1} values, line {rows[0][0]} has "
                             f"{rows[0][1].count(',') + 1}: every row has as many")
    if not rows:
        raise ValueError("it has no rows of numbers" + (
            f" (its one line, {header[0][1][:100]!r}, is read as a header; values are separated by commas)"
            if header else ""))
    return np.loadtxt([r.replace("_", "") for _, r in rows], delimiter=",", ndmin=2)  # NumPy reads no 1_000


def _is_numbers(row: str) -> bool:
    """Whether ``row`` is comma-separated numbers as Python reads them, in ASCII (``1_000`` is one)."""
    if not row.isascii():
        return False
    try:
        [float(v) for v in row.split(",")]
    except ValueError:
        return False
    return True


@group_type("signal")
class Signal(Group):
    """A time series: rows of a ``file`` (CSV or NPY) or a named ``waveform`` (periodic, a step or
    a pulse), one per tick.

    For a waveform, with t the engine tick of the update (``phase + n * every`` on the n-th) and
    ``phi = (t mod period) / period``, ``out = offset + amplitude * w`` where w is
    ``sin(2 pi phi)`` (sine); ``+1`` for ``phi < 1/2`` else ``-1`` (square); the triangle in
    phase with the sine (0, up to 1 at ``phi = 1/4``, down to -1 at ``3/4``, back to 0);
    ``phi`` (sawtooth, from 0 up to 1 then back to 0); ``t / period`` (ramp, never wraps);
    ``1`` (step and pulse). The value is repeated on ``size`` neurons.

    A waveform is on from tick ``start`` for ``duration`` ticks (default: for ever; a pulse lasts
    1 tick unless ``duration`` says otherwise): inside that window t counts from ``start`` (the
    phase is ``(t - start) mod period``), outside it ``w = 0`` (``out = offset``). So ``waveform:
    step, start: 50, amplitude: 2`` is 0 before tick 50 and 2 from tick 50 on, ``waveform: pulse,
    start: 50, duration: 10`` is 1 on ticks 50 .. 59 only, and a sine with ``start: 100`` begins
    at phase 0 on tick 100.

    A file gives row n on the n-th update: a CSV (comma-separated, ``#`` comments, an optional
    header line) or an NPY array ``(T,)`` or ``(T, *shape)``; after the last row it starts again
    (``loop``) or holds the last row. A relative path is relative to the network file's directory
    (``base_dir``, set by the engine).
    """

    class Params(GroupParams):
        file: str | None = Field(None, description="CSV or NPY file, one row per tick")
        loop: bool = Field(False, description="file: start again after the last row (else hold it)")
        waveform: Literal["sine", "square", "triangle", "sawtooth", "ramp", "step", "pulse"] | None = Field(
            None, description="a generated waveform instead of a file")
        start: int = Field(0, ge=0, le=MAX_COUNT, description="waveform: the tick it starts on (offset alone before)")
        duration: int | None = Field(None, ge=1, le=MAX_COUNT,
                                     description="waveform: ticks it lasts from start (default: for "
                                                 "ever; pulse: 1)")
        period: float = Field(100.0, gt=0.0, le=MAX_COUNT, description="waveform period in ticks")
        amplitude: float = Field(1.0, description="waveform amplitude")
        offset: float = Field(0.0, description="added to the waveform")
        size: int = Field(1, ge=1, le=MAX_COUNT, description="waveform: number of neurons (all carry the value)")

        @model_validator(mode="after")
        def _one_source(self):
            if (self.file is None) == (self.waveform is None):
                raise ValueError("a signal needs exactly one of 'file' and 'waveform'")
            if self.file is not None and (self.start or self.duration is not None):
                raise ValueError("start and duration apply to a waveform, not to a file")
            return self

    outputs = ("out",)
    shape_params = ("size",)

    def _load(self, file: str) -> np.ndarray:
        """The rows of ``file`` (read once per file name)."""
        cache = self.__dict__.setdefault("_files", {})
        if file not in cache:
            cache[file] = self._read(file)
        return cache[file]

    def _read(self, file: str) -> np.ndarray:
        path = Path(self.base_dir) / file  # an absolute file stays as it is
        try:
            if path.suffix.lower() == ".npy":
                data = read_npy(path)
            else:
                data = _csv_rows(read_data(path).decode("utf-8-sig"))
        except OSError as exc:
            raise ShapeError(f"cannot read signal file {str(path)!r}: {exc.strerror or exc}") from None
        except (ValueError, EOFError) as exc:
            raise ShapeError(f"cannot read signal file {str(path)!r}: {exc}") from None
        if data.ndim == 0:
            raise ShapeError(f"signal file {str(path)!r} holds a single number (a 0-d array), not rows: "
                             "save a (T,) or (T, *shape) array, one row per tick")
        if not np.all(np.isfinite(data)):
            raise ShapeError(f"signal file {str(path)!r} holds NaN or infinite values")
        if data.ndim == 1:
            data = data[:, None]
        if len(data) == 0:
            raise ShapeError(f"signal file {str(path)!r} has no rows")
        if data[0].size == 0:
            raise ShapeError(f"signal file {str(path)!r} has rows of no values (shape {data.shape})")
        data = data[:, None]            # (T, 1, *shape): row n is a batch-1 output, as a view
        data.flags.writeable = False    # so an output written in place raises, not corrupts the file
        return data

    def output_shapes(self, inputs):
        if self.p.file is None:
            return {"out": (self.p.size,)}
        return {"out": self._load(self.p.file).shape[2:]}

    def reset(self, batch):
        super().reset(batch)
        self._n = 0
        self._tick = self.p.phase           # the engine tick of the next update
        self._data = None if self.p.file is None else self._load(self.p.file)

    def params_changed(self, keys, tick):
        if "file" in keys:
            self._data = None if self.p.file is None else self._load(self.p.file)
        if keys & {"every", "phase"}:       # the next tick this group runs on, from now
            p = self.p
            self._tick = tick + (p.phase - tick) % p.every

    def update(self, x):
        p = self.p
        n, self._n = self._n, self._n + 1
        if p.file is not None:
            data = self._data
            row = data[n % len(data)] if p.loop else data[min(n, len(data) - 1)]   # (1, *shape)
            self.out["out"] = row if self.batch == 1 else np.repeat(row, self.batch, axis=0)
            return
        tick, self._tick = self._tick, self._tick + p.every     # the engine tick of this update
        t = tick - p.start                                          # from start
        duration = 1 if p.duration is None and p.waveform == "pulse" else p.duration
        on = t >= 0 and (duration is None or t < duration)
        w = WAVEFORMS[p.waveform](t, p.period) if on else 0.0
        self.out["out"] = np.full((self.batch, p.size), p.offset + p.amplitude * w)


@group_type("wta")
class WTA(Group):
    """Winner-take-all: ``out_i = 1`` (or ``x_i`` with ``keep_values``) for the ``k`` largest
    inputs, 0 elsewhere; ties go to the lowest (flat) index. There is always a winner, even
    when every input is 0."""

    class Params(GroupParams):
        k: int = Field(1, ge=1, le=MAX_COUNT, description="number of winners")
        keep_values: bool = Field(False, description="output the winners' values instead of 1")

    ports = {"input": Port("input", multiple=True, doc="competing activities (any shape)")}
    outputs = ("out",)

    def output_shapes(self, inputs):
        shape = summed_shape(inputs["input"])
        if shape is None:
            return None
        n = int(np.prod(shape))
        if self.p.k > n:
            raise ShapeError(f"k = {self.p.k} winners among {n} neurons")
        return {"out": shape}

    def update(self, x):
        u = x["input"]
        b = u.shape[0]
        flat = u.reshape(b, -1)
        if self.p.k == 1:
            idx = flat.argmax(axis=1)[:, None]
        else:
            idx = np.argsort(-flat, axis=1, kind="stable")[:, :self.p.k]
        out = np.zeros_like(flat)
        np.put_along_axis(out, idx, np.take_along_axis(flat, idx, axis=1) if self.p.keep_values else 1.0, axis=1)
        self.out["out"] = out.reshape(u.shape)
