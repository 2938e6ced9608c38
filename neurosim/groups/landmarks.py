"""The *what* and the *where* of a local view (paper Sec. II, Fig. 1).

Each local view (``log_polar_views``) is recognised as a landmark, recruited one shot under a
vigilance (``landmarks``: the *what*); its azimuth in the compass-referenced panorama is coded
on a population of neurons (``azimuth_code``: the *where*), and its elevation too
(``elevation_code``: the paper's constellation is of "triplets landmark-azimuth-elevation"). The
panorama convention is the one of :mod:`neurosim.groups.vision`.
"""
from __future__ import annotations

import math

import numpy as np
from pydantic import model_validator

from neurosim.errors import ShapeError
from neurosim.group import Group, GroupParams, Port
from neurosim.groups.angles import encode
from neurosim.groups.vision import port_shape_of
from neurosim.params import MAX_COUNT, MAX_PIXELS, MAX_SPAN, Field
from neurosim.registry import group_type
from neurosim.wrap import wrap360


def per_point_shape(inputs: dict, port: str) -> tuple | None:
    """The (N,) shape delivered to ``port`` (one value a point of interest), ``valid`` checked against it."""
    shape, valid = port_shape_of(inputs, port, ndim=1), port_shape_of(inputs, "valid")
    if shape is not None and valid and valid != shape:
        raise ShapeError(f"valid must be {shape} like the {port}, got {valid}")
    return shape


def panorama_shape(group: Group, needs: str, params: str) -> tuple[int, int]:
    """(H, W) of the ``panorama`` sensor of ``group``'s device; ``needs`` and ``params`` word the error."""
    sensor = group.device.sensors().get("panorama") if group.device is not None else None
    if sensor is None:
        raise ShapeError(f"{needs}: give it `device: <name>` (the device with the panorama sensor) or {params}")
    return int(sensor.shape[0]), int(sensor.shape[1])


@group_type("landmarks")
class Landmarks(Group):
    """Landmark recognition, the *what* of the visual system (paper Sec. II, Fig. 1 and 2).

    M = ``capacity`` landmark neurons, each storing a prototype local view ``w_j`` (unit norm).
    The activity of neuron j for view k is its match ``a_kj = [<v_k, w_j> / |v_k|]^+`` (cosine,
    negatives clamped to 0), 0 for neurons not yet recruited; with ``winner_only`` each row keeps
    only its best match (landmark recognition by competition). "The one-shot learning of
    landmarks ... is triggered by a vigilance signal" (Fig. 2): while learning is on (batch 1),
    each valid view whose best match is below ``vigilance`` recruits a new neuron storing it, in
    the update itself so that the landmark is recognised (match 1) in the same tick, before the
    place cells read it. Views of one tick are recruited in order, and a view close (>=
    ``vigilance``) to one just recruited is not stored twice. Recruitment stops at capacity.

    Outputs ``activity`` ``(N, M)`` and ``count`` ``(1,)``. Views that are all zero or marked
    invalid (``valid`` <= 0.5) give zero rows and are never learned.
    """

    class Params(GroupParams):
        capacity: int = Field(200, ge=1, le=MAX_COUNT, description="M: number of landmark neurons")
        vigilance: float = Field(0.85, ge=0, le=1, description="a view matching no landmark this well is learned")
        winner_only: bool = Field(True, description="each row keeps only its best match (false: all matches)")

    ports = {"views": Port("input", doc="local views (N, D)"),
             "valid": Port("input", required=False, doc="(N,) 1 for real views, 0 for missing points")}
    outputs = ("activity", "count")
    shape_params = ("capacity",)
    inert_params = {}
    _protos: np.ndarray | None = None
    _count = 0

    def output_shapes(self, inputs):
        views, valid = port_shape_of(inputs, "views", ndim=2), port_shape_of(inputs, "valid")
        if views is None:
            return None
        if valid and valid != views[:1]:
            raise ShapeError(f"valid must be ({views[0]},) like the views, got {valid}")
        if self._protos is None or self._protos.shape[1] != views[1]:
            self._protos, self._count = np.zeros((self.p.capacity, views[1])), 0
        return {"activity": (views[0], self.p.capacity), "count": (1,)}

    def _unit(self, x):
        v = x["views"]
        norm = np.linalg.norm(v, axis=-1, keepdims=True)
        ok = norm[..., 0] > 1e-9
        if "valid" in x:
            ok &= x["valid"] > 0.5
        return np.divide(v, norm, out=np.zeros_like(v, dtype=float), where=ok[..., None]), ok

    def recruit(self, u: np.ndarray, ok: np.ndarray) -> None:
        """One-shot learning of the views ``u`` (N, D unit) matching no landmark above vigilance."""
        start = self._count
        best = (u @ self._protos[:start].T).max(axis=1, initial=0.0)
        for k in np.flatnonzero(ok & (best < self.p.vigilance)):
            if self._count >= self.p.capacity:
                break
            if (self._protos[start:self._count] @ u[k]).max(initial=0.0) < self.p.vigilance:
                self._protos[self._count] = u[k]
                self._count += 1

    def update(self, x):
        u, ok = self._unit(x)
        if self.learning_on and self.batch == 1:
            self.recruit(u[0], ok[0])
        act = np.zeros((self.batch, *self.shapes["activity"]))
        act[..., :self._count] = np.maximum(u @ self._protos[:self._count].T, 0.0)
        if self.p.winner_only and self._count:
            win = act.argmax(axis=-1)[..., None]
            act = np.where(np.arange(act.shape[-1]) == win, act, 0.0)
        self.out["activity"] = act
        self.out["count"] = np.full((self.batch, 1), float(self._count))

    def state_dict(self):
        return {"prototypes": self._protos.copy(), "count": np.array([self._count])}

    def load_state_dict(self, state):
        protos, count = np.asarray(state["prototypes"], float), int(np.asarray(state["count"]).ravel()[0])
        if protos.shape[0] != self.p.capacity or (self._protos is not None and protos.shape != self._protos.shape):
            want = (self.p.capacity, "D") if self._protos is None else self._protos.shape
            raise ValueError(f"landmark prototypes have shape {protos.shape}, expected {want}")
        if not 0 <= count <= self.p.capacity:
            raise ValueError(f"landmark count {count} outside [0, {self.p.capacity}]")
        self._protos, self._count = protos.copy(), count


