"""The ``pybullet`` device: a wheeled robot with a panoramic camera and a compass in a textured 3-D world.

The paper's real-robot set-up (Section V): a Koala (30 cm wide) with a panoramic camera learns a
route in a room of about 10 x 7 m, or outdoors a 200 m loop. Here the robot is a PyBullet
multibody built from a description (``robots/koala.yaml``): a box chassis, two driven wheels on
revolute joints (velocity control) and a frictionless spherical caster. A (linear, angular)
command becomes wheel speeds by differential-drive kinematics,
``w_left = (v - omega * track / 2) / r`` and ``w_right = (v + omega * track / 2) / r``.

The world (a ``pybullet`` world file, schema :class:`World`) is built once per device: walls with
distinct procedural textures (:mod:`.textures`), a mildly textured floor, boxes,
cylinders and trees; outdoors no walls and a large ground. ``reset`` only moves bodies.

The camera (:mod:`.panorama`) renders ``views`` pinhole images with
``ER_TINY_RENDERER`` and remaps them to a cylinder: column ``c`` of the panorama looks at relative
azimuth ``(c + 0.5) * 360 / W - 180`` degrees counter-clockwise from the heading. The camera is
kept horizontal (the paper's stabilised platform), at ``camera_height`` above the robot's origin.

Batch: ``B`` robots share one physics world. They never touch each other (robots are in collision
group 2 with mask 1: they collide with the world, group 1, and not with each other), and they are
invisible to every camera (their visual shapes get alpha 0 while panoramas are rendered; a robot's
own body would be below the camera's field of view anyway).

The package: :mod:`.schema` (world and robot files), :mod:`.scene` (static bodies), :mod:`.body`
(the robot), :mod:`.panorama` (views to cylinder), :mod:`.textures` (procedural textures) and
:mod:`.device` (the device contract).
"""
from neurosim.devices.pybullet_robot.device import PyBulletRobot
from neurosim.devices.pybullet_robot.schema import RobotFile, World, read_robot, read_world

__all__ = ["PyBulletRobot", "RobotFile", "World", "read_robot", "read_world"]
