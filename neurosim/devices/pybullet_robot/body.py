"""The robot of a ``pybullet`` device: a differential-drive multibody built from a robot file.

A box chassis, two driven wheels on revolute joints (velocity control) and a frictionless
spherical caster (``robots/koala.yaml`` describes the paper's Koala). The robot's origin is the
middle of its axle, on the ground; a (linear, angular) command becomes wheel speeds by
differential-drive kinematics, ``w_left = (v - omega * track / 2) / r`` and
``w_right = (v + omega * track / 2) / r``. Robots are in collision group ``ROBOT_GROUP`` with mask
``WORLD_GROUP``: they collide with the world, not with each other.
"""
from __future__ import annotations

import math

import numpy as np

from neurosim.devices.pybullet_robot.scene import ROBOT_GROUP, WORLD_GROUP, quat_yaw
from neurosim.devices.pybullet_robot.schema import RobotFile


def yaw(orn) -> float:
    """Heading in degrees of a quaternion ``(x, y, z, w)``."""
    x, y, z, w = orn
    return math.degrees(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


class RobotBody:
    """Builds, places and reads robots of one description in the physics client ``cid``.

    The collision and visual shapes are made once and shared by every robot of the batch.
    """

    def __init__(self, pb, cid: int, spec: RobotFile, gui: bool = False):
        self.pb, self.cid, self.spec, self.gui = pb, cid, spec, gui
        self._shapes: dict | None = None
        self.inertial_offset = np.zeros(3)

    def shapes(self) -> dict:
        """Collision and visual shapes of the robot, made once and shared by every robot of the batch."""
        if self._shapes is not None:
            return self._shapes
        pb, cid, s = self.pb, self.cid, self.spec
        r = s.wheel_radius
        chassis_w = s.axle_track - s.wheel_width - 0.01
        body_z = s.clearance + s.body_height / 2 - r                   # chassis centre, relative to the axle
        he = [s.length / 2, chassis_w / 2, s.body_height / 2]
        mast = max(s.camera_height - (s.clearance + s.body_height), 0.01)
        self.inertial_offset = np.array([s.body_x, 0.0, body_z])     # base COM in the robot's frame
        self._shapes = {
            "chassis": pb.createCollisionShape(pb.GEOM_BOX, halfExtents=he,
                                               collisionFramePosition=[s.body_x, 0, body_z], physicsClientId=cid),
            "chassis_v": pb.createVisualShapeArray(                     # the chassis and the camera mast
                [pb.GEOM_BOX, pb.GEOM_CYLINDER], halfExtents=[he, [0, 0, 0]], radii=[0, 0.015], lengths=[0, mast],
                visualFramePositions=[[s.body_x, 0, body_z], [0, 0, s.clearance + s.body_height + mast / 2 - r]],
                physicsClientId=cid),
            "wheel": pb.createCollisionShape(pb.GEOM_CYLINDER, radius=r, height=s.wheel_width, physicsClientId=cid),
            "wheel_v": pb.createVisualShape(pb.GEOM_CYLINDER, radius=r, length=s.wheel_width, physicsClientId=cid),
            "caster": pb.createCollisionShape(pb.GEOM_SPHERE, radius=s.caster_radius, physicsClientId=cid),
            "caster_v": pb.createVisualShape(pb.GEOM_SPHERE, radius=s.caster_radius, physicsClientId=cid),
        }
        return self._shapes

    def build(self) -> int:
        """One robot: chassis (base) + left wheel (link 0) + right wheel (link 1) + caster (link 2, a
        frictionless sphere fixed under the back of the chassis)."""
        pb, cid, s = self.pb, self.cid, self.spec
        r = s.wheel_radius
        sh = self.shapes()
        axis_y = pb.getQuaternionFromEuler([-math.pi / 2, 0, 0])      # wheel's local z -> world +y
        body = pb.createMultiBody(
            baseMass=s.mass, baseCollisionShapeIndex=sh["chassis"], baseVisualShapeIndex=sh["chassis_v"],
            basePosition=[0, 0, r], baseInertialFramePosition=list(self.inertial_offset),
            linkMasses=[s.wheel_mass, s.wheel_mass, 0.05],
            linkCollisionShapeIndices=[sh["wheel"], sh["wheel"], sh["caster"]],
            linkVisualShapeIndices=[sh["wheel_v"], sh["wheel_v"], sh["caster_v"]],
            linkPositions=[[0, s.axle_track / 2, 0], [0, -s.axle_track / 2, 0], [s.caster_x, 0, s.caster_radius - r]],
            linkOrientations=[axis_y, axis_y, [0, 0, 0, 1]],
            linkInertialFramePositions=[[0, 0, 0]] * 3, linkInertialFrameOrientations=[[0, 0, 0, 1]] * 3,
            linkParentIndices=[0, 0, 0], linkJointTypes=[pb.JOINT_REVOLUTE, pb.JOINT_REVOLUTE, pb.JOINT_FIXED],
            linkJointAxis=[[0, 0, 1], [0, 0, 1], [0, 0, 0]], physicsClientId=cid)
        for link in (-1, 0, 1, 2):
            pb.setCollisionFilterGroupMask(body, link, ROBOT_GROUP, WORLD_GROUP, physicsClientId=cid)
        for j in (0, 1):
            pb.changeDynamics(body, j, lateralFriction=s.wheel_friction, rollingFriction=0.0, spinningFriction=0.0,
                              maxJointVelocity=s.max_wheel_speed * 2, physicsClientId=cid)
        pb.changeDynamics(body, 2, lateralFriction=0.0, rollingFriction=0.0, spinningFriction=0.0, physicsClientId=cid)
        pb.changeDynamics(body, -1, lateralFriction=0.0, linearDamping=0.0, angularDamping=0.0, physicsClientId=cid)
        self.set_visible(body, self.gui)           # headless: robots never need to be seen
        return body

    # -- robot state ------------------------------------------------------------------------------
    def colours(self):
        return ((-1, list(self.spec.color)), (0, [0.05, 0.05, 0.05, 1.0]), (1, [0.05, 0.05, 0.05, 1.0]),
                (2, [0.6, 0.6, 0.6, 1.0]))

    def set_visible(self, body: int, visible: bool) -> None:
        for link, rgba in self.colours():
            self.pb.changeVisualShape(body, link, rgbaColor=rgba[:3] + [rgba[3] if visible else 0.0],
                                      physicsClientId=self.cid)

    def place(self, body: int, x: float, y: float, heading: float) -> None:
        """Put a robot at rest with its origin (axle middle, on the ground) at (x, y), facing ``heading``."""
        pb, cid = self.pb, self.cid
        c, s = math.cos(math.radians(heading)), math.sin(math.radians(heading))
        ox, oy, oz = self.inertial_offset                          # the base position pybullet wants is its COM
        com = [x + c * ox - s * oy, y + s * ox + c * oy, self.spec.wheel_radius + oz]
        pb.resetBasePositionAndOrientation(body, com, quat_yaw(heading), physicsClientId=cid)
        pb.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=cid)
        for j in (0, 1):
            pb.resetJointState(body, j, 0.0, 0.0, physicsClientId=cid)

    def read_pose(self, bodies: list[int]) -> np.ndarray:
        pb, cid = self.pb, self.cid
        out = np.empty((len(bodies), 3))
        ox, oy, _ = self.inertial_offset
        for i, body in enumerate(bodies):
            (px, py, _), orn = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
            h = yaw(orn)
            c, s = math.cos(math.radians(h)), math.sin(math.radians(h))
            out[i] = (px - (c * ox - s * oy), py - (s * ox + c * oy), h % 360.0)
        return out

    # -- the device contract ----------------------------------------------------------------------

    def twist_to_wheels(self, linear, angular_deg) -> np.ndarray:
        """(B, 2) left/right wheel speeds (rad/s) for linear (m/s) and angular (deg/s) velocities."""
        s = self.spec
        w = np.radians(np.asarray(angular_deg, float))
        v = np.asarray(linear, float)
        return np.stack([(v - w * s.axle_track / 2) / s.wheel_radius, (v + w * s.axle_track / 2) / s.wheel_radius], -1)
