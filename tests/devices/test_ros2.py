"""The ros2 device against ``neurosim robot-sim`` in the same test session: real websocket traffic
on 127.0.0.1 (free ports), the rosbridge v2 protocol both ways.

The simulated robot is robots/worlds/room_small.yaml with a small camera (240 x 40, as in
tests/test_perac_nav.py); runs are a few seconds of wall clock each (the device is real-time).
"""
from __future__ import annotations

import json
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pybullet")
pytest.importorskip("websockets")

from neurosim.cli import main  # noqa: E402
from neurosim.devices.ros2 import messages as m  # noqa: E402
from neurosim.devices.ros2.device import Ros2Robot  # noqa: E402
from neurosim.devices.ros2.protocol import BridgeClient  # noqa: E402
from neurosim.devices.ros2.sim import CAMERA, RobotSim  # noqa: E402
from tests.conftest import WIDTH, small_world

ROOT = Path(__file__).resolve().parents[2]
NET = ROOT / "scripts" / "perac_nav_ros.yaml"


@pytest.fixture
def world(tmp_path):
    return small_world(tmp_path)


@pytest.fixture
def sim(world):
    s = RobotSim(world, port=0).start()
    yield s
    s.stop()


def wait_for(cond, timeout=5.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.02)
    return False


def net_args(world, url, out, phases, *extra):
    return ["run", str(NET), "--quiet", "--out", str(out),
            "--set", f"devices.robot.url={url}",
            "--set", f"devices.robot.world={json.dumps(str(world))}",
            "--set", "groups.poi.margin=4",
            "--set", f"run.phases={json.dumps(phases)}", *extra]


SHORT = [{"name": "train", "steps": 30},
         {"name": "test", "steps": 20, "learning": False, "evaluate": True, "set": {"teacher": {"strategy": "none"}}}]


def test_the_simulated_robot_moves_as_commanded_and_stops_without_commands(sim):
    client = BridgeClient(sim.url)
    poses = []
    client.subscribe("/odom", m.ODOMETRY, lambda msg: poses.append(m.pose_from_odometry(msg)))
    client.advertise("/cmd_vel", m.TWIST)
    client.start()
    try:
        assert client.wait_connected(5) and wait_for(lambda: poses)
        x0, y0, h0 = poses[-1]
        for _ in range(20):                                   # 0.3 m/s for 1 s
            client.publish("/cmd_vel", m.twist_msg(0.3, 0.0))
            time.sleep(0.05)
        x1, y1, h1 = poses[-1]
        assert 0.15 < x1 - x0 < 0.35 and abs(y1 - y0) < 0.03  # heading 0 at the start: along +x
        for _ in range(20):                                   # on the spot at 45 deg/s for 1 s (TwistStamped)
            client.publish("/cmd_vel", m.twist_stamped_msg(0.0, 45.0, time.time()))
            time.sleep(0.05)
        turned = (poses[-1][2] - h1 + 180) % 360 - 180
        assert 30 < turned < 55
        time.sleep(0.8)                                       # no command for > 0.5 s: the robot stops
        a = poses[-1]
        time.sleep(0.3)
        assert np.allclose(a[:2], poses[-1][:2], atol=2e-3) and abs(a[2] - poses[-1][2]) < 0.1
    finally:
        client.close()


def test_perac_runs_a_short_route_over_the_bridge_and_replays_bit_for_bit(sim, world, tmp_path):
    live = tmp_path / "live"
    assert main(net_args(world, sim.url, live, SHORT, "--record-sensors")) == 0
    mt = json.loads((live / "metrics.json").read_text())
    assert mt["status"] == "finished" and mt["ticks"] == 50
    assert mt["tick_rate_requested_hz"] == 10.0 and mt["tick_rate_hz"] > 8.0      # real time by default
    assert mt["laps_trained"] > 0.05 and mt["commands_sent"] > 50 and mt["bridge_problems"] == {}
    assert mt["latency_image_to_command_ms"]["n"] > 5 and "max_deviation" in mt
    assert sim.commands and max(abs(a) for _, _, a in sim.commands) > 0       # it steered the robot
    # the same network on the replay device gives the same outputs and weights, bit for bit
    rep = tmp_path / "replay"
    replay_dev = json.dumps({"type": "replay", "run": str(live)})
    args = ["run", str(NET), "--quiet", "--out", str(rep), "--set", f"devices.robot={replay_dev}",
            "--set", "groups.poi.margin=4",
            "--set", f"run.phases={json.dumps(SHORT)}"]
    assert main(args) == 0
    with np.load(live / "record.npz") as a, np.load(rep / "record.npz") as b:
        assert sorted(a.files) == sorted(b.files)
        for k in a.files:
            if k != "t":
                np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    with np.load(live / "weights.npz") as a, np.load(rep / "weights.npz") as b:
        for k in a.files:
            if not k.startswith("meta:"):       # what they were trained on: another device, another network hash
                np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    # a changed network on the same recording: the recorded motion, its own outputs
    changed = tmp_path / "changed"
    assert main(args[:4] + [str(changed)] + args[5:] + ["--set", "groups.what.vigilance=0.9"]) == 0
    with np.load(live / "record.npz") as a, np.load(changed / "record.npz") as c:
        np.testing.assert_array_equal(a["pose"], c["pose"])
        assert not np.array_equal(a["what.count"], c["what.count"])


