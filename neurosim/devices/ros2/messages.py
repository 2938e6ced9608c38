"""ROS 2 messages as rosbridge v2 JSON, and back: twists, headings, odometry, camera images.

rosbridge sends a message as a JSON object with the ROS field names; ``uint8[]`` fields (image
data) are base64 strings. Angles inside neurosim are degrees counter-clockwise (heading 0 = +x);
ROS uses radians and quaternions. Grey levels follow :meth:`neurosim.devices.pybullet_robot.panorama.Panorama.stitch`:
RGB to grey by ``cv2.cvtColor``, then ``uint8 * float32(1 / 255)``, so an image sent by
``neurosim robot-sim`` reaches the vision groups with the same float32 values the PyBullet
device gives.
"""
from __future__ import annotations

import base64
import math
import os

import cv2
import numpy as np

from neurosim.wrap import wrap360

TWIST = "geometry_msgs/msg/Twist"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
IMU = "sensor_msgs/msg/Imu"
ODOMETRY = "nav_msgs/msg/Odometry"
IMAGE = "sensor_msgs/msg/Image"
COMPRESSED = "sensor_msgs/msg/CompressedImage"
INV255 = np.float32(1.0 / 255.0)


def stamp(t: float) -> dict:
    """``builtin_interfaces/Time`` of ``t`` seconds."""
    sec = math.floor(t)
    return {"sec": int(sec), "nanosec": int(round((t - sec) * 1e9)) % 1_000_000_000}


def header(t: float, frame: str) -> dict:
    return {"stamp": stamp(t), "frame_id": frame}


# -- commands -------------------------------------------------------------------------------------
def twist_msg(linear: float, angular_deg: float) -> dict:
    """A ``Twist``: forward speed m/s, turn rate in degrees per second (sent as rad/s about z)."""
    return {"linear": {"x": float(linear), "y": 0.0, "z": 0.0},
            "angular": {"x": 0.0, "y": 0.0, "z": math.radians(float(angular_deg))}}


def twist_stamped_msg(linear: float, angular_deg: float, t: float, frame: str = "base_link") -> dict:
    """A ``TwistStamped`` (what ``diff_drive_controller`` expects by default in ROS 2 Jazzy)."""
    return {"header": header(t, frame), "twist": twist_msg(linear, angular_deg)}


def command_msg(kind: str, linear: float, angular_deg: float, t: float, frame: str = "base_link") -> dict:
    return twist_stamped_msg(linear, angular_deg, t, frame) if kind == TWIST_STAMPED else twist_msg(linear, angular_deg)


def twist_from_msg(msg: dict) -> tuple[float, float]:
    """(linear m/s, angular deg/s) of a ``Twist`` or ``TwistStamped``; ValueError if it is neither, or
    not finite."""
    tw = msg.get("twist", msg) if isinstance(msg, dict) else None
    try:
        lin, ang = float(tw["linear"]["x"]), math.degrees(float(tw["angular"]["z"]))
    except (KeyError, TypeError, ValueError, OverflowError):
        raise ValueError("not a Twist: needs linear.x and angular.z") from None
    if not (math.isfinite(lin) and math.isfinite(ang)):
        raise ValueError(f"not a Twist a robot can follow: linear.x {lin}, angular.z {ang} deg/s")
    return lin, ang


# -- orientation, heading, odometry ------------------------------------------------------------------
def quaternion(yaw_deg: float) -> dict:
    h = math.radians(yaw_deg) / 2
    return {"x": 0.0, "y": 0.0, "z": math.sin(h), "w": math.cos(h)}


def yaw_deg(q: dict) -> float:
    """Yaw of a quaternion, degrees in [0, 360); one that is not of norm 1 is normalised first."""
    try:
        x, y, z, w = (float(q[k]) for k in ("x", "y", "z", "w"))
    except OverflowError:                                    # an integer of 400 digits
        raise ValueError("not a rotation quaternion") from None
    n2 = x * x + y * y + z * z + w * w
    if not (math.isfinite(n2) and n2 >= 1e-12):
        raise ValueError("not a rotation quaternion")
    if abs(n2 - 1.0) > 1e-6:                                 # a unit one (float32 rounding) is read as it is
        x, y, z, w = (v / math.sqrt(n2) for v in (x, y, z, w))
    return float(wrap360(math.degrees(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))))


def heading_from(msg: dict, kind: str) -> float:
    """The heading (deg) in an ``Imu`` (its orientation) or an ``Odometry`` (its pose)."""
    try:
        q = msg["orientation"] if kind == IMU else msg["pose"]["pose"]["orientation"]
        return yaw_deg(q)
    except (KeyError, TypeError) as exc:
        raise ValueError(f"no orientation in the {kind.rsplit('/', 1)[-1]} message ({exc!r})") from None


def pose_from_odometry(msg: dict) -> tuple[float, float, float]:
    """(x m, y m, heading deg) of an ``Odometry``."""
    try:
        p = msg["pose"]["pose"]["position"]
        x, y = float(p["x"]), float(p["y"])
    except (KeyError, TypeError, ValueError, OverflowError):
        raise ValueError("no pose.pose.position in the Odometry message") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError("the Odometry position is not finite")
    return x, y, heading_from(msg, ODOMETRY)


def imu_msg(yaw: float, t: float, frame: str = "imu_link") -> dict:
    cov = [0.0] * 9
    return {"header": header(t, frame), "orientation": quaternion(yaw), "orientation_covariance": cov,
            "angular_velocity": {"x": 0.0, "y": 0.0, "z": 0.0}, "angular_velocity_covariance": cov,
            "linear_acceleration": {"x": 0.0, "y": 0.0, "z": 0.0}, "linear_acceleration_covariance": cov}


