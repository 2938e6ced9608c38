"""The static world of a ``pybullet`` device: ground, walls, boxes, cylinders and trees.

Built once per physics client from a :class:`~neurosim.devices.pybullet_robot.schema.World`:
walls with distinct procedural textures (:mod:`.textures`), a mildly textured floor, objects; outdoors
no walls and a large ground. Every body is static and in collision group ``WORLD_GROUP``.
"""
from __future__ import annotations

import math

import numpy as np

from neurosim.devices.pybullet_robot.schema import ObjectSpec, World
from neurosim.devices.pybullet_robot.textures import (box_polygon, circle_polygon, prism_mesh, texture_file,
                                                      texture_size)

WORLD_GROUP, ROBOT_GROUP = 1, 2           # collision filter groups


def quat_yaw(deg: float):
    """The quaternion of a rotation by ``deg`` degrees about the vertical."""
    h = math.radians(deg) / 2
    return (0.0, 0.0, math.sin(h), math.cos(h))


class Scene:
    """Builds the world's static bodies in the physics client ``cid`` (call :meth:`build` once)."""

    def __init__(self, pb, cid: int, world: World):
        self.pb, self.cid, self.world = pb, cid, world

    def static(self, collision: int, visual: int, pos, orn=(0, 0, 0, 1), texture: int | None = None) -> int:
        pb, cid = self.pb, self.cid
        body = pb.createMultiBody(0, collision, visual, pos, orn, physicsClientId=cid)
        pb.setCollisionFilterGroupMask(body, -1, WORLD_GROUP, WORLD_GROUP | ROBOT_GROUP, physicsClientId=cid)
        if texture is not None:
            pb.changeVisualShape(body, -1, textureUniqueId=texture, physicsClientId=cid)
        return body

    def ground(self, x0, y0, x1, y1, tile: float, style: str, seed: int) -> None:
        """An infinite collision plane, seen as a quad over [x0, x1] x [y0, y1] with a tiled texture."""
        pb, cid = self.pb, self.cid
        verts = [[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]]
        uvs = [[0, 0], [(x1 - x0) / tile, 0], [(x1 - x0) / tile, (y1 - y0) / tile], [0, (y1 - y0) / tile]]
        vis = pb.createVisualShape(pb.GEOM_MESH, vertices=verts, indices=[0, 1, 2, 0, 2, 3], uvs=uvs,
                                   normals=[[0, 0, 1]] * 4, physicsClientId=cid)
        col = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=cid)
        tex = pb.loadTexture(str(texture_file(style, seed, *texture_size(tile, tile))), physicsClientId=cid)
        body = self.static(col, vis, [0, 0, 0], texture=tex)
        pb.changeDynamics(body, -1, lateralFriction=1.0, physicsClientId=cid)

    def ceiling(self, sx: float, sy: float, z: float, tile: float, seed: int) -> None:
        """A quad over [0, sx] x [0, sy] at height ``z`` facing down, with the floor's mild tiling;
        no collision shape (nothing reaches it)."""
        pb, cid = self.pb, self.cid
        verts = [[0, 0, z], [sx, 0, z], [sx, sy, z], [0, sy, z]]
        uvs = [[0, 0], [sx / tile, 0], [sx / tile, sy / tile], [0, sy / tile]]
        vis = pb.createVisualShape(pb.GEOM_MESH, vertices=verts, indices=[0, 2, 1, 0, 3, 2], uvs=uvs,
                                   normals=[[0, 0, -1]] * 4, physicsClientId=cid)
        tex = pb.loadTexture(str(texture_file("floor", seed, *texture_size(tile, tile))), physicsClientId=cid)
        self.static(-1, vis, [0, 0, 0], texture=tex)

    def build(self) -> None:
        pb, cid, w = self.pb, self.cid, self.world
        sx, sy = w.room.size
        seed = w.room.texture_seed
        if w.outdoor:
            r = 3 * max(sx, sy)
            self.ground(-r, -r, sx + r, sy + r, 4.0, "ground", seed)
        else:
            self.ground(0, 0, sx, sy, 2.0, "floor", seed)
            t, h = w.room.wall_thickness, w.room.wall_height
            walls = [((sx / 2, -t / 2), (sx / 2 + t, t / 2)),            # centre, half extents: south, north,
                     ((sx / 2, sy + t / 2), (sx / 2 + t, t / 2)),       # west, east (outside the room)
                     ((-t / 2, sy / 2), (t / 2, sy / 2 + t)),
                     ((sx + t / 2, sy / 2), (t / 2, sy / 2 + t))]
            for i, ((cx, cy), (hx, hy)) in enumerate(walls):
                col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[hx, hy, h / 2], physicsClientId=cid)
                self.textured_prism(col, box_polygon(2 * hx, 2 * hy), h, [cx, cy, h / 2], "wall", seed * 16 + i)
            if w.room.ceiling:
                self.ceiling(sx, sy, h, 2.0, seed * 16 + 15)
        for i, o in enumerate(w.objects):
            self.build_object(o, seed * 16 + 4 + i if o.texture_seed is None else o.texture_seed)

    def textured_prism(self, collision: int, polygon, height: float, pos, style: str, seed: int,
                        orn=(0, 0, 0, 1), smooth: bool = False) -> int:
        """A static body whose visual is a prism with a texture wrapped once around it, unstretched."""
        pb, cid = self.pb, self.cid
        poly = np.asarray(polygon)
        perimeter = float(np.hypot(*(np.roll(poly, -1, 0) - poly).T).sum())
        px = 25.0 if self.world.outdoor else 100.0                  # texels per metre
        size = texture_size(perimeter, height, px, max_side=2048)
        vis = pb.createVisualShape(pb.GEOM_MESH, **prism_mesh(poly, height, smooth=smooth), physicsClientId=cid)
        tex = pb.loadTexture(str(texture_file(style, seed, *size)), physicsClientId=cid)
        return self.static(collision, vis, pos, orn, tex)

    def build_object(self, o: ObjectSpec, seed: int) -> None:
        pb, cid = self.pb, self.cid
        x, y = o.position
        a, b, h = o.size
        if o.shape == "box":
            col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[a / 2, b / 2, h / 2], physicsClientId=cid)
            style = "building" if self.world.outdoor else "wall"
            self.textured_prism(col, box_polygon(a, b), h, [x, y, h / 2], style, seed, quat_yaw(o.yaw))
        elif o.shape == "cylinder":
            col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=a / 2, height=h, physicsClientId=cid)
            self.textured_prism(col, circle_polygon(a / 2), h, [x, y, h / 2], "wall", seed, smooth=True)
        else:                                                       # tree: a trunk and a spherical crown
            crown = a / 2
            trunk_h = max(h - a, h * 0.3)
            tr = 0.075 * a
            col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=tr, height=trunk_h, physicsClientId=cid)
            self.textured_prism(col, circle_polygon(tr, 12), trunk_h, [x, y, trunk_h / 2], "bark", seed, smooth=True)
            vis = pb.createVisualShape(pb.GEOM_SPHERE, radius=crown, physicsClientId=cid)
            size = texture_size(math.pi * a, a, 25.0)
            tex = pb.loadTexture(str(texture_file("foliage", seed, *size)), physicsClientId=cid)
            self.static(-1, vis, [x, y, h - crown], texture=tex)
