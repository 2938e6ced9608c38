"""The bootstrapped PerAc groups (paper Fig. 2, Eq. 1-5 and the vigilance equation).

The tick-by-tick dataflow they implement is ``docs/perac-dataflow.md``: landmark_percepts ->
merge -> place_cells -> transition -> lms_vigilance <- mean_movement, then sensorimotor_error and
vigilance, which gates the next tick's one-shot learning.
"""
from __future__ import annotations

import sys

import numpy as np

from neurosim.errors import ShapeError
from neurosim.group import Group, GroupParams, Port
from neurosim.groups.angles import angle_diff, decode, encode
from neurosim.links.base import support, take_columns
from neurosim.params import MAX_COUNT, MAX_SPAN, Field
from neurosim.registry import group_type


def in_shape(inputs: dict, port: str) -> tuple | None:
    """The per-sample shape delivered to ``port`` (first link), or None when not known yet."""
    shapes = inputs.get(port) or [None]
    return None if shapes[0] is None else tuple(shapes[0])


@group_type("landmark_percepts")
class LandmarkPercepts(Group):
    """The *what* and *where* of each landmark seen in a 2-D arena (paper Fig. 1, Sec. II).

    Reads ``azimuth`` (B, L) and ``visible`` (B, L) from an ``arena2d`` device (L from its
    declared ``azimuth`` sensor unless ``landmarks`` is given). ``what`` (L, L) is
    diag(visible): landmark l is identified by its index. ``where`` (L, A) codes the absolute
    azimuth of landmark l on A neurons (neuron j prefers j 360/A degrees) by a circular Gaussian
    ``exp(-d^2 / (2 sigma^2))``; rows of unseen landmarks are zero. With ``egocentric: true``
    the azimuth coded is the device's ``azimuth_ego``, relative to the robot's heading
    (counter-clockwise, so neuron j prefers ``j 360/A`` degrees to the left of straight ahead).
    """

    class Params(GroupParams):
        azimuths: int = Field(36, ge=1, le=MAX_COUNT, description="A: number of azimuth neurons covering 360 degrees")
        sigma: float = Field(20.0, gt=0, le=MAX_SPAN, description="width of the azimuth code (degrees)")
        landmarks: int | None = Field(None, ge=1, le=MAX_COUNT,
                                      description="L: number of landmarks (default: the device's)")
        egocentric: bool = Field(False, description="code the azimuth relative to the heading (azimuth_ego)")

    ports = {}
    outputs = ("what", "where")
    shape_params = ("azimuths", "landmarks")

    def output_shapes(self, inputs):
        if self.device is None:
            raise ShapeError("landmark_percepts reads a device: give it `device: <name>`")
        n = self.p.landmarks
        if n is None:
            sensors = self.device.sensors()
            if "azimuth" not in sensors:
                raise ShapeError(f"device {self.device.name!r} has no 'azimuth' sensor (landmark_percepts "
                                 "reads an arena2d device)")
            n = sensors["azimuth"].shape[0]
        return {"what": (n, n), "where": (n, self.p.azimuths)}

    def reset(self, batch):
        super().reset(batch)
        self._eye = np.eye(self.shapes["what"][0])

    def update(self, x):
        obs = self.device.observe()
        vis = np.asarray(obs["visible"], dtype=float)
        if vis.shape[1:] != self._eye.shape[:1]:
            raise ShapeError(f"the device sees {vis.shape[1]} landmarks, this group codes {len(self._eye)}")
        what = self.out["what"]
        if not np.array_equal(what.diagonal(axis1=1, axis2=2), vis):    # else what is diag(vis) already
            self.out["what"] = vis[:, :, None] * self._eye
        where = encode(obs["azimuth_ego" if self.p.egocentric else "azimuth"], self.p.azimuths, self.p.sigma)
        if not (vis == 1.0).all():                      # every landmark seen: the product is the code
            where *= vis[:, :, None]
        self.out["where"] = where


