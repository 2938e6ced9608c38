"""Message conversions of the ros2 device, the omnidirectional unwrap, and its heading controller,
against values worked out by hand (no network traffic here)."""
from __future__ import annotations

import base64
import math

import numpy as np
import pytest

from neurosim.devices.ros2 import messages as m
from neurosim.devices.ros2.camera import Unwrap, to_panorama


def test_twist_and_twist_stamped():
    t = m.twist_msg(0.4, 90.0)
    assert t["linear"] == {"x": 0.4, "y": 0.0, "z": 0.0}
    assert t["angular"]["z"] == pytest.approx(math.pi / 2)            # 90 deg/s = pi/2 rad/s
    s = m.twist_stamped_msg(0.2, -45.0, 12.25, "base_link")
    assert s["header"] == {"stamp": {"sec": 12, "nanosec": 250_000_000}, "frame_id": "base_link"}
    assert s["twist"]["angular"]["z"] == pytest.approx(-math.pi / 4)
    assert m.twist_from_msg(t) == pytest.approx((0.4, 90.0))
    assert m.twist_from_msg(s) == pytest.approx((0.2, -45.0))
    assert m.command_msg(m.TWIST, 0.1, 0.0, 0.0) == m.twist_msg(0.1, 0.0)
    with pytest.raises(ValueError):
        m.twist_from_msg({"linear": {"x": 1}})


def test_quaternions_headings_and_odometry():
    h = math.sqrt(0.5)
    assert m.yaw_deg({"x": 0, "y": 0, "z": h, "w": h}) == pytest.approx(90.0)    # 90 deg about z
    assert m.yaw_deg({"x": 0, "y": 0, "z": 1, "w": 0}) == pytest.approx(180.0)
    assert m.yaw_deg({"x": 0, "y": 0, "z": -h, "w": h}) == pytest.approx(270.0)   # -90 -> [0, 360)
    assert m.yaw_deg(m.quaternion(30.0)) == pytest.approx(30.0)
    with pytest.raises(ValueError):
        m.yaw_deg({"x": 0, "y": 0, "z": 0, "w": 0})
    imu = m.imu_msg(123.0, 5.0)
    assert m.heading_from(imu, m.IMU) == pytest.approx(123.0)
    odo = m.odometry_msg(1.5, -2.0, 200.0, 5.0)
    assert m.heading_from(odo, m.ODOMETRY) == pytest.approx(200.0)
    assert m.pose_from_odometry(odo) == pytest.approx((1.5, -2.0, 200.0))
    with pytest.raises(ValueError):
        m.heading_from({"pose": {}}, m.ODOMETRY)
    with pytest.raises(ValueError):
        m.pose_from_odometry({"pose": {"pose": {"position": {"x": float("nan"), "y": 0}}}})


def test_a_quaternion_not_of_norm_1_gives_its_rotation_and_one_that_overflows_is_refused():
    assert m.yaw_deg({"x": 0, "y": 0, "z": 1, "w": 1}) == pytest.approx(90.0)        # norm sqrt(2): was 116.6
    assert m.yaw_deg({"x": 0, "y": 0, "z": 0.1, "w": -0.1}) == pytest.approx(270.0)
    assert m.yaw_deg({"x": 0, "y": 0, "z": 3, "w": 0}) == pytest.approx(180.0)
    for yaw in (0.0, 30.0, 123.4, 271.0):                  # a unit one reads as it did, bit for bit
        q = m.quaternion(yaw)
        x, y, z, w = q["x"], q["y"], q["z"], q["w"]
        assert m.yaw_deg(q) == m.wrap360(math.degrees(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))))
    for q in ({"x": 0, "y": 0, "z": 1e200, "w": 1e200}, {"x": 0, "y": 0, "z": 10 ** 400, "w": 1}):
        with pytest.raises(ValueError, match="not a rotation quaternion"):
            m.yaw_deg(q)
    with pytest.raises(ValueError):
        m.pose_from_odometry({"pose": {"pose": {"position": {"x": 10 ** 400, "y": 0}}}})


