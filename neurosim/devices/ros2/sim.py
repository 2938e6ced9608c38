"""``neurosim robot-sim WORLD``: a simulated robot served behind the rosbridge v2 protocol.

The ``pybullet`` device (a ``pybullet`` world file) or the ``arena2d`` device (an ``arena2d`` one)
runs in wall-clock time, one step every ``1 / rate`` s, and a websocket server on
``host:port`` (127.0.0.1 unless asked otherwise) speaks to any rosbridge client:
``advertise``, ``publish``, ``subscribe`` and ``unsubscribe`` are handled, anything else gets a
``status`` error back. Topics (ROS conventions):

* ``/cmd_vel`` (in): ``geometry_msgs/msg/Twist`` or ``TwistStamped``. As a base controller does,
  the robot stops when no command came for ``cmd_timeout`` (0.5 s);
* ``/camera/image_raw/compressed`` (``CompressedImage``, png) and ``/camera/image_raw``
  (``Image``, mono8): the panorama, at ``camera_rate`` (pybullet worlds);
* ``/imu`` (``Imu``, the compass heading) and ``/odom`` (``Odometry``: the ground-truth pose in
  the world frame, which the simulated trainer needs), every step.

A message is built only when some client subscribes to its topic.
"""
from __future__ import annotations

import json
import math
import socket
import sys
import threading
import time
from collections import deque
from pathlib import Path

import numpy as np

from neurosim.devices.ros2 import messages as m
from neurosim.wrap import wrap360
from neurosim.yamlio import load_file

CAMERA, RAW, IMU_TOPIC, ODOM, CMD = "/camera/image_raw/compressed", "/camera/image_raw", "/imu", "/odom", "/cmd_vel"
#: what a client can subscribe to
PUBLISHED = (ODOM, IMU_TOPIC, CAMERA, RAW)


class _Client:
    """A connected client. The simulation thread only posts (:meth:`post`) to a short queue (a slow client
    loses its oldest messages); the client's own writer thread (:meth:`write_loop`) sends them, so a
    client that stops reading never holds up the simulation or the other clients."""

    #: messages queued for a client at most
    QUEUE = 8

    def __init__(self, ws):
        self.ws = ws
        self.topics: set[str] = set()
        self.lock = threading.Lock()
        self.queue: deque[str] = deque(maxlen=self.QUEUE)
        self.wake = threading.Condition()
        self.closed = self.busy = False

    def send(self, text: str) -> None:
        try:
            with self.lock:
                self.ws.send(text)
        except Exception:  # noqa: BLE001 - a client gone; its handler cleans up
            pass

    def post(self, text: str) -> None:
        """Queue ``text`` for the writer thread; never blocks."""
        with self.wake:
            self.queue.append(text)
            self.wake.notify()

    def write_loop(self) -> None:
        while True:
            with self.wake:
                while not self.queue and not self.closed:
                    self.wake.wait()
                if self.closed:
                    return
                text, self.busy = self.queue.popleft(), True
            self.send(text)
            with self.wake:
                self.busy = False

    def close(self) -> None:
        """Stop the writer; a writer stuck in a send (a client that stopped reading) has its socket
        shut, which ends the send at once."""
        with self.wake:
            self.closed, stuck = True, self.busy
            self.wake.notify()
        if stuck:
            try:
                self.ws.socket.shutdown(socket.SHUT_RDWR)
            except Exception:  # noqa: BLE001 - already gone
                pass