@group_type("merge")
class Merge(Group):
    """The constellation ``m = sum_k what_k (x) where_k`` (what x where, paper Fig. 1), flattened.

    ``what`` (K, M) and ``where`` (K, A) for K points (or landmarks) give m (M*A,), with
    ``m[i*A + j] = sum_k what[k, i] where[k, j]``. When ``what`` is diagonal (K = M, point k is
    identity k: landmark_percepts) the sum has one term, ``m[i*A + j] = what[i, i] where[i, j]``,
    computed as such (the same numbers as the product, without its K - 1 zero terms per entry).
    """

    ports = {"what": Port("input", doc="(K, M) identities"), "where": Port("input", doc="(K, A) azimuth codes")}
    outputs = ("out",)

    def output_shapes(self, inputs):
        w, a = in_shape(inputs, "what"), in_shape(inputs, "where")
        if w is None or a is None:
            return None
        if len(w) != 2 or len(a) != 2 or w[0] != a[0]:
            raise ShapeError(f"merge needs what (K, M) and where (K, A) with the same K, got {w} and {a}")
        return {"out": (w[1] * a[1],)}

    def update(self, x):
        what, where = x["what"], x["where"]
        b, k, n = what.shape
        diag = what.diagonal(axis1=1, axis2=2) if k == n else None
        # (what != 0 counted: the same count as what's, and faster than counting the floats)
        if diag is not None and np.count_nonzero(what != 0) == np.count_nonzero(diag):
            m = where if (diag == 1.0).all() else diag[:, :, None] * where
        else:
            m = np.matmul(what.transpose(0, 2, 1), where)              # (B, M, A)
        self.out["out"] = m.reshape(b, -1)


@group_type("place_cells")
class PlaceCells(Group):
    """Place cells recruited in one shot under vigilance; activity = match to each stored constellation.

    Activity of place j: ``<m, proto_j> / (|m| |proto_j|)`` (0 when |m| = 0) for the ``count``
    recruited places, 0 for unused cells. ``winner`` is the one-hot P_i of Eq. 1 (argmax; all zero
    while no place exists or none matches at all), ``max`` is P_M of the vigilance equation.
    learn(): when V > 0.5 and count < capacity, the current m (if non-zero) becomes a new prototype;
    it wins from the next tick on. When V > 0.5 but all ``capacity`` cells are used the recruitment
    is refused: ``refused`` counts the refusals since the reset and ``refused_at`` is the engine
    tick of the first one (-1 while none); the first refusal prints one warning to stderr naming
    the group, the tick and the capacity (the network needs more places than it may have).
    """

    class Params(GroupParams):
        capacity: int = Field(300, ge=1, le=MAX_COUNT, description="C: maximum number of places")

    ports = {"input": Port("input", doc="m: the constellation (merge)"),
             "vigilance": Port("modulation", at="learn", doc="V: recruit a place when > 0.5")}
    outputs = ("activity", "winner", "max", "count", "refused", "refused_at")
    shape_params = ("capacity",)
    inert_params = {}
    _protos = None

    def output_shapes(self, inputs):
        s = in_shape(inputs, "input")
        if s is None:
            return None
        self._dim, c = int(np.prod(s)), self.p.capacity
        return {"activity": (c,), "winner": (c,), "max": (1,), "count": (1,), "refused": (1,),
                "refused_at": (1,)}

    def reset(self, batch):
        super().reset(batch)
        if self._protos is None or self._protos.shape != (self.p.capacity, self._dim):
            self._protos = np.zeros((self.p.capacity, self._dim))
            self._norms = np.zeros(self.p.capacity)
            self._count = 0
        self.out["count"][:] = self._count
        self._refused, self._refused_at = 0, -1      # refusals since the reset, tick of the first
        self.out["refused_at"][:] = -1
        self._tick = self.p.phase                    # the engine tick of the next update

    def params_changed(self, keys, tick):
        if keys & {"every", "phase"}:                # the next tick this group runs on, from now
            self._tick = tick + (self.p.phase - tick) % self.p.every

    def update(self, x):
        self._now, self._tick = self._tick, self._tick + self.p.every    # the engine tick of this update
        m = x["input"].reshape(self.batch, -1)
        n, rows = self._count, np.arange(self.batch)
        act = self.zeros((self.p.capacity,))
        if n:
            dots = m @ self._protos[:n].T
            den = np.sqrt(np.add.reduce(m * m, axis=1))[:, None] * self._norms[:n]   # |m|, as linalg.norm
            np.divide(dots, den, out=act[:, :n], where=den > 0)            # 0 where den = 0
        # activities are >= 0 (m and the prototypes are), so the best of the n used cells is the
        # best of all (index 0 when every activity is 0)
        best = act[:, :max(n, 1)].argmax(axis=1)
        pm = act[rows, best]
        win = self.zeros((self.p.capacity,))
        win[rows, best] = pm > 0
        self.out.update(activity=act, winner=win, max=pm[:, None], count=np.full((self.batch, 1), float(n)))

    def learn(self, x):
        m = x["input"].reshape(self.batch, -1)
        for b in np.flatnonzero(x["vigilance"].reshape(self.batch, -1)[:, 0] > 0.5):
            norm = np.linalg.norm(m[b])
            if norm <= 0:
                continue
            if self._count >= self.p.capacity:
                self._refuse()
                continue
            self._protos[self._count], self._norms[self._count] = m[b], norm
            self._count += 1

    def _refuse(self) -> None:
        """Count a recruitment refused at capacity; warn once, at the first."""
        if self._refused == 0:
            self._refused_at = self._now
            self.out["refused_at"] = np.full((self.batch, 1), float(self._now))
            print(f"warning: place_cells {self.name!r}: all {self.p.capacity} places are used at tick "
                  f"{self._now}; recruitments are refused from now on (counted in the outputs refused and "
                  f"refused_at): raise its `capacity`", file=sys.stderr)
        self._refused += 1
        self.out["refused"] = np.full((self.batch, 1), float(self._refused))

    def state_dict(self):
        return {"prototypes": self._protos.copy(), "count": np.array(self._count)}

    def load_state_dict(self, state):
        protos, count = np.asarray(state["prototypes"], dtype=float), int(state["count"])
        if protos.shape != self._protos.shape or not 0 <= count <= len(protos):
            raise ValueError(f"prototypes {protos.shape} / count {count} do not fit {self._protos.shape}")
        self._protos, self._count = protos.copy(), count
        self._norms = np.linalg.norm(protos, axis=1)