def test_decode_raw_images_by_hand():
    # mono8, 2 rows of 3 pixels, each row padded to a step of 4 bytes
    raw = bytes([1, 2, 3, 99, 4, 5, 6, 99])
    msg = {"height": 2, "width": 3, "encoding": "mono8", "step": 4, "data": base64.b64encode(raw).decode()}
    np.testing.assert_array_equal(m.decode_image(msg, m.IMAGE), [[1, 2, 3], [4, 5, 6]])
    # rgb8 pure red -> 0.299 * 255 = 76.2 -> 76 (OpenCV's fixed-point weights); bgr8: the same bytes are blue
    red = {"height": 1, "width": 1, "encoding": "rgb8", "data": base64.b64encode(bytes([255, 0, 0])).decode()}
    assert m.decode_image(red, m.IMAGE)[0, 0] == 76
    blue = dict(red, encoding="bgr8")
    assert m.decode_image(blue, m.IMAGE)[0, 0] == 29                 # 0.114 * 255 = 29.1
    # mono16 little endian 0x1234 -> its high byte 0x12; a list of ints is accepted as data
    deep = {"height": 1, "width": 1, "encoding": "mono16", "is_bigendian": 0, "data": [0x34, 0x12]}
    assert m.decode_image(deep, m.IMAGE)[0, 0] == 0x12
    for bad in ({"height": 2, "width": 3, "encoding": "mono8", "data": base64.b64encode(b"12").decode()},
                dict(msg, encoding="yuv422"), dict(msg, data="!!not base64!!"), {"height": 1}):
        with pytest.raises(ValueError):
            m.decode_image(bad, m.IMAGE)


def test_compressed_png_round_trip_is_exact_and_garbage_is_refused():
    grey = (np.arange(40 * 7).reshape(7, 40) % 256).astype(np.uint8)
    msg = m.compressed_msg(grey, 1.0)
    assert msg["format"] == "png"
    np.testing.assert_array_equal(m.decode_image(msg, m.COMPRESSED), grey)
    np.testing.assert_array_equal(m.decode_image(m.image_msg(grey, 1.0), m.IMAGE), grey)
    with pytest.raises(ValueError):
        m.decode_image({"format": "png", "data": base64.b64encode(b"not a png").decode()}, m.COMPRESSED)


def test_a_compressed_image_of_too_many_pixels_is_refused_before_it_is_decoded():
    """A PNG of zeros that claims 2^30 pixels is about 1 MB and would decode into 1 GB: its header
    (here 20,000 x 20,000, 1.6 MB of zero rows that stop short) is refused at 2^25 pixels
    (neurosim/__init__.py), whatever its data."""
    import os
    import struct
    import zlib

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    header = struct.pack(">IIBBBBB", 20000, 20000, 8, 0, 0, 0, 0)                # 8-bit grey
    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(b"\0" * 20001 * 80))
           + chunk(b"IEND", b""))
    assert os.environ["OPENCV_IO_MAX_IMAGE_PIXELS"] == str(2 ** 25)
    with pytest.raises(ValueError, match=r"more than 33554432 pixels \(OPENCV_IO_MAX_IMAGE_PIXELS\)"):
        m.decode_image({"format": "png", "data": base64.b64encode(png).decode()}, m.COMPRESSED)


def test_grey_levels_match_the_pybullet_panorama():
    levels = np.arange(256, dtype=np.uint8)
    f = m.to_float(levels)
    assert f.dtype == np.float32
    np.testing.assert_array_equal(f, levels.astype(np.float32) * np.float32(1.0 / 255.0))   # Panorama.stitch
    np.testing.assert_array_equal(m.to_uint8(f), levels)


def test_unwrap_lookup_table_by_hand():
    # W = 4, H = 2, centre (10, 20), top radius 8, bottom 4, forward up (90 deg).
    # column 0: azimuth (0.5) * 90 - 180 = -135 -> image angle 90 - 135 = -45 deg;
    # row 0: r = 8 + (4 - 8) * 0.25 = 7 -> x = 10 + 7 cos(-45) = 14.95, y = 20 - 7 sin(-45) = 24.95
    u = Unwrap((10, 20), 8, 4, 4, 2, forward=90.0)
    c = 7 * math.sqrt(0.5)
    assert (u.map_x[0, 0], u.map_y[0, 0]) == pytest.approx((10 + c, 20 + c), abs=1e-4)
    # row 1: r = 8 - 4 * 0.75 = 5
    assert (u.map_x[1, 0], u.map_y[1, 0]) == pytest.approx((10 + 5 * math.sqrt(0.5), 20 + 5 * math.sqrt(0.5)), abs=1e-4)
    # mirrored: image angle 90 + 135 = 225 deg -> x = 10 - c, y = 20 + c
    um = Unwrap((10, 20), 8, 4, 4, 2, forward=90.0, mirror=True)
    assert (um.map_x[0, 0], um.map_y[0, 0]) == pytest.approx((10 - c, 20 + c), abs=1e-4)


