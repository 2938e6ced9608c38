"""Shared fixtures and test group types for the loader, scheduler and command-line tests.

The group types below are registered once, when pytest imports this file; their names start
with ``tst_`` so they cannot clash with real types. They record what they see into ``EVENTS``
(cleared before each test by the ``events`` fixture) so that tests can check the order of a tick.
"""
from __future__ import annotations

import neurosim  # noqa: F401  (first: one BLAS thread, see neurosim/__init__.py)

import itertools
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from neurosim.cli import main
from neurosim.device import Device, Sensor as SensorDecl
from neurosim.engine import Engine
from neurosim.errors import NetworkError
from neurosim.group import Group, GroupParams, Port
from neurosim.network import load_network
from neurosim.params import Field, Params
from neurosim.registry import device_type, group_type

ROOT = Path(__file__).resolve().parents[1]
NEUROSIM = ROOT / ".venv" / "bin" / "neurosim"

#: (what, name, n) for every update() and learn() of the groups below (n: the group's own count of
#: its updates) and every sense(), act() and advance() of the test device (n = 0).
EVENTS: list[tuple[str, str, int]] = []


@group_type("tst_counter")
class Counter(Group):
    """Counts its own updates: after its n-th update ``out`` is n everywhere and ``twice`` is 2n."""

    class Params(GroupParams):
        size: int = Field(1, ge=1, description="number of neurons")

    outputs = ("out", "twice")

    def output_shapes(self, inputs):
        return {"out": (self.p.size,), "twice": (self.p.size,)}

    def reset(self, batch):
        super().reset(batch)
        self.n = 0

    def update(self, x):
        self.n += 1
        EVENTS.append(("update", self.name, self.n))
        self.out["out"] = np.full((self.batch, self.p.size), float(self.n))
        self.out["twice"] = 2.0 * self.out["out"]


@group_type("tst_probe")
class Probe(Group):
    """Copies its input to ``out`` and keeps every input it was given in ``seen``."""

    class Params(GroupParams):
        size: int | None = Field(None, ge=1, description="size when the input does not give one")

    ports = {"input": Port("input", required=False, multiple=True, doc="anything")}
    outputs = ("out",)

    def port_shape(self, port):
        return None if self.p.size is None else (self.p.size,)

    def output_shapes(self, inputs):
        if self.p.size is not None:
            return {"out": (self.p.size,)}
        shapes = inputs.get("input") or []
        if not shapes:
            return {"out": (1,)}
        return None if shapes[0] is None else {"out": tuple(shapes[0])}

    def reset(self, batch):
        super().reset(batch)
        self.seen = []

    def update(self, x):
        EVENTS.append(("update", self.name, len(self.seen) + 1))
        v = x.get("input")
        self.seen.append(None if v is None else np.array(v, copy=True))
        if v is not None:
            self.out["out"] = np.array(v, dtype=float, copy=True)


@group_type("tst_ports")
class TwoPorts(Group):
    """``a`` is required and takes one link, ``b`` is optional and takes several; out = a (+ b)."""

    class Params(GroupParams):
        size: int = Field(2, ge=1, le=100, description="number of neurons")
        gain: float = Field(1.0, gt=0.0, description="multiplies the output")

    ports = {"a": Port("input", required=True, multiple=False, doc="required, one link"),
             "b": Port("modulation", required=False, multiple=True, doc="optional, several links")}
    outputs = ("out", "aux")

    def port_shape(self, port):
        return (self.p.size,)

    def output_shapes(self, inputs):
        return {"out": (self.p.size,), "aux": (1,)}

    def update(self, x):
        self.out["out"] = self.p.gain * (x["a"] + x.get("b", 0.0))


@group_type("tst_noise")
class Noise(Group):
    """Gaussian noise from the group's own RNG, a fresh sample each tick."""

    class Params(GroupParams):
        size: int = Field(3, ge=1, description="number of neurons")

    outputs = ("out",)

    def output_shapes(self, inputs):
        return {"out": (self.p.size,)}

    def update(self, x):
        self.out["out"] = self.rng.normal(size=(self.batch, self.p.size))