def test_killing_the_server_mid_run_stops_the_run_cleanly_with_its_files(world, tmp_path, capsys):
    sim = RobotSim(world, port=0).start()
    killer = threading.Timer(2.5, sim.stop)
    killer.start()
    out = tmp_path / "killed"
    phases = [{"name": "train", "steps": 300}]
    try:
        t0 = time.monotonic()
        rc = main(net_args(world, sim.url, out, phases, "--set", "devices.robot.retries=2",
                           "--set", "devices.robot.backoff=0.2"))
        elapsed = time.monotonic() - t0
    finally:
        killer.join()
    err = capsys.readouterr().err
    assert rc == 3 and "the run stopped at tick" in err and "Traceback" not in err
    assert "lost the connection" in err and elapsed < 10
    mt = json.loads((out / "metrics.json").read_text())
    assert mt["status"] == "stopped" and 5 < mt["ticks"] < 300 and "no connection" in mt["stop_reason"]
    assert mt["commands_not_sent"] > 0                        # it stopped sending: nothing to send to
    for f in ("record.npz", "weights.npz", "network.yaml"):
        assert (out / f).stat().st_size > 0


def test_a_restarted_server_is_reconnected_to_and_the_run_goes_on(world, tmp_path, capsys):
    first = RobotSim(world, port=0).start()
    port, second = first.port, []

    def restart():
        first.stop()
        time.sleep(0.3)
        second.append(RobotSim(world, port=port).start())

    t = threading.Timer(1.5, restart)
    t.start()
    out = tmp_path / "restarted"
    try:
        rc = main(net_args(world, first.url, out, [{"name": "train", "steps": 40}],
                           "--set", "devices.robot.backoff=0.2"))
    finally:
        t.join()
        for s in second:
            s.stop()
    assert rc == 0, capsys.readouterr().err
    mt = json.loads((out / "metrics.json").read_text())
    assert mt["status"] == "finished" and mt["ticks"] == 40 and mt["connections"] == 2
    assert mt["disconnected_s"] > 0.2                         # it did not tick while the robot was away
    assert second and second[0].commands                      # it commands the new server

def tick(dev, heading_offset=30.0):
    dev.invalidate()
    h = dev.observe()["heading"]
    dev.act({"heading": (h + heading_offset) % 360})
    dev.advance(0.1)
    time.sleep(0.1)


def test_stale_camera_gives_zero_commands_within_the_timeout(sim, world):
    dev = Ros2Robot("robot", Ros2Robot.Params(url=sim.url, world=str(world), connect_timeout=5,
                                              cmd_type=m.TWIST_STAMPED), ".")
    dev.reset(0, 1)
    dev.observe()                                             # the first tick connects
    try:
        for _ in range(8):
            tick(dev)
        assert any(a != 0 for _, _, a in list(sim.commands)[-5:])  # acting on fresh perception
        assert sim.last_command["header"]["frame_id"] == "base_link" and "twist" in sim.last_command
        sim.muted.add(CAMERA)
        muted = time.monotonic()
        for _ in range(12):                                   # the network goes on ticking, 1.2 s
            tick(dev)
        late = [(lin, a) for t, lin, a in sim.commands if t > muted + dev.p.timeout + 0.1]
        assert len(late) >= 5 and all(lin == 0 and a == 0 for lin, a in late)
        assert dev.stats["zero_stale"] >= 5 and dev.stats["stale_ticks"] > 0
        sim.muted.clear()                                     # fresh images: it acts again
        for _ in range(6):
            tick(dev)
        assert any(a != 0 for _, _, a in list(sim.commands)[-3:])
    finally:
        dev.close()
    # close() sends a zero command; the server thread records it a moment after close() returns
    assert wait_for(lambda: sim.commands[-1][1:] == (0.0, 0.0), 2.0)


