"""The ros2 device against a rosbridge server that misbehaves: fake servers on 127.0.0.1 (free
ports) that publish good messages, then garbage, drop every connection or stop answering.

Each test starts its own server and stops it; every loop is bounded.
"""
from __future__ import annotations

import base64
import hashlib
import json
import logging
import socket
import struct
import threading
import time

import numpy as np
import pytest

pytest.importorskip("websockets")

from neurosim.cli import main  # noqa: E402
from neurosim.devices.ros2 import messages as m  # noqa: E402
from neurosim.devices.ros2 import protocol  # noqa: E402
from neurosim.devices.ros2.device import Ros2Robot  # noqa: E402
from tests.conftest import small_world  # noqa: E402

CAMERA = "/camera/image_raw/compressed"
ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]


def good(topic: str) -> dict:
    t = time.time()
    if topic == "/odom":
        return m.odometry_msg(1.0, 2.0, 30.0, t)
    if topic == "/imu":
        return m.imu_msg(30.0, t)
    return m.compressed_msg(np.full((40, 240), 128, np.uint8), t)


def publish(topic: str, msg) -> str:
    return json.dumps({"op": "publish", "topic": topic, "msg": msg})


class FakeBridge:
    """A rosbridge server publishing good messages at 20/s to what its clients subscribe to;
    ``misbehave(bridge, ws, connection number, round)`` runs before each round and returns True
    to end the connection."""

    def __init__(self, misbehave=None):
        from websockets.sync.server import serve

        self.misbehave, self.connections, self._stop = misbehave, 0, threading.Event()
        self.server = serve(self._handler, "127.0.0.1", 0, max_size=None, compression=None)
        self.url = f"ws://127.0.0.1:{self.server.socket.getsockname()[1]}"
        self._thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self._thread.start()

    def _handler(self, ws) -> None:
        self.connections += 1
        n, topics = self.connections, set()

        def read():
            try:
                for text in ws:
                    msg = json.loads(text)
                    if msg.get("op") == "subscribe":
                        topics.add(msg["topic"])
            except Exception:  # noqa: BLE001 - the connection closed
                pass

        threading.Thread(target=read, daemon=True).start()
        try:
            for k in range(10_000):
                if self._stop.is_set() or (self.misbehave is not None and self.misbehave(self, ws, n, k)):
                    return
                for topic in sorted(topics):
                    ws.send(publish(topic, good(topic)))
                time.sleep(0.05)
        except Exception:  # noqa: BLE001 - the client went away
            pass

    def stop(self) -> None:
        self._stop.set()
        self.server.shutdown()
        self._thread.join(5)


def device(url: str, **kw) -> Ros2Robot:
    dev = Ros2Robot("robot", Ros2Robot.Params(url=url, connect_timeout=5, **kw), ".")
    dev.reset(0, 1)
    return dev


def tick(dev: Ros2Robot) -> None:
    dev.invalidate()
    dev.observe()
    dev.act({"heading": 10.0})
    dev.advance(0.1)
    time.sleep(0.05)


HOSTILE = [
    "[" * 100_000 + "]" * 100_000,                                           # nested too deep for json
    '{"op": "publish", "topic": "/odom", "msg": ' + '{"a": ' * 50_000 + "1" + "}" * 50_001,
    publish("/odom", {"pose": {"pose": {"position": {"x": 10 ** 400, "y": 0}}}}),   # float() overflows
    publish("/imu", {"orientation": {"x": 0, "y": 0, "z": 10 ** 400, "w": 1}}),
    publish("/imu", {"orientation": {"x": 0, "y": 0, "z": 1e200, "w": 1e200}}),     # its norm overflows
    publish(CAMERA, {"format": "png", "data": ""}),                                # OpenCV asserts
    publish(CAMERA, {"format": "x" * 100_000, "data": base64.b64encode(b"not an image").decode()}),
    publish(CAMERA, m.compressed_msg(np.zeros((1, 40_000), np.uint8), 0.0)),     # too wide for cv2.remap
]


def test_hostile_messages_are_counted_and_never_cost_the_connection(capsys):
    sent = []

    def hostile(bridge, ws, n, k):
        if k == 10:
            for text in HOSTILE:
                ws.send(text)
            sent.append(time.monotonic())

    bridge = FakeBridge(hostile)
    dev = device(bridge.url, unwrap={"centre": [120, 20], "radius_top": 19, "radius_bottom": 2})
    try:
        tick(dev)                                             # the first tick connects
        for _ in range(40):
            tick(dev)
            if sent and sum(dev.client.problems.values()) >= len(HOSTILE):
                break
        p = dev.client.problems
        assert p["garbage from the bridge"] == 2 and p["bad message on /odom"] == 1, dict(p)
        assert p["bad message on /imu"] == 2 and p[f"bad message on {CAMERA}"] == 3, dict(p)
        assert dev.client.connections == 1 and bridge.connections == 1   # no reconnection
        for _ in range(3):                                    # still working, on good values
            tick(dev)
        obs = dev.observe()
        assert obs["heading"][0] == pytest.approx(30.0) and np.isfinite(dev.pose()).all()
    finally:
        dev.close()
        bridge.stop()
    err = capsys.readouterr().err
    assert "the image data is empty" in err and "not a rotation quaternion" in err and "SHRT_MAX" in err
    assert "lost the connection" not in err and "Traceback" not in err
    assert max(len(line) for line in err.splitlines()) < 600          # a 100 kB field is cut short