@group_type("tst_learner")
class Learner(Group):
    """A learning group that logs what it sees: ``update`` copies ``input`` to ``out``; ``learn`` adds
    the ``teach`` signal (a port read only when learning) to ``memory``, counts its calls, and adds 1
    to the weights of every learnable link into ``input``."""

    class Params(GroupParams):
        size: int = Field(1, ge=1, description="number of neurons")

    ports = {"input": Port("input", required=False, multiple=True, doc="copied to out"),
             "teach": Port("desired", required=False, at="learn", doc="added to memory when learning")}
    outputs = ("out",)

    def port_shape(self, port):
        return (self.p.size,)

    def output_shapes(self, inputs):
        return {"out": (self.p.size,)}

    def reset(self, batch):
        super().reset(batch)
        if not hasattr(self, "memory"):
            self.memory = np.zeros(self.p.size)
            self.count = 0
        self.updates = []   # input seen in each update()
        self.learned = []   # (input, teach) seen in each learn()
        self.ports_seen = []  # ("update" or "learn", sorted ports present in x)

    def update(self, x):
        EVENTS.append(("update", self.name, len(self.updates) + 1))
        self.ports_seen.append(("update", sorted(x)))
        v = x.get("input")
        self.updates.append(None if v is None else np.array(v, copy=True))
        self.out["out"] = np.zeros((self.batch, self.p.size)) if v is None else np.array(v, copy=True)

    def learn(self, x):
        EVENTS.append(("learn", self.name, len(self.updates)))
        self.ports_seen.append(("learn", sorted(x)))
        teach = x.get("teach")
        self.learned.append((None if x.get("input") is None else np.array(x["input"], copy=True),
                             None if teach is None else np.array(teach, copy=True)))
        if teach is not None:
            self.memory = self.memory + teach[0]
        self.count += 1
        for link in self.links["input"]:
            if link.learnable:
                link.W = link.W + 1.0

    def state_dict(self):
        return {"memory": self.memory, "count": np.array([self.count])}

    def load_state_dict(self, state):
        if state["memory"].shape != self.memory.shape:
            raise ValueError(f"memory has shape {state['memory'].shape}, expected {self.memory.shape}")
        self.memory = np.array(state["memory"], dtype=float)
        self.count = int(state["count"][0])


@group_type("tst_interrupt")
class Interrupt(Group):
    """Raises KeyboardInterrupt in its ``at``-th update, as Ctrl-C would (for run tests); with
    ``bug`` true a ZeroDivisionError instead, as a group's bug would."""

    class Params(GroupParams):
        at: int = Field(..., ge=1, description="the update that raises")
        bug: bool = Field(False, description="raise ZeroDivisionError instead")

    outputs = ("out",)

    def output_shapes(self, inputs):
        return {"out": (1,)}

    def reset(self, batch):
        super().reset(batch)
        self.n = 0

    def update(self, x):
        self.n += 1
        if self.n == self.p.at:
            raise ZeroDivisionError("a bug in update") if self.p.bug else KeyboardInterrupt


@device_type("tst_device")
class Cart(Device):
    """A 1-D cart: ``sense()`` gives its position ``x``; ``act({"heading": v})`` sets its speed;
    ``advance(dt)`` moves it by ``speed * dt``. Every call is logged in ``EVENTS``."""

    class Params(Params):
        start: float = Field(0.0, description="initial position")

    def reset(self, seed, batch=1, poses=None):
        super().reset(seed, batch, poses)
        self.x = np.full(batch, self.p.start)
        self.speed = np.zeros(batch)

    def sensors(self):
        return {"x": SensorDecl(())}

    def sense(self):
        EVENTS.append(("sense", self.name, 0))
        return {"x": self.x.copy()}

    def act(self, commands):
        EVENTS.append(("act", self.name, 0))
        self.speed = np.asarray(commands["heading"], dtype=float).copy()

    def advance(self, dt):
        EVENTS.append(("advance", self.name, 0))
        self.x = self.x + self.speed * dt


@group_type("tst_sensor")
class Sensor(Group):
    """Reads the cart's position."""

    outputs = ("out",)

    def output_shapes(self, inputs):
        return {"out": (1,)}

    def update(self, x):
        EVENTS.append(("update", self.name, 0))
        self.out["out"] = self.device.observe()["x"][:, None]


@group_type("tst_motor")
class Motor(Group):
    """Sends its input to the cart as its speed."""

    ports = {"input": Port("input", doc="speed")}
    outputs = ("out",)
    actuator = True

    def port_shape(self, port):
        return (1,)

    def output_shapes(self, inputs):
        return {"out": (1,)}

    def update(self, x):
        EVENTS.append(("update", self.name, 0))
        self.out["out"] = np.array(x["input"], copy=True)

    def send(self):
        self.device.act({"heading": self.out["out"][:, 0]})


