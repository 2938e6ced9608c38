"""Motor groups: the performed action (the teacher's or the prediction) and the heading actuator."""
from __future__ import annotations

import numpy as np

from neurosim.errors import ShapeError
from neurosim.group import Group, GroupParams, Port
from neurosim.groups.angles import ACTION_SIGMA, decode, encode
from neurosim.params import Field
from neurosim.registry import group_type


@group_type("motor")
class Motor(Group):
    """The performed movement (paper Fig. 2): the trainer's while he holds control, else the prediction.

    ``performed`` = ``desired`` (the teacher's action code) while ``control`` > 0.5; otherwise the
    heading decoded from the prediction by population vector, ``atan2(sum_k a_k sin phi_k,
    sum_k a_k cos phi_k)`` with ``phi_k = k 360 / N_Ac``, re-coded as a clean Gaussian code of width
    ``sigma``. With nothing predicted (all-zero prediction) the robot keeps its current heading:
    the ``heading`` input, else the device compass, else the last heading this group commanded.
    ``predicted_heading`` is the decoded prediction (the kept heading when nothing is predicted).
    """

    class Params(GroupParams):
        size: int = Field(36, ge=1, description="N_Ac: number of action neurons covering 360 degrees")
        sigma: float = Field(ACTION_SIGMA, gt=0, description="width of the re-coded action (degrees)")

    ports = {"input": Port("input", doc="the predicted movement (lms_vigilance.prediction)"),
             "desired": Port("desired", required=False, doc="the teacher's movement (teacher.action)"),
             "control": Port("modulation", required=False, doc="the teacher holds control while > 0.5"),
             "heading": Port("input", required=False, doc="current compass heading (degrees)")}
    outputs = ("performed", "heading", "predicted_heading")
    shape_params = ("size",)

    def port_shape(self, port):
        return (self.p.size,) if port in ("input", "desired") else (1,)

    def output_shapes(self, inputs):
        return {"performed": (self.p.size,), "heading": (1,), "predicted_heading": (1,)}

    def _current(self, x):
        if "heading" in x:
            return x["heading"][:, 0]
        if self.device is not None:
            return np.asarray(self.device.observe()["heading"], dtype=float)
        return self.out["heading"][:, 0]

    def update(self, x):
        pred, length = decode(x["input"])
        if not np.all(length > 1e-12):
            pred = np.where(length > 1e-12, pred, self._current(x))
        heading, performed = pred, encode(pred, self.p.size, self.p.sigma)
        if "desired" in x and "control" in x:
            teach = x["control"][:, 0] > 0.5
            if teach.any():
                heading = np.where(teach, decode(x["desired"])[0], pred)
                performed = np.where(teach[:, None], x["desired"], performed)
        self.out.update(performed=performed, heading=heading[:, None], predicted_heading=pred[:, None])


@group_type("heading_actuator")
class HeadingActuator(Group):
    """Sends the desired absolute heading (degrees) to the device: ``act({"heading": (B,)})``."""

    ports = {"input": Port("input", doc="the desired heading in degrees (motor.heading)")}
    outputs = ("out",)
    actuator = True

    def port_shape(self, port):
        return (1,)

    def output_shapes(self, inputs):
        if self.device is None:
            raise ShapeError("heading_actuator drives a device: give it `device: <name>`")
        return {"out": (1,)}

    def update(self, x):
        self.out["out"] = np.array(x["input"], dtype=float)

    def send(self):
        self.device.act({"heading": self.out["out"][:, 0].copy()})
