"""``ros2``: a robot reached through rosbridge (a real ROS 2 robot, or ``neurosim robot-sim``).

It gives the vision groups what the ``pybullet`` device gives — ``sense()`` ->
``{"panorama": (1, H, W) float32 grey levels in [0, 1], "heading": (1,) degrees}`` — from a camera
topic (:mod:`neurosim.devices.ros2.camera`) and a heading topic (``Imu`` orientation or
``Odometry``), and its ``pose()`` from an odometry topic (what the simulated trainer and the
metrics use). ``act()`` takes the same commands as the ``pybullet`` device (``heading``, or
``linear`` and ``angular``); a desired heading becomes a ``Twist`` by the same controller (turn
rate ``clip(turn_gain * error, +-max_turn)``, forward ``speed * max(cos(error), 0)``), recomputed
from the latest heading at every command sent.

Safety (docs/ros2.md): commands leave at ``cmd_rate`` (and at once when the network acts); a zero
``Twist`` is sent instead whenever the perception the network acted on (camera, heading,
odometry), or the latest heading, is older than ``timeout``, when the network has not acted for
``timeout`` (paused, hung, between phases), on ``pause()`` (the run calls it on every exit path)
and on ``close()``. A lost connection is retried with back-off, and the run does not tick
meanwhile (``advance`` waits: no learning on a frozen world); after ``retries`` failures
:meth:`done` says why and the run stops, saving everything.

Everything is read in one snapshot per tick (at the first ``sense()`` or ``pose()``), so a tick sees
one consistent state and a recording of it replays exactly (:mod:`neurosim.devices.replay`).
"""
from __future__ import annotations

import math
import sys
import threading
import time
from urllib.parse import urlsplit
from typing import Literal, Optional

import numpy as np
from pydantic import field_validator

from neurosim.device import Device, Sensor
from neurosim.devices.ros2 import messages as m
from neurosim.devices.ros2.camera import Unwrap, to_panorama
from neurosim.devices.ros2.protocol import BridgeClient
from neurosim.devices.ros2.world import WorldFacts, read_facts
from neurosim.errors import Loc, NetworkError
from neurosim.params import Field, Params
from neurosim.registry import device_type
from neurosim.route import LapCounter
from neurosim.wrap import wrap180


class UnwrapSpec(Params):
    centre: tuple[float, float] = Field(..., description="centre of the mirror in the image [x, y], pixels "
                                                          "(x right, y down)")
    radius_top: float = Field(..., gt=0, description="radius (pixels) seen on the panorama's top row")
    radius_bottom: float = Field(..., ge=0, description="radius (pixels) seen on the panorama's bottom row")
    forward: float = Field(90.0, description="direction of the robot's front in the image, degrees counter-"
                                             "clockwise from the image's +x axis as displayed (90: up)")
    mirror: bool = Field(False, description="the image is mirrored (the robot's left appears clockwise)")