@group_type("transition")
class Transition(Group):
    """eps(t) of Eq. 4-5: 1 when the winning place differs from the previous tick's, else 0.

    The paper's ``eps(t) = [P_i(t) - P_i(t - dt)]^+``; the winner is the place whose one-hot entry
    is above 0.5, and "no winner" (none above 0.5) counts as a place of its own, so the first
    recruited place appearing is a transition.
    """

    ports = {"input": Port("input", doc="P: the winner one-hot (place_cells.winner)")}
    outputs = ("out",)

    def output_shapes(self, inputs):
        return {"out": (1,)}

    def reset(self, batch):
        super().reset(batch)
        self._prev = np.full(batch, -1)

    def update(self, x):
        p = x["input"].reshape(self.batch, -1)
        idx = p.argmax(axis=1)
        idx[~(p[np.arange(self.batch), idx] > 0.5)] = -1               # the max is the argmax's value
        self.out["out"] = (idx != self._prev).astype(float)[:, None]
        self._prev = idx


@group_type("mean_movement")
class MeanMovement(Group):
    """The mean performed movement since the last place transition (Fig. 2, "Mvt to learn").

    ``out(t) = mean of input(t0..t)``, t0 the last tick eps spiked (the mean restarts from the
    current input then), so right after a transition it is the previous performed movement.
    """

    ports = {"input": Port("input", doc="the performed movement (motor.performed, delay 1)"),
             "epsilon": Port("modulation", doc="eps: restart the mean when > 0.5")}
    outputs = ("out",)

    def output_shapes(self, inputs):
        s = in_shape(inputs, "input")
        return None if s is None else {"out": s}

    def reset(self, batch):
        super().reset(batch)
        self._sum, self._n = self.out["out"].copy(), np.zeros((batch,) + (1,) * len(self.shapes["out"]))

    def update(self, x):
        eps = x["epsilon"].reshape((self.batch,) + (1,) * (self._n.ndim - 1)) > 0.5
        self._sum = np.where(eps, x["input"], self._sum + x["input"])
        self._n = np.where(eps, 1.0, self._n + 1.0)
        self.out["out"] = self._sum / self._n


