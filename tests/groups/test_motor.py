"""motor and heading_actuator against hand-worked values."""
import numpy as np
import pytest

from neurosim.errors import ShapeError
from neurosim.groups.angles import encode
from neurosim.groups.motor import HeadingActuator, Motor
from neurosim.testing import drive

N, SIG = 36, 15.0


def code(theta, scale=1.0):
    return scale * encode(float(theta), N, SIG)


def test_motor_teacher_override_prediction_and_keep_heading():
    # t0: teacher active (90) overrides the prediction (180, half-height code)
    # t1: teacher inactive: prediction 200 (scaled by 0.5) -> clean code of 200
    # t2: nothing predicted, teacher inactive: keep the compass heading 45
    pred = np.stack([code(180, .5), code(200, .5), np.zeros(N)])
    desired = np.stack([code(90), code(90), code(90)])
    control = np.array([[1.0], [0.0], [0.0]])
    compass = np.array([[10.0], [20.0], [45.0]])
    out = drive("motor", {"size": N, "sigma": SIG},
                inputs={"input": pred, "desired": desired, "control": control, "heading": compass})
    np.testing.assert_allclose(out["heading"][:, 0, 0], [90, 200, 45], atol=1e-9)
    np.testing.assert_allclose(out["predicted_heading"][:, 0, 0], [180, 200, 45], atol=1e-9)
    np.testing.assert_allclose(out["performed"][0, 0], code(90))       # the teacher's code itself
    np.testing.assert_allclose(out["performed"][1, 0], code(200))      # re-coded at full height
    np.testing.assert_allclose(out["performed"][2, 0], code(45))


class StubRobot:
    def __init__(self, heading):
        self.heading = np.array(heading, float)
        self.sent = []

    def observe(self):
        return {"heading": self.heading}

    def act(self, commands):
        self.sent.append(commands)


def make(cls, device=None, **params):
    g = cls("g", cls.Params(**params), np.random.default_rng(0), device=device)
    g.shapes = g.output_shapes({p: [] for p in cls.ports})
    return g


def test_motor_batch_device_compass_and_no_teacher():
    # two robots, no teacher links: robot 0 predicts 300, robot 1 predicts nothing and keeps its
    # compass heading 123 read from the device
    g = make(Motor, StubRobot([0.0, 123.0]), size=N, sigma=SIG)
    g.reset(2)
    g.update({"input": np.stack([code(300), np.zeros(N)])})
    np.testing.assert_allclose(g.out["heading"][:, 0], [300, 123], atol=1e-9)
    # batch with the teacher active for robot 1 only
    g.update({"input": np.stack([code(300), np.zeros(N)]), "desired": np.stack([code(0), code(270)]),
              "control": np.array([[0.0], [1.0]])})
    np.testing.assert_allclose(g.out["heading"][:, 0], [300, 270], atol=1e-9)
    np.testing.assert_allclose(g.out["performed"][1], code(270))


def test_motor_without_compass_keeps_last_heading():
    g = make(Motor, None, size=N, sigma=SIG)
    g.reset(1)
    g.update({"input": code(60)[None]})
    g.update({"input": np.zeros((1, N))})        # nothing predicted, no compass: keep 60
    assert g.out["heading"][0, 0] == pytest.approx(60)


def test_heading_actuator_sends():
    dev = StubRobot([0.0, 0.0])
    g = make(HeadingActuator, dev)
    assert HeadingActuator.actuator
    g.reset(2)
    g.update({"input": np.array([[30.0], [250.0]])})
    g.send()
    np.testing.assert_array_equal(dev.sent[-1]["heading"], [30.0, 250.0])
    with pytest.raises(ShapeError):
        make(HeadingActuator, None)