def test_garbage_from_the_server_is_reported_not_crashed_on(sim, world, capsys):
    dev = Ros2Robot("robot", Ros2Robot.Params(url=sim.url, world=str(world), connect_timeout=5), ".")
    dev.reset(0, 1)
    dev.observe()                                             # the first tick connects
    try:
        for text in ["not json {", "[1, 2, 3]", '{"op": "frobnicate"}',
                     json.dumps({"op": "publish", "topic": CAMERA, "msg": {"format": "png", "data": "!!"}}),
                     json.dumps({"op": "publish", "topic": "/imu", "msg": {"orientation": {"x": 0, "y": 0,
                                                                                           "z": 0, "w": 0}}}),
                     json.dumps({"op": "publish", "topic": "/odom", "msg": None})]:
            sim.inject(text)
        assert wait_for(lambda: sum(dev.client.problems.values()) >= 6, 3)
        p = dev.client.problems
        assert p["garbage from the bridge"] == 2 and p["unknown rosbridge op"] == 1
        assert p[f"bad message on {CAMERA}"] == 1 and p["bad message on /imu"] == 1 and p["bad message on /odom"] == 1
        for _ in range(3):                                    # still working
            tick(dev)
        obs = dev.observe()
        assert obs["panorama"].shape == (1, 40, WIDTH) and np.isfinite(obs["heading"]).all()
        assert dev.client.connected.is_set()
    finally:
        dev.close()
    err = capsys.readouterr().err
    assert "garbage from the bridge" in err and "bad message on /imu" in err


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_no_server_is_a_clear_error(world, tmp_path, capsys):
    rc = main(net_args(world, f"ws://127.0.0.1:{free_port()}", tmp_path / "x", SHORT,
                       "--set", "devices.robot.connect_timeout=1", "--set", "devices.robot.retries=0"))
    err = capsys.readouterr().err
    assert rc == 2 and "cannot connect to the rosbridge server" in err and "Traceback" not in err


def test_robot_sim_command_line_errors(tmp_path, capsys):
    assert main(["robot-sim", str(tmp_path / "nope.yaml"), "--port", "0"]) == 2
    assert "cannot read file" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("type: pybullet\nroom: {size: [4, 4]}\nroute: {points: [[1, 1], [9, 1]]}\n")
    assert main(["robot-sim", str(bad), "--port", "0"]) == 2
    assert "bad.yaml:3" in capsys.readouterr().err


def test_robot_sim_command_serves_until_ctrl_c(world):
    import os
    import re
    import signal
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "neurosim.cli", "robot-sim", str(world), "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = proc.stdout.readline()
        url = re.search(r"ws://127\.0\.0\.1:\d+", line).group(0)
        client = BridgeClient(url)
        got = []
        client.subscribe(CAMERA, m.COMPRESSED, lambda msg: got.append(m.decode_image(msg, m.COMPRESSED)))
        client.start()
        assert wait_for(lambda: got, 30) and got[0].shape == (40, WIDTH)
        client.close()
        proc.send_signal(signal.SIGINT)
        assert proc.wait(30) == 0        # it stops at once when idle; 30 s for a loaded machine (once over 10 s)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_robot_sim_serves_an_arena(tmp_path):
    arena = RobotSim(ROOT / "robots" / "worlds" / "arena_loop.yaml", port=0).start()
    client = BridgeClient(arena.url)
    poses = []
    client.subscribe("/odom", m.ODOMETRY, lambda msg: poses.append(m.pose_from_odometry(msg)))
    client.start()
    try:
        assert client.wait_connected(5) and wait_for(lambda: poses)
        time.sleep(0.2)
        still = poses[-1]
        assert np.allclose(poses[-1], still)                  # no command: it stands still
        h0 = still[2]
        for _ in range(10):                                    # turn at 10 deg/s for 0.5 s -> +5 deg
            client.publish("/cmd_vel", m.twist_msg(1.0, 10.0))
            time.sleep(0.05)
        assert 2.0 < (poses[-1][2] - h0 + 180) % 360 - 180 < 7.0
        assert np.hypot(poses[-1][0] - still[0], poses[-1][1] - still[1]) > 0
    finally:
        client.close()
        arena.stop()


def test_check_needs_no_robot(tmp_path):
    # `neurosim check` builds the network (devices reset) but never connects: no server is running here
    from neurosim.cli import main
    port = free_port()
    t0 = time.monotonic()
    assert main(["check", str(ROOT / "scripts" / "perac_nav_ros.yaml"),
                 "--set", f"devices.robot.url=ws://127.0.0.1:{port}"]) == 0
    assert time.monotonic() - t0 < 5