@group_type("lms_vigilance")
class LMSVigilance(Group):
    """The bootstrapped LMS of the place-action associations (paper Eq. 1-5).

    Eq. 1 ``s_k = sum_i w_ik P_i`` (delivered by the learnable one_to_all link into ``input``);
    Eq. 2 ``A_k = V S^d_k + (1 - V) s_k / s_max`` (normalised term 0 when s_max <= 0);
    outputs ``out`` = A and ``prediction`` = s / s_max. learn(): Eq. 3
    ``G^i_ik = (S^d_k - s_k) P_i V``, Eq. 4 ``G^d_ik = (S^d_k - s_k) P_i (1 - H0(eps))``, Eq. 5
    ``dw_ik = rate (G^i_ik(t) + G^d_ik(t - dt)) eps(t)``; G^d(t - dt) is kept from the previous
    learning step. ``rate`` = 1 is Eq. 5 as printed (one-shot: w_i becomes S^d exactly).

    ``min_visit`` (not in the paper; 0: Eq. 5 as printed) leaves out the delayed term of a visit
    shorter than ``min_visit`` ticks (counted from one eps spike to the next): a place that wins
    for a tick at the border of its field, on a later lap, does not replace the movement of its
    field by the movement of that border.
    """

    class Params(GroupParams):
        size: int = Field(36, ge=1, le=MAX_COUNT, description="N_Ac: number of action neurons")
        rate: float = Field(1.0, ge=0, le=MAX_SPAN, description="learning rate of Eq. 5 (1 = as printed)")
        min_visit: int = Field(0, ge=0, le=MAX_COUNT, description="ticks a visit must last for its delayed adaptation "
                                                    "(Eq. 4-5) to count (0: every visit, as printed)")

    ports = {"input": Port("input", doc="P through a learnable one_to_all link: gives s (Eq. 1)"),
             "desired": Port("desired", doc="S^d: the movement to learn (mean_movement)"),
             "vigilance": Port("modulation", doc="V (delay 1)"),
             "epsilon": Port("modulation", doc="eps: the place transition")}
    outputs = ("out", "prediction")
    shape_params = ("size",)
    inert_params = {}

    def port_shape(self, port):
        return (self.p.size,) if port in ("input", "desired") else (1,)

    def output_shapes(self, inputs):
        return {"out": (self.p.size,), "prediction": (self.p.size,)}

    def reset(self, batch):
        super().reset(batch)
        self._gd = None  # G^d(t - dt) = b P^T, kept as its factors (b, P): (B, N_Ac), (B, N_P)
        self._visit = np.zeros(batch)    # ticks since the last eps spike: the length of the visit under way
        for link in self.links["input"]:
            if link.learnable and not link.matrix:
                raise ShapeError(f"lms_vigilance learns w_ik of a matrix link (one_to_all), not the "
                                 f"{link.type_name} link {link.name}")

    def update(self, x):
        s, v = x["input"], x["vigilance"]
        smax = s.max(axis=1, keepdims=True)
        pred = np.divide(s, smax, out=np.zeros_like(s), where=smax > 0)
        self.out["prediction"] = pred
        self.out["out"] = v * x["desired"] + (1.0 - v) * pred

    def learn(self, x):
        err = x["desired"] - x["input"]                                    # S^d - s, (B, N_Ac)
        eps = x["epsilon"][:, :1, None]
        for link in self.links["input"]:
            if not link.learnable:
                continue
            p = link.pre.reshape(self.batch, -1).copy()                    # P, (B, N_P)
            a = err * x["vigilance"][:, :1]                                # Eq. 3: G^i = a P^T
            b = err * (eps[:, :, 0] <= 0)                                  # Eq. 4: G^d = b P^T
            cols = self._columns(a, p)
            gi = np.einsum("bk,bi->bki", a, take_columns(p, cols))
            if self._gd is not None:
                b0, p0 = self._gd
                if self.p.min_visit > 0:                                   # a visit too short: no G^d
                    b0 = b0 * (self._visit >= self.p.min_visit)[:, None]
                gi += np.einsum("bk,bi->bki", b0, take_columns(p0, cols))
            link.apply_delta(self.p.rate * (gi * eps).sum(axis=0), cols)  # Eq. 5
            self._gd = b, p
        self._visit = np.where(eps[:, 0, 0] > 0, 1.0, self._visit + 1.0)

    def _columns(self, a, p):
        """The places Eq. 5 can change this step (the winner's and the previous step's, see
        :func:`~neurosim.links.base.support`), or None for all of them (a batch, or many
        non-zero P)."""
        if self.batch != 1:
            return None
        cols = support(p[0], a[0])
        if cols is None or self._gd is None:
            return cols
        before = support(self._gd[1][0], self._gd[0][0])
        if before is None:
            return None
        if isinstance(cols, slice) and isinstance(before, slice) and cols == before:   # the same winner
            return cols
        idx = np.arange(p.shape[1])
        return np.union1d(idx[cols], idx[before])