@device_type("ros2")
class Ros2Robot(Device):
    """A robot behind a rosbridge v2 websocket (see the module docstring). Batch 1 only."""

    realtime = True
    file_params = {"world": "world"}          # a robot file is read from the world's, as it names it

    class Params(Params):
        url: str = Field("ws://127.0.0.1:9090", pattern=r"^wss?://", description="the rosbridge server")

        @field_validator("url")
        @classmethod
        def _url(cls, v):
            # a malformed address (an unclosed IPv6 bracket, a port beyond 65535) is a mistake in the
            # file, not a server that is down
            try:
                parts = urlsplit(v)
                parts.port
            except ValueError as exc:
                raise ValueError(f"not a websocket address: {exc}") from None
            if not parts.hostname:
                raise ValueError("not a websocket address: no host")
            return v
        world: Optional[str] = Field(None, description="a world file (pybullet or arena2d) giving the route, room "
                                                       "and robot width in the odometry frame, for the trainer "
                                                       "and the metrics (relative to the network file, else "
                                                       "robots/worlds/); null: no route")
        cmd_topic: str = Field("/cmd_vel", description="velocity commands")
        cmd_type: Literal[m.TWIST, m.TWIST_STAMPED] = Field(m.TWIST, description="Twist, or TwistStamped (as "
                                                                                 "diff_drive_controller expects)")
        cmd_frame: str = Field("base_link", description="frame_id of TwistStamped commands")
        cmd_rate: float = Field(20.0, gt=0, le=200, description="commands per second (the zero ones included)")
        camera_topic: str = Field("/camera/image_raw/compressed", description="the camera")
        camera_type: Literal[m.COMPRESSED, m.IMAGE] = Field(m.COMPRESSED, description="CompressedImage or Image")
        heading_topic: str = Field("/imu", description="the heading (compass)")
        heading_type: Literal[m.IMU, m.ODOMETRY] = Field(m.IMU, description="Imu (orientation) or Odometry")
        odom_topic: Optional[str] = Field("/odom", description="odometry (nav_msgs/msg/Odometry): the pose for "
                                                               "the trainer and the metrics; null: none")
        width: Optional[int] = Field(None, ge=16, le=4096, description="panorama columns (default: the world "
                                                                       "file's camera, else 720)")
        height: Optional[int] = Field(None, ge=4, le=1024, description="panorama rows (default: the world "
                                                                       "file's camera, else 96)")
        unwrap: Optional[UnwrapSpec] = Field(None, description="unwrap an omnidirectional image (null: the "
                                                               "camera is panoramic already)")
        yaw_offset: float = Field(0.0, description="relative azimuth (deg, counter-clockwise) of a panoramic "
                                                   "image's middle column")
        speed: Optional[float] = Field(None, gt=0, le=5, description="forward speed, m/s (default: the world "
                                                                     "file's robot, else 0.4)")
        max_turn: Optional[float] = Field(None, gt=0, le=720, description="maximum turn rate, deg/s (default: "
                                                                          "the world file's, else 60)")
        turn_gain: Optional[float] = Field(None, gt=0, le=50, description="turn rate = turn_gain x heading "
                                                                          "error (1/s) (default: the world "
                                                                          "file's, else 3)")
        timeout: float = Field(0.5, gt=0, le=10, description="s: perception older than this, or no action of "
                                                             "the network for this long, sends zero commands")
        connect_timeout: float = Field(10.0, gt=0, description="s: to connect and receive every topic once")
        retries: int = Field(5, ge=0, le=100, description="reconnection attempts before the run stops")
        backoff: float = Field(0.5, gt=0, description="s: first wait between attempts, doubled up to backoff_max")
        backoff_max: float = Field(4.0, gt=0, description="s: longest wait between attempts")

    def __init__(self, name: str, params, base_dir: str = "."):
        super().__init__(name, params, base_dir)
        p = self.p
        self.facts: WorldFacts = read_facts(base_dir, p.world, name)
        self.width = p.width or self.facts.camera[0]
        self.height = p.height or self.facts.camera[1]
        self.speed = p.speed or self.facts.speed
        self.max_turn = p.max_turn or self.facts.max_turn
        self.turn_gain = p.turn_gain or self.facts.turn_gain
        u = p.unwrap
        self.unwrap = None if u is None else Unwrap(u.centre, u.radius_top, u.radius_bottom, self.width,
                                                    self.height, u.forward, u.mirror)
        self.client = BridgeClient(p.url, p.retries, p.backoff, p.backoff_max,
                                   open_timeout=min(3.0, p.connect_timeout), report=self._report)
        self._lock = threading.Lock()
        self._latest: dict[str, tuple] = {}          # topic role -> (arrival time, value, sequence number)
        self._seq = 0
        self._snap: dict | None = None
        # the network's last command: (kind, a, b, when, perception time, image seq, image arrival, tick
        # time) with (a, b) = (linear, angular) for a twist, (desired heading, speed) for a heading
        self._cmd: tuple | None = None
        self._paused = True
        self._wake = threading.Event()
        self._publisher: threading.Thread | None = None
        self._stop = threading.Event()
        self.stats = {"commands": 0, "zero_stale": 0, "zero_idle": 0, "zero_paused": 0, "not_sent": 0,
                      "stale_ticks": 0, "disconnected_s": 0.0}
        self.latencies: list[float] = []
        self._reported_seq = -1
        self._send_times: list[float] = []
        self._laps: LapCounter | None = None
        self._online = False
        self._sensed = (-1, 0.0, 0.0)                  # (image seq, arrival, tick time) last read by a group

    def _report(self, text: str) -> None:
        print(f"warning: device {self.name!r} ({self.p.url}): {text}", file=sys.stderr)

    # -- incoming messages (the client's thread) --------------------------------------------------
    def _store(self, role: str, value) -> None:
        with self._lock:
            self._seq += 1
            self._latest[role] = (time.perf_counter(), value, self._seq)

    def _on_camera(self, msg) -> None:
        arrival = time.perf_counter()
        grey = m.decode_image(msg, self.p.camera_type)
        pano = to_panorama(grey, self.width, self.height, self.unwrap, self.p.yaw_offset)
        with self._lock:
            self._seq += 1
            self._latest["camera"] = (arrival, pano, self._seq)

    def _on_heading(self, msg) -> None:
        self._store("heading", m.heading_from(msg, self.p.heading_type))

    def _on_odom(self, msg) -> None:
        self._store("odom", m.pose_from_odometry(msg))

    def _topics(self) -> list[tuple[str, str, str, object]]:
        p = self.p
        out = [("camera", p.camera_topic, p.camera_type, self._on_camera),
               ("heading", p.heading_topic, p.heading_type, self._on_heading)]
        if p.odom_topic:
            out.append(("odom", p.odom_topic, m.ODOMETRY, self._on_odom))
        return out

    # -- the device contract ----------------------------------------------------------------------
    def reset(self, seed: int, batch: int = 1, poses: np.ndarray | None = None) -> None:
        where = Loc(self.p.url)
        if batch != 1:
            raise NetworkError(f"device {self.name!r}: a ros2 robot is one robot (batch 1, got {batch})", where)
        if poses is not None:
            raise NetworkError(f"device {self.name!r}: a ros2 robot cannot be put at a pose (basin analyses need "
                               f"a simulated device)", where)
        super().reset(seed, batch, poses)
        self._cmd = None
        self._paused = True
        self._laps = None
        self._online = False          # connected at the first tick: `neurosim check` never needs the robot

    def _go_online(self) -> None:
        """Connect (or wait for the connection) and start counting laps from the robot's pose."""
        self._connect(Loc(self.p.url))
        self._online = True
        pose = self._latest["odom"][1] if "odom" in self._latest else None
        self._laps = LapCounter(self.facts.route, np.array([pose[:2]])) if (pose and self.facts.route is not None) else None

    def _connect(self, where: Loc) -> None:
        end = time.monotonic() + self.p.connect_timeout
        if self.client.failed is not None or self._publisher is None:
            self.client.start()
            for role, topic, kind, cb in self._topics():
                self.client.subscribe(topic, kind, cb)
            self.client.advertise(self.p.cmd_topic, self.p.cmd_type)
        if not self.client.wait_connected(self.p.connect_timeout):
            self.client.close()
            raise NetworkError(f"device {self.name!r}: cannot connect to the rosbridge server "
                               f"({self.client.failed or self.client.last_error or 'timed out'}); is it running "
                               f"(ros2 launch rosbridge_server rosbridge_websocket_launch.xml, or neurosim "
                               f"robot-sim WORLD)?", where, key="url")
        missing = [t for role, t, _, _ in self._topics() if role not in self._latest]
        while missing and time.monotonic() < end and self.client.failed is None:
            time.sleep(0.02)
            missing = [t for role, t, _, _ in self._topics() if role not in self._latest]
        if missing:
            lost = self.client.connections > 1 or not self.client.connected.is_set()
            hint = (self.client.failed or f"the bridge closed the connection: {self.client.last_error}") if lost \
                else "check the topic names and types"
            self.client.close()
            raise NetworkError(f"device {self.name!r}: no message on {', '.join(missing)} within "
                               f"{self.p.connect_timeout:g} s ({hint})", where)
        if self._publisher is None:
            self._stop.clear()
            self._publisher = threading.Thread(target=self._publish_loop, name=f"{self.name} commands", daemon=True)
            self._publisher.start()

    def invalidate(self) -> None:
        super().invalidate()
        self._snap = None

    def _snapshot(self) -> dict:
        """The state of every topic, read once per tick."""
        if not self._online:
            self._go_online()
        if self._snap is None:
            with self._lock:
                latest = dict(self._latest)
            now = time.perf_counter()
            cam_t, pano, cam_seq = latest["camera"]
            times = [t for t, _, _ in latest.values()]
            self._snap = {"panorama": m.to_float(pano)[None], "heading": np.array([latest["heading"][1]]),
                          "pose": np.array([latest["odom"][1]]) if "odom" in latest else None,
                          "basis": min(times), "image": (cam_seq, cam_t), "time": now}
            if now - self._snap["basis"] > self.p.timeout:
                self.stats["stale_ticks"] += 1
        return self._snap

    def sensors(self) -> dict[str, Sensor]:
        return {"panorama": Sensor((self.height, self.width), every=self.facts.camera_every),
                "heading": Sensor(())}

    def sense(self) -> dict[str, np.ndarray]:
        s = self._snapshot()
        self._sensed = s["image"] + (s["time"],)         # the image a group read (for the latency)
        return {"panorama": s["panorama"].copy(), "heading": s["heading"].copy()}

    def pose(self) -> np.ndarray:
        s = self._snapshot()
        if s["pose"] is None:
            raise NotImplementedError
        return s["pose"].copy()

    def act(self, commands: dict) -> None:
        s = self._snapshot()
        speed = float(np.asarray(commands.get("speed", self.speed), float).reshape(-1)[0])
        if "linear" in commands or "angular" in commands:
            cmd = ("twist", float(np.asarray(commands.get("linear", speed)).reshape(-1)[0]),
                   float(np.asarray(commands.get("angular", 0.0)).reshape(-1)[0]))
        elif "heading" in commands:
            cmd = ("heading", float(np.asarray(commands["heading"], float).reshape(-1)[0]), speed)
        else:
            return
        self._cmd = (*cmd, time.perf_counter(), s["basis"], *self._sensed)
        self._paused = False
        self._wake.set()                                 # leave now: the latency counts from here

    def advance(self, dt: float) -> None:
        s = self._snapshot()
        if self._laps is not None and s["pose"] is not None:
            self._laps.update(s["pose"][:, :2])
        if not self.client.connected.is_set():          # no ticks on a lost robot: wait for it (or for done())
            t0 = time.perf_counter()
            while not self.client.connected.is_set() and self.client.failed is None:
                time.sleep(0.02)
            self.stats["disconnected_s"] += time.perf_counter() - t0

    def laps(self) -> np.ndarray:
        return self._laps.laps() if self._laps is not None else np.zeros(1)

    def route(self):
        return self.facts.route

    def files(self) -> dict:
        return dict(self.facts.files)

    def pause(self) -> None:
        self._paused = True
        self._wake.set()

    def done(self) -> str | None:
        if self.client.failed:
            return f"device {self.name!r}: {self.client.failed}"
        return None

    # -- commands (the publisher's thread) --------------------------------------------------------
    def command_now(self, now: float) -> tuple[float, float, str]:
        """(linear m/s, angular deg/s, why) of the command to send at time ``now``."""
        cmd = self._cmd
        if self._paused or cmd is None:
            return 0.0, 0.0, "paused"
        kind, a, b, acted, basis = cmd[:5]           # twist: linear, angular; heading: desired, speed
        with self._lock:
            heading = self._latest.get("heading")
        if now - acted > self.p.timeout:
            return 0.0, 0.0, "idle"
        if now - basis > self.p.timeout or heading is None or now - heading[0] > self.p.timeout:
            return 0.0, 0.0, "stale"
        if kind == "twist":
            return a, b, "ok"
        err = float(np.nan_to_num(wrap180(a - heading[1])))            # NaN (no wish yet): straight on
        angular = float(np.clip(self.turn_gain * err, -self.max_turn, self.max_turn))
        return b * float(np.clip(math.cos(math.radians(err)), 0.0, 1.0)), angular, "ok"

    def _publish_loop(self) -> None:
        period = 1.0 / self.p.cmd_rate
        while not self._stop.is_set():
            self._wake.wait(period)
            self._wake.clear()
            self._send()

    def _send(self) -> bool:
        now = time.perf_counter()
        lin, ang, why = self.command_now(now)
        cmd = self._cmd
        msg = m.command_msg(self.p.cmd_type, lin, ang, time.time(), self.p.cmd_frame)
        if not self.client.publish(self.p.cmd_topic, msg):
            self.stats["not_sent"] += 1
            return False
        left = time.perf_counter()
        self.stats["commands"] += 1
        if why != "ok":
            self.stats[f"zero_{why}"] += 1
        elif cmd is not None and cmd[5] not in (self._reported_seq, -1):
            self._reported_seq = cmd[5]
            self.latencies.append((left - cmd[6], left - cmd[7]))
        self._send_times.append(left)
        return True

    def close(self) -> None:
        self._paused = True
        self._stop.set()
        if self._publisher is not None:
            self._publisher.join(timeout=2)
            self._publisher = None
        if self.client.connected.is_set():
            for _ in range(3):                           # a zero command, more than once: it must arrive
                self._send()
        self.client.close()

    # -- facts ------------------------------------------------------------------------------------
    def summary(self) -> dict:
        out = dict(self.facts.summary)
        out["camera"] = {"width": self.width, "height": self.height}
        return out

    def metrics(self) -> dict:
        lat = np.asarray(self.latencies).reshape(-1, 2) * 1e3
        sends = np.diff(np.asarray(self._send_times)) if len(self._send_times) > 1 else np.zeros(0)
        out = {"commands_sent": self.stats["commands"],
               "zero_commands": {k[5:]: v for k, v in self.stats.items() if k.startswith("zero_")},
               "commands_not_sent": self.stats["not_sent"], "stale_ticks": self.stats["stale_ticks"],
               "disconnected_s": round(self.stats["disconnected_s"], 3),
               "connections": self.client.connections,
               "bridge_problems": dict(self.client.problems)}
        if len(sends):
            out["command_rate_hz"] = round(float(1.0 / np.median(sends)), 2)
        for i, key in enumerate(("latency_image_to_command_ms", "latency_tick_to_command_ms")):
            if len(lat):                  # image arrival (or the tick reading it) -> its first command leaving
                out[key] = {"median": round(float(np.median(lat[:, i])), 2),
                            "p95": round(float(np.percentile(lat[:, i], 95)), 2), "n": int(len(lat))}
        return out