@group_type("azimuth_code")
class AzimuthCode(Group):
    """The *where* of the visual system: the absolute azimuth of each point of interest (Fig. 1).

    Azimuth of a point in column c of a panorama W columns wide (``width``, by default the
    width of the ``panorama`` sensor of the group's ``device``), with compass heading h:
    ``phi = h + (c + 0.5) 360 / W - 180`` degrees (mod 360; the panorama convention of the module
    docstring), coded on ``size`` = A neurons by a circular Gaussian: neuron a prefers
    ``a 360 / A`` and fires ``exp(-d^2 / (2 sigma^2))``, d the wrapped difference
    (:func:`neurosim.groups.angles.encode`). Being compass-referenced, the code does not change
    when the robot turns on the spot.

    Outputs ``where`` ``(N, A)`` (zero rows for missing points: negative column or ``valid``
    <= 0.5) and ``azimuth`` ``(N,)`` phi in [0, 360) degrees (-1 for missing points).
    """

    class Params(GroupParams):
        size: int = Field(36, ge=1, le=MAX_COUNT,
                          description="A: number of azimuth neurons (neuron a prefers a 360/A degrees)")
        sigma: float = Field(20.0, gt=0, le=MAX_SPAN,
                             description="width of the circular Gaussian (degrees), as landmark_percepts")
        width: int | None = Field(None, ge=1, le=MAX_PIXELS,
                                  description="W: width of the panorama the columns come from "
                                              "(pixels; default: the width of the device's panorama)")

    ports = {"columns": Port("input", doc="(N,) panorama column of each point, -1 when missing"),
             "heading": Port("input", doc="(1,) compass heading (degrees)"),
             "valid": Port("input", required=False, doc="(N,) 1 for real points")}
    outputs = ("where", "azimuth")
    shape_params = ("size",)

    def port_shape(self, port):
        return (1,) if port == "heading" else None

    def output_shapes(self, inputs):
        cols = per_point_shape(inputs, "columns")
        if cols is None:
            return None
        self._width = self.p.width or panorama_shape(self, "azimuth_code needs the panorama's width", "`width`")[1]
        return {"where": (cols[0], self.p.size), "azimuth": cols}

    def update(self, x):
        c = x["columns"]
        ok = c >= 0
        if "valid" in x:
            ok &= x["valid"] > 0.5
        phi = wrap360(x["heading"][:, :1] + (c + 0.5) * (360.0 / (self.p.width or self._width)) - 180.0)
        self.out["where"] = encode(phi, self.p.size, self.p.sigma) * ok[..., None]
        self.out["azimuth"] = np.where(ok, phi, -1.0)