def test_a_bridge_that_drops_every_connection_ends_the_run_within_its_retries(capsys):
    def drop_after_the_first(bridge, ws, n, k):
        if n > 1 or k > 20:
            ws.close()
            return True

    bridge = FakeBridge(drop_after_the_first)
    dev = device(bridge.url, retries=3, backoff=0.05, backoff_max=0.1)
    t0 = time.monotonic()
    try:
        tick(dev)
        end = time.monotonic() + 15
        while dev.done() is None and time.monotonic() < end:
            tick(dev)
        assert dev.done() is not None, f"{bridge.connections} connections in 15 s and still reconnecting"
    finally:
        dev.close()
        bridge.stop()
    assert time.monotonic() - t0 < 10
    assert "after 3 reconnection attempts" in dev.done() and "s after connecting" in dev.done()
    assert "Traceback" not in capsys.readouterr().err


def test_a_bridge_that_drops_every_connection_at_the_start_is_named_so(tmp_path, capsys):
    def drop(bridge, ws, n, k):
        ws.close()
        return True

    bridge = FakeBridge(drop)
    try:
        rc = main(["run", str(ROOT / "scripts" / "perac_nav_ros.yaml"), "--quiet", "--out", str(tmp_path / "x"),
                   "--set", f"devices.robot.url={bridge.url}", "--set", f"devices.robot.world={json.dumps(str(small_world(tmp_path)))}",
                   "--set", "devices.robot.connect_timeout=3", "--set", "devices.robot.backoff=0.05",
                   "--set", "devices.robot.backoff_max=0.1", "--steps", "5"])
    finally:
        bridge.stop()
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err
    assert "no message on" in err and "check the topic names" not in err
    assert "reconnection attempts" in err or "the bridge closed the connection" in err


# -- a bridge that stops answering (its process frozen): a websocket server by hand ---------------
def frame(text: str) -> bytes:
    data = text.encode()
    head = struct.pack("!BBH", 0x81, 126, len(data)) if len(data) < 65536 else struct.pack("!BBQ", 0x81, 127, len(data))
    return head + data


def handshake(conn: socket.socket) -> None:
    req = b""
    while b"\r\n\r\n" not in req:
        chunk = conn.recv(4096)
        if not chunk:
            raise OSError("closed")
        req += chunk
    key = next(line.split(b":", 1)[1].strip() for line in req.split(b"\r\n")
               if line.lower().startswith(b"sec-websocket-key"))
    accept = base64.b64encode(hashlib.sha1(key + b"258EAFA5-E914-47DA-95CA-C5AB0DC85B11").digest()).decode()
    conn.sendall(("HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                  f"Sec-WebSocket-Accept: {accept}\r\n\r\n").encode())


class FrozenBridge:
    """One connection: 1 s of good messages, then nothing read, nothing answered (for 8 s)."""

    def __init__(self):
        self.srv = socket.socket()
        self.srv.bind(("127.0.0.1", 0))
        self.srv.listen(4)
        self.srv.settimeout(5)
        self.url = f"ws://127.0.0.1:{self.srv.getsockname()[1]}"
        self.frozen = threading.Event()
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        try:
            conn, _ = self.srv.accept()
            handshake(conn)
            for _ in range(20):
                for topic in ("/odom", "/imu", CAMERA):
                    conn.sendall(frame(publish(topic, good(topic))))
                time.sleep(0.05)
            self.frozen.set()
            time.sleep(8)
            conn.close()
        except OSError:
            pass


def test_a_bridge_that_stops_answering_is_lost_without_a_traceback(monkeypatch, capsys, caplog):
    monkeypatch.setattr(protocol, "PING", 0.3)
    bridge = FrozenBridge()
    dev = device(bridge.url, retries=0)
    try:
        tick(dev)
        assert bridge.frozen.wait(5)
        end = time.monotonic() + 5
        while dev.client.connected.is_set() and time.monotonic() < end:
            time.sleep(0.05)
        assert not dev.client.connected.is_set(), "a bridge silent for 2 x PING is not seen as lost"
    finally:
        dev.close()
        bridge.srv.close()
    err = capsys.readouterr().err
    assert "keepalive ping timeout" in err and "Traceback" not in err, err
    # websockets logs the timeout with its traceback; outside pytest (no handler on the root logger)
    # logging's last resort printed it on stderr: it goes to a logger that stops it
    assert not [r for r in caplog.records if r.name.startswith("websockets")], caplog.text
    assert not protocol.QUIET.propagate and protocol.QUIET.handlers


def test_closing_the_device_on_a_bridge_that_stopped_answering_is_prompt():
    bridge = FrozenBridge()
    dev = device(bridge.url)
    try:
        tick(dev)
        assert bridge.frozen.wait(5) and dev.client.connected.is_set()
    finally:
        t0 = time.monotonic()
        dev.close()                                       # zero commands, then the closing handshake
        took = time.monotonic() - t0
        bridge.srv.close()
    assert took < 3, f"close() took {took:.1f} s"