@group_type("sensorimotor_error")
class SensorimotorError(Group):
    """E_a (Sec. III-B): the signed angle from the predicted to the performed movement.

    Both codes are decoded by population vector; ``out`` = E_a in [-180, 180) degrees, ``abs`` =
    |E_a|. With nothing predicted (all-zero prediction) E_a = -180 (a half turn, |E_a| = 180).
    """

    ports = {"input": Port("input", doc="the predicted movement (lms_vigilance.prediction)"),
             "desired": Port("desired", doc="the performed movement (motor.performed)")}
    outputs = ("out", "abs")

    def output_shapes(self, inputs):
        return {"out": (1,), "abs": (1,)}

    def update(self, x):
        pred, length = decode(x["input"])
        ea = np.where(length > 1e-12, angle_diff(pred, decode(x["desired"])[0]), -180.0)[:, None]
        self.out["out"], self.out["abs"] = ea, np.abs(ea)


@group_type("vigilance")
class Vigilance(Group):
    """The vigilance V that triggers one-shot learning (Sec. III-B).

    The printed equation is garbled (``[t_P^-]^+ - P_M``); it is read (docs/architecture.md §4) as
    ``V = H0((tP+ - P_M) ([E_a - tEa+]^+ + [tP- - P_M]^+))``: learn a new place and place-action
    pair when the best place is not recognised with confidence (P_M < tP+) and either the movement
    error is large (|E_a| > tEa+) or no place is recognised at all (P_M < tP-). H0(y) = 1 if y > 0.
    V = 1 whatever the rest while the optional ``force`` is > 0.5 (a trainer's button).
    """

    class Params(GroupParams):
        tP_plus: float = Field(0.95, description="tP+: recognition confidence threshold on P_M")
        tP_minus: float = Field(0.8, description="tP-: non-recognition threshold on P_M (<= tP+)")
        tEa_plus: float = Field(30.0, ge=0, le=MAX_SPAN, description="tEa+: sensorimotor error threshold (degrees)")

    ports = {"PM": Port("input", doc="P_M: the best place's activity (place_cells.max)"),
             "Ea": Port("input", doc="E_a: sensorimotor error in degrees (sensorimotor_error.abs)"),
             "force": Port("modulation", required=False, doc="V = 1 while > 0.5")}
    outputs = ("out",)

    def port_shape(self, port):
        return (1,)

    def output_shapes(self, inputs):
        return {"out": (1,)}

    def update(self, x):
        p = self.p
        pm, ea = x["PM"], np.abs(x["Ea"])
        v = (p.tP_plus - pm) * (np.maximum(ea - p.tEa_plus, 0.0) + np.maximum(p.tP_minus - pm, 0.0)) > 0
        if "force" in x:
            v |= x["force"] > 0.5
        self.out["out"] = v.astype(float)