@group_type("elevation_code")
class ElevationCode(Group):
    """The elevation of each point of interest: the third term of the paper's "triplets
    landmark-azimuth-elevation" (Sec. II).

    Elevation of a point in row r of a panorama H rows high and W columns wide (``height`` and
    ``width``, by default the size of the ``panorama`` sensor of the group's ``device``):
    ``el = atan((H / 2 - r - 0.5) 2 pi / W)`` degrees (the cylinder of
    :mod:`neurosim.groups.vision`, square pixels at the horizon), coded on ``size`` = E neurons
    by a Gaussian: neuron e prefers ``low + e (high - low) / (E - 1)`` and fires
    ``exp(-(el - pref_e)^2 / (2 sigma^2))`` (no wrap: elevations are not circular). ``low`` and
    ``high`` default to the elevations of the panorama's bottom and top rows. When the robot
    moves sideways, a point abreast of it keeps its azimuth but not its elevation: it gets nearer
    or farther. ``concat`` with ``axis: 1`` joins this code to ``azimuth_code.where`` point by
    point, for ``merge``.

    Outputs ``where`` ``(N, E)`` (zero rows for missing points: negative row or ``valid`` <= 0.5)
    and ``elevation`` ``(N,)`` in degrees (-90 for missing points).
    """

    class Params(GroupParams):
        size: int = Field(9, ge=1, le=MAX_COUNT,
                          description="E: number of elevation neurons, evenly spaced from low to high")
        sigma: float = Field(3.0, gt=0, le=MAX_SPAN, description="width of the Gaussian (degrees)")
        low: float | None = Field(None, ge=-90, le=90, description="preferred elevation of neuron 0 "
                                  "(degrees; default: the bottom row's)")
        high: float | None = Field(None, ge=-90, le=90, description="preferred elevation of neuron E - 1 "
                                   "(degrees; default: the top row's)")
        width: int | None = Field(None, ge=1, le=MAX_PIXELS,
                                  description="W: width of the panorama (pixels; default: the device's)")
        height: int | None = Field(None, ge=1, le=MAX_PIXELS,
                                   description="H: height of the panorama (pixels; default: the device's)")

        @model_validator(mode="after")
        def _range(self):
            if self.low is not None and self.high is not None and self.high <= self.low:
                raise ValueError(f"high ({self.high}) must be above low ({self.low})")
            return self

    ports = {"rows": Port("input", doc="(N,) panorama row of each point, -1 when missing"),
             "valid": Port("input", required=False, doc="(N,) 1 for real points")}
    outputs = ("where", "elevation")
    shape_params = ("size",)

    def output_shapes(self, inputs):
        rows = per_point_shape(inputs, "rows")
        if rows is None:
            return None
        self._size = (self.p.height, self.p.width) if self.p.width and self.p.height else \
            panorama_shape(self, "elevation_code needs the panorama's size", "`width` and `height`")
        low, high = self._ends()            # not preferred()[[0, -1]]: no table of `size` values to check two
        if self.p.size > 1 and not low < high:
            raise ShapeError(f"low ({low:g} degrees) must be below high ({high:g}); "
                             "an unset one is the bottom or top row's elevation")
        return {"where": (rows[0], self.p.size), "elevation": rows}

    def _hw(self) -> tuple[int, int]:
        """(H, W): the parameters when given (they may change between ticks), else the device's."""
        return self.p.height or self._size[0], self.p.width or self._size[1]

    def elevation(self, rows) -> np.ndarray:
        """Elevation (degrees) of panorama rows."""
        h, w = self._hw()
        return np.degrees(np.arctan((h / 2.0 - np.asarray(rows, float) - 0.5) * (2 * math.pi / w)))

    def _ends(self) -> tuple:
        """The preferred elevations (degrees) of the first and the last neuron."""
        h = self._hw()[0]
        low = self.elevation(h - 1) if self.p.low is None else self.p.low
        high = self.elevation(0) if self.p.high is None else self.p.high
        return low, high

    def preferred(self) -> np.ndarray:
        """Preferred elevation (degrees) of each neuron."""
        low, high = self._ends()
        return np.linspace(low, high, self.p.size) if self.p.size > 1 else np.array([(low + high) / 2.0])

    def update(self, x):
        r = x["rows"]
        ok = r >= 0
        if "valid" in x:
            ok &= x["valid"] > 0.5
        el = self.elevation(r)
        d = (el[..., None] - self.preferred()) * (1.0 / self.p.sigma)
        self.out["where"] = np.exp(-0.5 * d * d) * ok[..., None]
        self.out["elevation"] = np.where(ok, el, -90.0)
