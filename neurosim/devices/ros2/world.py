"""What a ``ros2`` device takes from a world file: the route, the room and the robot, for the
trainer and the metrics (a real robot's world file describes its room in the odometry frame)."""
from __future__ import annotations

from dataclasses import dataclass, field

from neurosim.route import Route
from neurosim.yamlio import load_file


@dataclass
class WorldFacts:
    route: Route | None = None
    summary: dict = field(default_factory=dict)
    camera: tuple[int, int] = (720, 96)
    camera_every: int = 1          # the camera's frame period in ticks (a pybullet world's camera.every)
    speed: float = 0.4
    max_turn: float = 60.0
    turn_gain: float = 3.0
    files: dict = field(default_factory=dict)    # {role: path} of the files read (the world, its robot)


def read_facts(base_dir, file: str | None, device: str) -> WorldFacts:
    """The facts of a ``pybullet`` or ``arena2d`` world file (none without a file)."""
    if file is None:
        return WorldFacts()
    from neurosim.devices import arena2d
    from neurosim.devices.pybullet_robot import schema as pb

    path = pb.find_world_file(base_dir, file, device)
    data = load_file(path)
    if isinstance(data, dict) and data.get("type") == "arena2d":
        w = arena2d.read_world(path)
        route = Route(w.route.points, w.route.closed)
        return WorldFacts(route, {"size": list(w.size), "landmarks": [list(p) for p in w.landmarks],
                                  "route_points": route.points.tolist(), "closed": route.closed},
                          files={"world": path})
    w = pb.read_world(path)
    robot_path = pb.find_robot_file(path, w.robot.file)
    robot = pb.read_robot(robot_path)
    route = Route(w.route.points, w.route.closed)
    summary = {"size": list(w.room.size), "route_points": route.points.tolist(), "closed": route.closed,
               "objects": [{"shape": o.shape, "position": list(o.position), "size": list(o.size), "yaw": o.yaw}
                           for o in w.objects],
               "robot_width": robot.width, "outdoor": w.outdoor, "walls": not w.outdoor}
    return WorldFacts(route, summary, (w.camera.width, w.camera.height), w.camera.every, w.robot.speed,
                      w.robot.max_turn, w.robot.turn_gain, files={"world": path, "robot": robot_path})