def test_robot_sim_keeps_only_its_own_topics_and_refuses_commands_it_cannot_follow():
    import json

    from neurosim.devices.ros2.sim import PUBLISHED, _Client

    class WS:
        sent: list = []

        def send(self, text):
            self.sent.append(json.loads(text))

    arena = RobotSim(ROOT / "robots" / "worlds" / "arena_loop.yaml", port=0)    # not started: no socket
    client = _Client(WS())
    arena._on_message(client, json.dumps({"op": "subscribe", "topic": "/odom"}))
    arena._on_message(client, json.dumps({"op": "subscribe", "topic": "x" * 100_000}))   # was kept, 100 kB a time
    assert client.topics == {"/odom"} and "/odom" in PUBLISHED
    assert client.ws.sent[-1]["level"] == "warning" and len(client.ws.sent[-1]["msg"]) < 200
    for bad in ("NaN", "1e400"):
        arena._on_message(client, '{"op": "publish", "topic": "/cmd_vel", "msg": {"linear": {"x": %s}, '
                                  '"angular": {"z": 0}}}' % bad)
        assert client.ws.sent[-1]["level"] == "error" and "/cmd_vel" in client.ws.sent[-1]["msg"]
    assert not arena.commands
    # a server left running keeps its last KEPT_COMMANDS commands, not every one since it started
    for k in range(arena.KEPT_COMMANDS + 50):
        arena._on_message(client, '{"op": "publish", "topic": "/cmd_vel", "msg": {"linear": {"x": 0.1}, '
                                  '"angular": {"z": %d}}}' % (k % 7))
    assert len(arena.commands) == arena.KEPT_COMMANDS
    assert [a for _, _, a in list(arena.commands)[-2:]] == pytest.approx(np.degrees([(k - 1) % 7, k % 7]))


def test_the_ros_network_is_the_main_jobs_network_with_another_device():
    """perac_nav_ros.yaml says it has the main job's groups, links and thresholds: every group's type
    and parameters, every link and the record are the same; only the device and the run differ."""
    from neurosim.loader import load_network

    main_job, ros = load_network(str(ROOT / "scripts" / "perac_nav.yaml"), []), load_network(str(NET), [])
    assert list(ros.groups) == list(main_job.groups)
    for name, g in main_job.groups.items():
        assert (ros.groups[name].cls, ros.groups[name].params) == (g.cls, g.params), name
    assert [(l.cls, l.params) for l in ros.links] == [(l.cls, l.params) for l in main_job.links]
    assert [r[:2] for r in ros.record] == [r[:2] for r in main_job.record]


def test_robot_sim_says_the_topic_of_an_unsubscribe_is_not_subscribed():
    from neurosim.devices.ros2.sim import _Client

    class WS:
        def __init__(self):
            self.sent = []

        def send(self, text):
            self.sent.append(json.loads(text))

    arena = RobotSim(ROOT / "robots" / "worlds" / "arena_loop.yaml", port=0)    # not started: no socket
    client = _Client(WS())
    arena._on_message(client, json.dumps({"op": "subscribe", "topic": "/odom"}))
    arena._on_message(client, json.dumps({"op": "unsubscribe", "topic": "/odom"}))
    assert client.topics == set() and client.ws.sent == []
    for topic in (5, "/odom", ["x"]):
        arena._on_message(client, json.dumps({"op": "unsubscribe", "topic": topic}))
        assert client.ws.sent[-1]["level"] == "warning" and "is not subscribed" in client.ws.sent[-1]["msg"]


@pytest.mark.parametrize("url, words", [
    ("ws://[::1", "Invalid IPv6 URL"),
    ("ws://127.0.0.1:99999", "Port out of range"),
    ("ws://", "no host"),
])
def test_a_malformed_url_is_a_mistake_in_the_file_not_a_server_down(capsys, url, words):
    assert main(["check", str(NET), "--set", f"devices.robot.url={url}"]) == 2
    err = capsys.readouterr().err
    assert f"'url': device 'robot' (ros2): value error, not a websocket address: {words}" in err, err
    assert main(["check", str(NET), "--set", "devices.robot.url=wss://robot.local:9090/bridge"]) == 0


def test_a_client_that_stops_reading_does_not_stall_the_others_and_the_server_stops_promptly():
    from websockets.sync.client import connect

    sim = RobotSim(ROOT / "robots" / "worlds" / "room_small.yaml", port=0, rate=20, camera_rate=20).start()
    stopped = False
    try:
        with connect(sim.url, close_timeout=1) as slow:
            slow.socket.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
            slow.send(json.dumps({"op": "subscribe", "topic": "/camera/image_raw"}))   # and never reads
            time.sleep(3)                                 # its buffers fill
            with connect(sim.url) as fast:
                fast.send(json.dumps({"op": "subscribe", "topic": "/odom"}))
                n, end = 0, time.monotonic() + 1.0
                while time.monotonic() < end:
                    try:
                        fast.recv(timeout=0.2)
                        n += 1
                    except TimeoutError:
                        pass
            assert n >= 10, f"{n} /odom messages in 1 s beside a client that does not read"
            t0 = time.monotonic()
            stopper = threading.Thread(target=sim.stop, daemon=True)
            stopper.start()
            stopper.join(timeout=4)
            stopped = not stopper.is_alive()
            assert stopped and time.monotonic() - t0 < 3, "stop() hangs on a client that does not read"
            slow.socket.close()
    finally:
        if not stopped:
            sim._stop.set()