class RobotSim:
    """A simulated robot and its rosbridge server.

    Parameters
    ----------
    world : path
        A ``pybullet`` or ``arena2d`` world file.
    host, port : str, int
        Where to listen (port 0: any free port, see :attr:`port`).
    rate, camera_rate : float
        Simulation steps and camera frames per second.
    cmd_timeout : float
        s without a command after which the robot stops.
    """

    #: How many of the last commands :attr:`commands` keeps.
    KEPT_COMMANDS = 6000

    def __init__(self, world, host: str = "127.0.0.1", port: int = 9090, rate: float = 20.0,
                 camera_rate: float = 5.0, cmd_timeout: float = 0.5, seed: int = 0):
        from neurosim.devices.arena2d import Arena2D
        from neurosim.devices.pybullet_robot import PyBulletRobot

        path = Path(world)
        data = load_file(path)
        self.kind = data.get("type") if isinstance(data, dict) else None
        cls = Arena2D if self.kind == "arena2d" else PyBulletRobot
        self.device = cls("robot", cls.Params(file=str(path.resolve())), str(path.parent))
        self.device.reset(seed, 1)
        self.host, self._port, self.rate, self.camera_rate, self.cmd_timeout = host, port, rate, camera_rate, cmd_timeout
        self.clients: set[_Client] = set()
        self.muted: set[str] = set()                 # topics not published (tests: a camera that stops)
        # (time, linear, angular deg/s) of the last commands received (a minute at 100 a second): a
        # server left running for days keeps a bounded memory
        self.commands: deque[tuple[float, float, float]] = deque(maxlen=self.KEPT_COMMANDS)
        self._cmd = (0.0, 0.0, -math.inf)
        self.last_command: dict | None = None        # the last /cmd_vel message, as received
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._server = None
        self._threads: list[threading.Thread] = []
        self.steps = 0

    @property
    def port(self) -> int:
        return self._server.socket.getsockname()[1] if self._server is not None else self._port

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    # -- serving ------------------------------------------------------------------------------------
    def start(self) -> "RobotSim":
        from websockets.sync.server import serve

        self._server = serve(self._serve_client, self.host, self._port, max_size=2 ** 20, compression=None,
                             close_timeout=1)
        for target, name in ((self._server.serve_forever, "robot-sim server"), (self._sim_loop, "robot-sim")):
            t = threading.Thread(target=target, name=name, daemon=True)
            t.start()
            self._threads.append(t)
        return self

    def stop(self) -> None:
        """Stop serving at once (the clients see the connection drop) and stop the simulation."""
        self._stop.set()
        with self._lock:
            clients = list(self.clients)
        for c in clients:
            c.close()
        if self._server is not None:
            self._server.shutdown()
        for t in self._threads:
            t.join(timeout=5)
        self.device.close()

    def _serve_client(self, ws) -> None:
        client = _Client(ws)
        threading.Thread(target=client.write_loop, name="robot-sim writer", daemon=True).start()
        with self._lock:
            self.clients.add(client)
        try:
            for text in ws:
                self._on_message(client, text)
        except Exception:  # noqa: BLE001 - the connection dropped
            pass
        finally:
            with self._lock:
                self.clients.discard(client)
            client.close()

    def _status(self, client: _Client, level: str, text: str) -> None:
        client.send(json.dumps({"op": "status", "level": level, "msg": text}))

    def _on_message(self, client: _Client, text) -> None:
        try:
            msg = json.loads(text)
            op = msg["op"]
        except (ValueError, TypeError, KeyError):
            self._status(client, "error", f"not a rosbridge message: {str(text)[:80]!r}")
            return
        topic = msg.get("topic")
        if op == "subscribe" and topic in PUBLISHED:
            client.topics.add(topic)
        elif op == "subscribe":                 # not kept: names of any size would fill the memory
            self._status(client, "warning", f"robot-sim publishes {', '.join(PUBLISHED)}, not {str(topic)[:80]!r}")
        elif op == "unsubscribe" and isinstance(topic, str) and topic in client.topics:
            client.topics.discard(topic)
        elif op == "unsubscribe":
            self._status(client, "warning", f"robot-sim: {str(topic)[:80]!r} is not subscribed (robot-sim "
                                            f"publishes {', '.join(PUBLISHED)})")
        elif op in ("advertise", "unadvertise"):
            pass
        elif op == "publish" and topic == CMD:
            try:
                lin, ang = m.twist_from_msg(msg.get("msg"))
            except ValueError as exc:
                self._status(client, "error", f"{CMD}: {exc}")
                return
            now = time.monotonic()
            with self._lock:
                self.last_command = msg.get("msg")
                self._cmd = (lin, ang, now)
                self.commands.append((now, lin, ang))
        elif op == "publish":
            self._status(client, "warning", f"robot-sim: nobody listens to {topic!r}")
        else:
            self._status(client, "error", f"robot-sim does not handle op {op!r}")

    def subscribed(self, topic: str) -> list[_Client]:
        with self._lock:
            return [c for c in self.clients if topic in c.topics]

    def _publish(self, topic: str, make) -> None:
        if topic in self.muted:
            return
        clients = self.subscribed(topic)
        if clients:
            text = json.dumps({"op": "publish", "topic": topic, "msg": make()})
            for c in clients:
                c.post(text)

    def inject(self, text: str) -> None:
        """Send raw text to every client (tests: garbage from a broken bridge)."""
        with self._lock:
            clients = list(self.clients)
        for c in clients:
            c.send(text)

    # -- simulating ---------------------------------------------------------------------------------
    def _sim_loop(self) -> None:
        period = 1.0 / self.rate
        every = max(1, round(self.rate / self.camera_rate))
        next_t = time.monotonic()
        while not self._stop.is_set():
            with self._lock:
                lin, ang, t_cmd = self._cmd
            if time.monotonic() - t_cmd > self.cmd_timeout:      # the base controller's command timeout
                lin, ang = 0.0, 0.0
            self._step(lin, ang, period)
            now = time.time()
            x, y, h = (float(v) for v in self.device.pose()[0])
            self._publish(ODOM, lambda: m.odometry_msg(x, y, h, now, lin, ang))
            self._publish(IMU_TOPIC, lambda: m.imu_msg(self._compass(h), now))
            if self.kind != "arena2d" and self.steps % every == 0:
                self._publish_camera(now)
            self.steps += 1
            next_t += period
            lag = next_t - time.monotonic()
            if lag > 0:
                self._stop.wait(lag)
            elif lag < -period:                                   # far behind: do not try to catch up
                next_t = time.monotonic()

    def _step(self, lin: float, ang: float, dt: float) -> None:
        dev = self.device
        if self.kind == "arena2d":                 # constant speed unicycle: turn, and stand still on a zero twist
            if lin == 0.0 and ang == 0.0:
                return
            dev.act({"heading": np.array([dev.pose()[0, 2] + ang * dt])})
        else:
            dev.act({"linear": np.array([lin]), "angular": np.array([ang])})
        dev.advance(dt)

    def _compass(self, h: float) -> float:
        noise = getattr(getattr(self.device.world, "robot", None), "compass_noise", 0.0)
        return float(wrap360(h + self.device.rng.normal(0.0, noise))) if noise else h

    def _publish_camera(self, now: float) -> None:
        want_c, want_r = CAMERA not in self.muted and self.subscribed(CAMERA), RAW not in self.muted and self.subscribed(RAW)
        if not (want_c or want_r):
            return
        grey = m.to_uint8(self.device.render()[0])
        self._publish(CAMERA, lambda: m.compressed_msg(grey, now))
        self._publish(RAW, lambda: m.image_msg(grey, now))


def robot_sim_command(*, world, host="127.0.0.1", port=9090, rate=20.0, camera_rate=5.0, cmd_timeout=0.5) -> int:
    """``neurosim robot-sim``: serve a simulated robot behind rosbridge until Ctrl-C."""
    sim = RobotSim(world, host, port, rate, camera_rate, cmd_timeout)
    try:
        sim.start()
    except OSError as exc:
        sim.device.close()
        from neurosim.errors import Loc, NetworkError
        raise NetworkError(f"cannot listen on {host}:{port}: {exc.strerror or exc}", Loc("command line"),
                           key="--port") from None
    topics = [CMD + " (in)", ODOM, IMU_TOPIC] + ([CAMERA, RAW] if sim.kind != "arena2d" else [])
    print(f"robot-sim: {world} on {sim.url} ({sim.rate:g} steps/s); topics {', '.join(topics)}; "
          f"Ctrl-C stops", flush=True)
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        print("robot-sim: stopped", file=sys.stderr)
    finally:
        sim.stop()
    return 0