def test_unwrap_puts_each_quadrant_in_its_columns():
    # an omnidirectional image whose four quadrants have grey levels 10 (upper right), 20 (upper left),
    # 30 (lower left), 40 (lower right); the robot faces up. Looking ahead-left (azimuth +45) is the
    # upper-left quadrant; behind-right (azimuth -135) the lower-right one.
    img = np.zeros((101, 101), np.uint8)
    img[:50, 51:], img[:50, :50], img[51:, :50], img[51:, 51:] = 10, 20, 30, 40
    pano = to_panorama(img, 8, 4, Unwrap((50, 50), 40, 20, 8, 4, forward=90.0))
    az = (np.arange(8) + 0.5) * 45 - 180          # -157.5 ... 157.5
    expect = np.select([(az > 0) & (az < 90), az >= 90, az <= -90, (az < 0) & (az > -90)], [20, 30, 40, 10])
    np.testing.assert_array_equal(pano, np.broadcast_to(expect, (4, 8)))


def test_panorama_resize_and_yaw_offset():
    img = np.zeros((4, 16), np.uint8)
    img[:, 8] = 200                                  # just left of straight ahead
    out = to_panorama(img, 16, 4, yaw_offset=45.0)  # the input's middle looks 45 deg left: 2 columns on
    assert np.argmax(out[0]) == 10
    small = to_panorama(np.full((8, 32), 77, np.uint8), 16, 4)
    assert small.shape == (4, 16) and np.all(small == 77)


def test_heading_controller_and_the_safety_rules():
    from neurosim.devices.ros2.device import Ros2Robot

    dev = Ros2Robot("robot", Ros2Robot.Params(), ".")      # not connected: only the command logic
    now = 100.0
    dev._latest["heading"] = (now, 90.0, 1)
    dev._paused = False
    # desired 100, heading 90: error 10 -> turn 3 x 10 = 30 deg/s, forward 0.4 cos(10 deg) = 0.3939 m/s
    dev._cmd = ("heading", 100.0, 0.4, now, now, 1, now, now)
    lin, ang, why = dev.command_now(now + 0.1)
    assert why == "ok" and ang == pytest.approx(30.0) and lin == pytest.approx(0.4 * math.cos(math.radians(10)))
    # desired 270: error -180 -> turn at -60 deg/s (saturated), forward 0
    dev._cmd = ("heading", 270.0, 0.4, now, now, 1, now, now)
    lin, ang, why = dev.command_now(now + 0.1)
    assert (lin, ang) == pytest.approx((0.0, -60.0))
    # perception older than the timeout (0.5 s): zero; no act for longer than the timeout: zero
    dev._cmd = ("heading", 100.0, 0.4, now + 0.5, now, 1, now, now)
    assert dev.command_now(now + 0.6) == (0.0, 0.0, "stale")
    dev._cmd = ("heading", 100.0, 0.4, now, now + 0.5, 1, now, now)
    assert dev.command_now(now + 0.6) == (0.0, 0.0, "idle")
    dev.pause()
    assert dev.command_now(now + 0.1) == (0.0, 0.0, "paused")


def test_bad_device_sections_are_located_errors(tmp_path, capsys):
    from pathlib import Path

    from neurosim.cli import main

    net = Path(__file__).resolve().parents[2] / "scripts" / "perac_nav_ros.yaml"
    for key, value, words in (("cmd_type", "geometry_msgs/Twist", "geometry_msgs/msg/Twist"),
                              ("url", "http://robot:9090", "url"), ("timeout", "0", "timeout"),
                              ("camera_topik", "/x", "did you mean")):
        assert main(["check", str(net), "--set", f"devices.robot.{key}={value}"]) == 2
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err, err
    # in the file itself: file:line:col of the key
    text = net.read_text().replace("url: ws://127.0.0.1:9090", "url: 127.0.0.1:9090")
    text = text.replace("../robots/worlds/room_10x7.yaml", str(net.parents[1] / "robots/worlds/room_10x7.yaml"))
    bad = tmp_path / "net.yaml"
    bad.write_text(text)
    line = next(i for i, ln in enumerate(text.splitlines(), 1) if "url: 127.0.0.1" in ln)
    assert main(["check", str(bad)]) == 2
    assert f"net.yaml:{line}:" in capsys.readouterr().err