def test_turn_actuator_sends_the_rate_and_the_speed_when_connected():
    from neurosim.groups.motor import TurnActuator

    dev = StubRobot([0.0, 0.0])
    g = make(TurnActuator, dev)
    assert TurnActuator.actuator and g.shapes == {"out": (1,)}
    g.reset(2)
    g.send()                                          # before any update: a zero turn, no speed
    assert dev.sent[-1].keys() == {"angular"} and np.array_equal(dev.sent[-1]["angular"], [0.0, 0.0])
    g.update({"input": np.array([[5.0], [-3.0]])})
    g.send()
    assert dev.sent[-1].keys() == {"angular"}
    np.testing.assert_array_equal(dev.sent[-1]["angular"], [5.0, -3.0])
    g.update({"input": np.array([[1.0], [2.0]]), "speed": np.array([[0.5], [0.25]])})
    g.send()
    np.testing.assert_array_equal(dev.sent[-1]["angular"], [1.0, 2.0])
    np.testing.assert_array_equal(dev.sent[-1]["linear"], [0.5, 0.25])
    with pytest.raises(ShapeError, match="turn_actuator drives a device"):
        make(TurnActuator, None)


def test_wheel_actuator_sends_left_and_right():
    from neurosim.groups.motor import WheelActuator

    dev = StubRobot([0.0])
    g = make(WheelActuator, dev)
    assert g.port_shape("input") == (2,)
    g.reset(1)
    g.update({"input": np.array([[1.5, 2.5]])})
    g.send()
    np.testing.assert_array_equal(dev.sent[-1]["wheels"], [[1.5, 2.5]])
    with pytest.raises(ShapeError, match="wheel_actuator drives a device"):
        make(WheelActuator, None)


ARENA = """\
type: arena2d
size: [100, 100]
landmarks: [[50, 50]]
route: {closed: true, points: [[10, 10], [90, 10], [90, 90]]}
start: [10, 10, 0]
robot: {speed: 2.0, max_turn: 15.0, axle: 10.0}
"""


def _arena_drive(tmp_path, type_name, inputs, steps):
    (tmp_path / "w.yaml").write_text(ARENA)
    engines = []
    drive(type_name, {"device": "world"}, inputs=inputs, steps=steps, engine_out=engines,
          devices={"world": {"type": "arena2d", "file": str(tmp_path / "w.yaml")}})
    return engines[0].devices["world"].pose()[0]


def test_turn_actuator_turns_an_arena_robot(tmp_path):
    # 5 deg/tick for 3 ticks at the world's speed 2: headings 5, 10, 15; x = 2 (cos 5 + cos 10 + cos 15)
    pose = _arena_drive(tmp_path, "turn_actuator", {"input": [[5.0]] * 3}, 3)
    a = np.radians([5, 10, 15])
    assert pose == pytest.approx([10 + 2 * np.cos(a).sum(), 10 + 2 * np.sin(a).sum(), 15])


def test_wheel_actuator_drives_an_arena_robot(tmp_path):
    # wheels [1, 2], axle 10: forward 1.5, turn 0.1 rad = 5.7296 deg a tick; two ticks
    pose = _arena_drive(tmp_path, "wheel_actuator", {"input": [[1.0, 2.0]] * 2}, 2)
    a = np.array([0.1, 0.2])
    assert pose == pytest.approx([10 + 1.5 * np.cos(a).sum(), 10 + 1.5 * np.sin(a).sum(), np.degrees(0.2)])


def test_motor_recodes_the_prediction_by_hand():
    # size 4 (0, 90, 180, 270), sigma 90. Prediction (1, 1, 0, 0): vector (1, 1) -> 45 degrees;
    # re-coded: d = 45, -45, -135, 135 -> exp(-1/8), exp(-1/8), exp(-9/8), exp(-9/8)
    out = drive("motor", {"size": 4, "sigma": 90.0}, inputs={"input": [[1.0, 1.0, 0.0, 0.0]]})
    e1, e9 = np.exp(-1 / 8), np.exp(-9 / 8)
    np.testing.assert_allclose(out["performed"][0, 0], [e1, e1, e9, e9])
    assert out["heading"][0, 0, 0] == pytest.approx(45.0)
    # sigma 45: exp(-0.5 (45/45)^2) = exp(-0.5), exp(-0.5 (135/45)^2) = exp(-4.5)
    out = drive("motor", {"size": 4, "sigma": 45.0}, inputs={"input": [[1.0, 1.0, 0.0, 0.0]]})
    np.testing.assert_allclose(out["performed"][0, 0], np.exp([-0.5, -0.5, -4.5, -4.5]))
