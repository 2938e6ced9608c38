"""Motor groups: the performed action (the teacher's or the prediction) and the actuators: heading,
turn rate and wheel speeds."""
from __future__ import annotations

import numpy as np

from neurosim.errors import ShapeError
from neurosim.group import Group, GroupParams, Port
from neurosim.groups.angles import ACTION_SIGMA, decode, encode
from neurosim.params import MAX_COUNT, MAX_SPAN, Field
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
        size: int = Field(36, ge=1, le=MAX_COUNT, description="N_Ac: number of action neurons covering 360 degrees")
        sigma: float = Field(ACTION_SIGMA, gt=0, le=MAX_SPAN, description="width of the re-coded action (degrees)")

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


class _Actuator(Group):
    """An actuator: copies its ``input`` (per-sample shape ``width``) and sends it to its device."""

    outputs = ("out",)
    actuator = True
    width = 1

    def port_shape(self, port):
        return (self.width,) if port == "input" else (1,)

    def output_shapes(self, inputs):
        if self.device is None:
            raise ShapeError(f"{self.type_name} drives a device: give it `device: <name>`")
        return {"out": (self.width,)}

    def reset(self, batch):
        super().reset(batch)
        self._speed = None

    def update(self, x):
        self.out["out"] = np.array(x["input"], dtype=float)
        self._speed = np.array(x["speed"][:, 0], dtype=float) if "speed" in x else None


@group_type("turn_actuator")
class TurnActuator(_Actuator):
    """Sends a turn rate (degrees per unit of dt, counter-clockwise > 0) to the device:
    ``act({"angular": (B,)})``.

    With the ``speed`` port connected it also sends ``"linear": (B,)``, the forward speed in the
    device's units per unit of dt; otherwise the device keeps its world's speed. The device bounds
    the rate (arena2d: ``robot.max_turn``). Beside heading_actuator, the command of a reactive
    (Braitenberg) controller."""

    ports = {"input": Port("input", doc="(1,) turn rate, degrees per unit of dt (counter-clockwise > 0)"),
             "speed": Port("input", required=False, doc="(1,) forward speed (default: the world's)")}

    def send(self):
        cmd = {"angular": self.out["out"][:, 0].copy()}
        if self._speed is not None:
            cmd["linear"] = self._speed
        self.device.act(cmd)


@group_type("wheel_actuator")
class WheelActuator(_Actuator):
    """Sends left and right wheel speeds to a differential-drive device: ``act({"wheels": (B, 2)})``.

    The input is ``[left, right]`` (the two motors of Braitenberg's vehicles). Units are the
    device's: arena2d, the speed of each wheel's contact point in world units per unit of dt (the
    robot moves at ``(l + r) / 2`` and turns by ``(r - l) / robot.axle`` radians); pybullet, the
    wheel joints' angular velocities in rad/s."""

    ports = {"input": Port("input", doc="(2,) left and right wheel speeds")}
    width = 2

    def send(self):
        self.device.act({"wheels": self.out["out"].copy()})