# -- fixtures ---------------------------------------------------------------------------------
@pytest.fixture
def events():
    """The shared log of update()/learn() calls, empty at the start of the test."""
    EVENTS.clear()
    yield EVENTS
    EVENTS.clear()


@pytest.fixture
def write(tmp_path):
    """``write(text, name="net.yaml")``: write dedented ``text`` into tmp_path and return its path.

    The text starts at line 1 with its first non-empty line, so line numbers in tests are those of
    the text as written in the test (a leading newline after the opening quotes is dropped).
    """
    def _write(text: str, name: str = "net.yaml") -> Path:
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text).lstrip("\n"))
        return path
    return _write


@pytest.fixture
def load(write):
    """``load(text, overrides=())``: write a network file and load it (a NetworkSpec)."""
    def _load(text: str, overrides=(), name: str = "net.yaml"):
        return load_network(write(text, name), overrides)
    return _load


@pytest.fixture
def error(write):
    """``error(text, overrides=(), build=False)``: the NetworkError that loading (and, with
    ``build``, building an engine from) the network raises; fails if none is raised."""
    def _error(text: str, overrides=(), build: bool = False, name: str = "net.yaml") -> NetworkError:
        path = write(text, name)
        with pytest.raises(NetworkError) as info:
            spec = load_network(path, overrides)
            if build:
                Engine(spec).close()
        return info.value
    return _error


@pytest.fixture
def engine(load):
    """``engine(text, **engine_kwargs)``: load a network and build an Engine from it."""
    built = []

    def _engine(text: str, overrides=(), **kwargs) -> Engine:
        eng = Engine(load(text, overrides), **kwargs)
        built.append(eng)
        return eng
    yield _engine
    for eng in built:
        eng.close()


_unique = itertools.count()


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    """``plugin(body) -> (module name, type name)``: write a plugin module into tmp_path, put tmp_path
    on sys.path, and return fresh names (``{type}`` in ``body`` is replaced by the type name)."""
    monkeypatch.syspath_prepend(str(tmp_path))

    def _plugin(body: str) -> tuple[str, str]:
        n = next(_unique)
        module, type_name = f"nsplug_{n}", f"plug_type_{n}"
        (tmp_path / f"{module}.py").write_text(textwrap.dedent(body).replace("{type}", type_name))
        return module, type_name
    yield _plugin
    for name in [m for m in sys.modules if m.startswith("nsplug_")]:
        del sys.modules[name]


# -- the CLI, in this process --------------------------------------------------------------------
NET = """
name: small
dt: 0.5
seed: 3
groups:
  a: {type: constant, value: [1, 2]}
  noise: {type: tst_noise, size: 2}
  b: {type: neurons, size: 2}
  l: {type: tst_learner, size: 3}
links:
  - {from: a, to: b}
  - {from: noise, to: b, kind: one_to_all, init: normal}
  - {from: b, to: l, kind: one_to_all, learn: true}
record: [b, noise.out]
run: {steps: 7}
"""
WKEY = "link:b.out->l.input"


@pytest.fixture
def cli(capsys):
    """``cli(*args) -> (status, stdout, stderr)`` of ``neurosim.cli.main`` run in this process."""
    def _cli(*args):
        status = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return status, out, err
    return _cli


def load_npz(path):
    with np.load(path, allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def east_network(folder: Path) -> Path:
    """A network commanding heading 0 whatever it sees, on arena_square.yaml (a 400 x 400 arena whose
    route is a counter-clockwise square), written in ``folder``: the basin and field tests' vehicle."""
    net = folder / "east.yaml"
    net.write_text(f"""name: east
dt: 1.0
devices:
  world: {{type: arena2d, file: {ROOT / "robots" / "worlds" / "arena_square.yaml"}}}
groups:
  heading: {{type: constant, value: 0.0}}
  wheels: {{type: heading_actuator, device: world}}
links:
  - {{from: heading, to: wheels}}
run: {{device: world, steps: 1}}
""")
    return net


# -- a small PyBullet room for fast end-to-end runs --------------------------------------------------
WIDTH = 240                                  # a small panorama: 240 x 40 (the world file's default is 720 x 96)


def small_world(tmp_path: Path) -> Path:
    """robots/worlds/room_small.yaml with a small camera, written in tmp_path."""
    text = (ROOT / "robots" / "worlds" / "room_small.yaml").read_text()
    lines = [ln for ln in text.splitlines() if not ln.startswith("camera:")]
    lines.append(f"camera: {{width: {WIDTH}, height: 40, views: 6, every: 2}}")
    path = tmp_path / "room_small_test.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path