def odometry_msg(x: float, y: float, yaw: float, t: float, linear: float = 0.0, angular_deg: float = 0.0,
                 frame: str = "odom", child: str = "base_link") -> dict:
    cov = [0.0] * 36
    return {"header": header(t, frame), "child_frame_id": child,
            "pose": {"pose": {"position": {"x": float(x), "y": float(y), "z": 0.0}, "orientation": quaternion(yaw)},
                     "covariance": cov},
            "twist": {"twist": twist_msg(linear, angular_deg), "covariance": cov}}


# -- images ----------------------------------------------------------------------------------------
def _bytes(data) -> bytes:
    if isinstance(data, str):
        return base64.b64decode(data, validate=True)
    if isinstance(data, list):
        return bytes(data)
    raise ValueError(f"image data is a {type(data).__name__}, expected a base64 string")


def _grey(img: np.ndarray, order: str) -> np.ndarray:
    if img.ndim == 2:
        return img
    code = {"rgb": cv2.COLOR_RGB2GRAY, "bgr": cv2.COLOR_BGR2GRAY, "rgba": cv2.COLOR_RGBA2GRAY,
            "bgra": cv2.COLOR_BGRA2GRAY}[order]
    return cv2.cvtColor(np.ascontiguousarray(img), code)


def decode_image(msg: dict, kind: str) -> np.ndarray:
    """Grey ``(H, W)`` uint8 from an ``Image`` (mono8, rgb8, bgr8, rgba8, bgra8, mono16) or a
    ``CompressedImage`` (any format OpenCV reads: jpeg, png); ValueError for anything else."""
    if not isinstance(msg, dict) or "data" not in msg:
        raise ValueError("an image message needs a 'data' field")
    raw = _bytes(msg["data"])
    if not raw:
        raise ValueError("the image data is empty")
    if kind == COMPRESSED:
        try:
            img = cv2.imdecode(np.frombuffer(raw, np.uint8), cv2.IMREAD_UNCHANGED)
        except cv2.error as exc:             # OpenCV refuses its header: too many pixels (neurosim/__init__.py)
            if "MAX_IMAGE_PIXELS" not in str(exc):
                raise
            raise ValueError(f"the compressed image has more than {os.environ.get('OPENCV_IO_MAX_IMAGE_PIXELS')} "
                             "pixels (OPENCV_IO_MAX_IMAGE_PIXELS): a decompression bomb?") from None
        if img is None:
            raise ValueError(f"cannot decode the compressed image (format {msg.get('format')!r})")
        if img.dtype != np.uint8:
            img = (img >> 8).astype(np.uint8)
        return _grey(img, "bgra" if img.ndim == 3 and img.shape[2] == 4 else "bgr")   # OpenCV decodes to BGR
    try:
        h, w, enc = int(msg["height"]), int(msg["width"]), str(msg["encoding"])
        step = int(msg.get("step") or 0)
    except (KeyError, TypeError, ValueError, OverflowError):            # OverflowError: an infinite size
        raise ValueError("an Image needs height, width and encoding") from None
    channels = {"mono8": 1, "8UC1": 1, "rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono16": 2, "16UC1": 2}
    if enc not in channels:
        raise ValueError(f"unsupported image encoding {enc!r} (use one of {', '.join(channels)})")
    row = w * channels[enc]
    step = step or row
    if h <= 0 or w <= 0 or step < row or len(raw) < step * h:
        raise ValueError(f"image data of {len(raw)} bytes does not fit {w} x {h} {enc} (step {step})")
    buf = np.frombuffer(raw, np.uint8)[:step * h].reshape(h, step)[:, :row]
    if channels[enc] == 2:
        big = bool(msg.get("is_bigendian", 0))
        img16 = buf.copy().view(">u2" if big else "<u2").reshape(h, w)
        return (img16 >> 8).astype(np.uint8)
    if channels[enc] == 1:
        return np.ascontiguousarray(buf)
    return _grey(buf.reshape(h, w, channels[enc]), enc[:-1])


def image_msg(grey: np.ndarray, t: float, frame: str = "camera") -> dict:
    """A mono8 ``Image`` of a grey uint8 image."""
    g = np.ascontiguousarray(grey, np.uint8)
    return {"header": header(t, frame), "height": g.shape[0], "width": g.shape[1], "encoding": "mono8",
            "is_bigendian": 0, "step": g.shape[1], "data": base64.b64encode(g.tobytes()).decode("ascii")}


def compressed_msg(grey: np.ndarray, t: float, frame: str = "camera", fmt: str = "png") -> dict:
    """A ``CompressedImage`` (png: lossless, so grey levels arrive unchanged)."""
    ok, buf = cv2.imencode("." + fmt, np.ascontiguousarray(grey, np.uint8))
    if not ok:
        raise ValueError(f"cannot encode an image as {fmt}")
    return {"header": header(t, frame), "format": fmt, "data": base64.b64encode(buf.tobytes()).decode("ascii")}


def to_float(grey: np.ndarray) -> np.ndarray:
    """Grey uint8 to float32 in [0, 1], exactly as :meth:`Panorama.stitch` does."""
    return grey.astype(np.float32) * INV255


def to_uint8(pano: np.ndarray) -> np.ndarray:
    """float32 in [0, 1] to uint8 (exact for values made by :func:`to_float`)."""
    return np.clip(np.rint(np.asarray(pano, np.float64) * 255.0), 0, 255).astype(np.uint8)
