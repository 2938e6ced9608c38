"""The engine: builds a checked network and steps it (docs/architecture.md §3).

Each tick: devices are marked stale (each senses at most once, when a group first reads it) →
groups update in a deterministic topological order over zero-delay links → groups with learning
apply it, after every activity → actuator groups send their commands → devices advance by ``dt``
→ delayed links push the outputs they will deliver later → recorded outputs are stored.

The engine knows nothing about what the groups compute.
"""
from __future__ import annotations

import zlib
from collections import deque
from collections.abc import Mapping
from contextlib import contextmanager

import networkx as nx
import numpy as np

from neurosim.errors import InitError, Loc, NetworkError, ShapeError
from neurosim.device import Device
from neurosim.group import Group, LearningSwitch
from neurosim.links.base import Link
from neurosim.limits import allocation_guard, check_bytes, delay_buffers, explain, footprint
from neurosim.liveparams import LiveParams
from neurosim.state import State
from neurosim.periods import Followers
from neurosim.spec import NetworkSpec, whole


class _Delay:
    """Ring buffer giving a source's output ``k`` ticks late (zeros before the first tick).

    ``view[output]`` always holds the value to deliver this tick, so a delayed link reads it
    exactly as an undelayed link reads its source's ``out`` dict.
    """

    __slots__ = ("src", "output", "buf", "view")

    def __init__(self, src, output: str, k: int, batch: int):
        self.src, self.output = src, output
        shape = (batch, *src.shapes[output])
        self.buf = deque((np.zeros(shape) for _ in range(k)), maxlen=k)
        self.view = {output: self.buf[0]}

    def push(self):
        self.buf.append(np.array(self.src.out[self.output], copy=True))
        self.view[self.output] = self.buf[0]


#: How the engine gathers a group's inputs: no link, one link, several ports, a port fed by several.
_NONE, _ONE, _MANY, _SUMMED = range(4)


def named(name: str, g) -> str:
    """``group 'name' (type)``, with the module of a type that is not neurosim's own (a plugin's);
    ``g`` is the group or its class."""
    module = (g if isinstance(g, type) else type(g)).__module__
    return f"group {name!r} ({g.type_name}" + ("" if module.startswith("neurosim.") else f", from {module}") + ")"


def _shape(value) -> tuple | None:
    """``value`` as a shape, a tuple of non-negative ints, or None when it is not one."""
    if not isinstance(value, (tuple, list)):
        return None
    if not all(isinstance(n, (int, np.integer)) and not isinstance(n, (bool, np.bool_)) and n >= 0 for n in value):
        return None
    return tuple(int(n) for n in value)


def group_seed(seed: int, name: str) -> np.random.SeedSequence:
    """Each group's and link's RNG: from the network seed and its own name (stable under edits)."""
    return np.random.SeedSequence([seed, zlib.crc32(name.encode())])


class Engine(LiveParams, State):
    """A built network, ready to step.

    Parameters
    ----------
    spec : NetworkSpec
        The checked network (:func:`neurosim.network.load_network`).
    batch : int
        Number of samples (robots) stepped in lockstep; learning needs ``batch == 1``.
    learning : bool
        Whether learning groups learn.
    seed : int, optional
        Overrides the network's seed.
    """

    def __init__(self, spec: NetworkSpec, batch: int = 1, learning: bool = True, seed: int | None = None,
                 devices: dict | None = None):
        self.spec = spec
        self.batch = whole(batch, "batch", 1, Loc(str(spec.path)))
        self.seed = spec.seed if seed is None else whole(seed, "the seed", 0, Loc(str(spec.path)))
        self.dt = spec.dt
        self.t = 0
        self._learning = False
        self._switch = LearningSwitch(False)         # the learning flag the groups read (learning_on)
        self._last_x: dict = {}                      # group -> the x of its last update, for its learn()
        self.devices = devices if devices is not None else self._make_devices(spec)
        try:
            self.groups = {}
            self._rng_start = {}                     # group -> its RNG's first state, restored at reset
            for name, gs in spec.groups.items():
                rng = np.random.default_rng(group_seed(self.seed, name))
                self._rng_start[name] = rng.bit_generator.state
                dev = self.devices[gs.params.device] if gs.params.device else None
                with self._blame(f"{named(name, gs.cls)} at {gs.loc}", "__init__", "while the network was built"):
                    self.groups[name] = gs.cls(name, gs.params.model_copy(), rng, dev, base_dir=str(spec.base_dir),
                                               learning=self._switch)
            self._followers = Followers(self.groups)  # every: <group> (neurosim/periods.py)
            self._followers.resolve()
            self.links = []
            count = {}
            for ls in spec.links:
                count[ls.name] = count.get(ls.name, 0) + 1
            seen = {}
            for ls in spec.links:
                # its ends, and which of the links with those ends it is: a link added elsewhere changes nothing
                k = seen[ls.name] = seen.get(ls.name, -1) + 1
                rng = np.random.default_rng(group_seed(self.seed, f"link:{ls.name}#{k}"))
                link = ls.cls(ls.params, ls.params, rng, name=ls.name if count[ls.name] == 1 else f"{ls.name}#{k}",
                              base_dir=str(spec.base_dir))
                self.links.append(link)
            self._infer_shapes()
            self.order = self._order()
            self.reset(batch)
            self.state_dict()                # once: every group's state is what a weights file holds
            self.learning = learning
        except BaseException:          # a network refused (or Ctrl-C) while building leaves no device open
            if devices is None:
                self.close()
            raise

    # -- building -------------------------------------------------------------------------------
    @staticmethod
    def _make_devices(spec: NetworkSpec) -> dict:
        devices = {}
        for name, (cls, params, loc) in spec.devices.items():
            try:
                devices[name] = cls(name, params, str(spec.base_dir))
                devices[name].check_dt(spec.dt)
            except BaseException as exc:    # the devices already made are closed
                for dev in devices.values():
                    dev.close()
                if not isinstance(exc, NetworkError) or exc.loc.line:  # an error in the device's file names its line
                    raise
                raise NetworkError(f"device {name!r}: {exc.message} ({exc.loc})", loc, key=exc.key) from None
        return devices

    @staticmethod
    def check_devices(spec: NetworkSpec) -> None:
        """Make the network's devices and close them again: a world file that is missing, of another
        device's kind or wrong raises its NetworkError (``file:line:col``), as the engine would."""
        for dev in Engine._make_devices(spec).values():
            dev.close()

    def _infer_shapes(self) -> None:
        spec = self.spec
        self._inputs: dict[str, dict[str, list]] = {}
        built = [False] * len(spec.links)
        pending = list(spec.groups)
        while pending:
            progress = False
            for gname in list(pending):
                g = self.groups[gname]
                ins: dict[str, list] = {port: [] for port in g.ports}
                for i, ls in enumerate(spec.links):
                    if ls.dst != gname:
                        continue
                    if not built[i] and ls.output in self.groups[ls.src].shapes:
                        built[i] = self._build_link(i)
                    ins[ls.port].append(self.links[i].out_shape if built[i] else None)
                shapes = self._output_shapes(gname, ins, built)
                if shapes is None:
                    continue
                g.shapes = shapes
                pending.remove(gname)
                progress = True
            if not progress:
                raise NetworkError("cannot work out the shapes of groups " + ", ".join(pending) +
                                   ": each takes its size from an input in a loop; give one of them a size",
                                   spec.groups[pending[0]].loc, key=pending[0])
        # every link is built once its source is known; check the final shapes once more
        for gname, g in self.groups.items():
            ins = {port: [] for port in g.ports}
            for i, ls in enumerate(spec.links):
                if ls.dst == gname:
                    if not built[i]:
                        built[i] = self._build_link(i)
                    ins[ls.port].append(self.links[i].out_shape)
            final = self._output_shapes(gname, ins, built)
            if final is not None and final != g.shapes:
                raise NetworkError(f"group {gname!r}: its shapes depend on inputs that arrive through a loop",
                                   spec.groups[gname].loc, key=gname)
            for i, ls in enumerate(spec.links):
                if ls.dst == gname:
                    g.links[ls.port].append(self.links[i])
            self._inputs[gname] = ins           # to check that a parameter change keeps the shapes

    def _build_link(self, i: int) -> bool:
        """Build link ``i`` from its source's shape and its port's (True); a NetworkError at the link's
        line when they do not fit, at the group's when the group type gives a port shape that is not
        a shape."""
        ls, link = self.spec.links[i], self.links[i]
        g = self.groups[ls.dst]
        with self._blame(f"{named(ls.dst, g)} at {self.spec.groups[ls.dst].loc}", "port_shape",
                         "while the network was built"):
            port_shape = g.port_shape(ls.port)
        if port_shape is not None and _shape(port_shape) is None:
            raise NetworkError(f"{named(ls.dst, g)}: port_shape({ls.port!r}) gave {port_shape!r}, not None or a "
                               "tuple of non-negative integers: a bug of the group type", self.spec.groups[ls.dst].loc,
                               key=ls.dst)
        try:
            with self._blame(f"the {ls.params.kind} link {link.name} at {ls.loc}", "build",
                             "while the network was built"):
                out = link.build(tuple(self.groups[ls.src].shapes[ls.output]),
                                 None if port_shape is None else tuple(port_shape))
        except (ShapeError, MemoryError) as exc:
            raise self._link_error(ls, exc) from None
        if _shape(out) is None:
            raise NetworkError(f"the {ls.params.kind} link {link.name}: build() gave {out!r}, not the tuple of "
                               "non-negative integers it delivers: a bug of the link kind", ls.loc)
        link.out_shape = _shape(out)
        return True

    def _output_shapes(self, gname: str, ins: dict[str, list], built: list) -> dict[str, tuple] | None:
        """Group ``gname``'s ``output_shapes(ins)`` as ``{output: shape}``, or None while an input's
        shape is unknown; a NetworkError at the group's line for shapes that do not fit (with its
        links) and for an answer that is not one shape per output (a bug of the group type)."""
        g, loc = self.groups[gname], self.spec.groups[gname].loc
        try:
            with allocation_guard(), self._blame(f"{named(gname, g)} at {loc}", "output_shapes",
                                                 "while the network was built"):
                shapes = g.output_shapes(ins)
        except (ShapeError, MemoryError) as exc:
            raise self._group_error(gname, exc, built) from None
        known = all(s is not None for shs in ins.values() for s in shs)
        if shapes is None and not known:
            return None
        bug = f"{named(gname, g)}: output_shapes() gave "
        if shapes is None:
            raise NetworkError(bug + "None (an input's shape not known yet) though the shapes of all its inputs are "
                               "known: a bug of the group type", loc, key=gname)
        if not isinstance(shapes, Mapping):
            raise NetworkError(bug + f"{shapes!r}, not a dict output -> shape: a bug of the group type", loc, key=gname)
        missing = [o for o in g.outputs if o not in shapes]
        if missing:
            raise NetworkError(bug + f"no shape for output(s) {', '.join(missing)}: a bug of the group type",
                               loc, key=gname)
        for out, shape in shapes.items():
            if out not in g.outputs or _shape(shape) is None:
                what = (f"a shape for {out!r}, not one of its outputs ({', '.join(g.outputs)})" if out not in g.outputs
                        else f"{shape!r} for {out!r}, not a tuple of non-negative integers")
                raise NetworkError(bug + what + ": a bug of the group type", loc, key=gname)
        return {out: _shape(shape) for out, shape in shapes.items()}

    @contextmanager
    def _blame(self, what: str, method: str, when: str):
        """An exception of a group's or link's own code (not a NetworkError) gets a note naming it,
        its place in the network file, the method and when; it goes on as it was."""
        try:
            yield
        except Exception as exc:
            if not isinstance(exc, (NetworkError, ShapeError, MemoryError)):
                exc.add_note(f"raised in {method}() of {what}, {when}")
            raise

    def _link_error(self, ls, exc: ShapeError | MemoryError) -> NetworkError:
        """A link that cannot join its source to its port, at the link's own line."""
        src, dst = self.groups[ls.src], self.groups[ls.dst]
        if isinstance(exc, InitError):
            return NetworkError(f"the {ls.params.kind} link from {ls.src}.{ls.output} to {ls.dst}.{ls.port}: {exc}",
                                ls.loc, key="init")
        return NetworkError(f"the {ls.params.kind} link from {ls.src}.{ls.output} {src.shapes[ls.output]} to port "
                            f"{ls.port!r} of {ls.dst} ({dst.type_name}) does not fit: {explain(exc)}", ls.loc)

    def _group_error(self, gname: str, exc: ShapeError | MemoryError, built: list) -> NetworkError:
        """A group whose inputs do not fit together, naming each link, what it delivers and its line."""
        g = self.groups[gname]
        feeds = [f"{ls.src}.{ls.output} gives "
                 + (f"{self.links[i].out_shape}" if built[i] else "a shape not known yet")
                 + f" to port {ls.port!r}" + (f" (line {ls.loc.line})" if ls.loc.line else "")
                 for i, ls in enumerate(self.spec.links) if ls.dst == gname]
        return NetworkError(f"group {gname!r} ({g.type_name}): {explain(exc)}"
                            + (f"; its links: {', '.join(feeds)}" if feeds else ""),
                            self.spec.groups[gname].loc, key=gname)

    def _order(self) -> list[str]:
        graph = self.spec.update_graph()
        index = {name: i for i, name in enumerate(self.spec.groups)}
        return list(nx.lexicographical_topological_sort(graph, key=lambda n: index[n]))

    # -- running --------------------------------------------------------------------------------
    def reset(self, batch: int | None = None, poses: np.ndarray | None = None) -> None:
        """Reset devices and group activities (not learned state) for ``batch`` samples."""
        if batch is not None:
            batch = whole(batch, "batch", 1, Loc(str(self.spec.path)))
        if (batch or self.batch) > 1 and self._learning:  # checked first: a refused reset changes nothing
            raise NetworkError("learning runs only with batch 1 (learned state is shared across the batch); "
                               "run with learning off", Loc(str(self.spec.path)))
        if batch is not None:
            self.batch = batch
        self.t = 0
        self._check_memory()
        for name, dev in self.devices.items():
            dev.reset(self.seed, self.batch, poses)
        for name, g in self.groups.items():
            g.rng.bit_generator.state = self._rng_start[name]           # a reset run repeats exactly
            try:
                with allocation_guard(), self._blame(f"{named(name, g)} at {self.spec.groups[name].loc}", "reset",
                                                     f"when the network was reset (batch {self.batch})"):
                    g.reset(self.batch)
            except (ShapeError, MemoryError) as exc:
                raise NetworkError(f"group {name!r} ({g.type_name}): {explain(exc)}", self.spec.groups[name].loc,
                                   key=name) from None
            except NetworkError as exc:
                if exc.loc.line:
                    raise
                raise NetworkError(f"group {name!r} ({g.type_name}): {exc.message}",
                                   self.spec.groups[name].loc, key=name) from None
        self._compile()
        self._check_memory(built=True)

    def _check_memory(self, built: bool = False) -> None:
        """Refuse a network over the memory limit (neurosim/limits.py): its outputs for the batch and
        its delay buffers before they are allocated, everything it holds once built; the error
        points at the largest part."""
        if built:
            sizes = footprint(self)
        else:
            sizes = {f"group:{n}": 8 * self.batch * sum(int(np.prod(s)) for s in g.shapes.values())
                     for n, g in self.groups.items()}
            sizes.update(delay_buffers(self))        # allocated by _compile, after this check
        part = max(sizes, key=sizes.get)
        kind, _, name = part.partition(":")
        ls = self.spec.links[int(name)] if kind == "link" else None
        try:
            check_bytes(sum(sizes.values()), f"this network (batch {self.batch}; the largest part: "
                                             f"{ls.name if ls else 'group ' + repr(name)})")
        except ShapeError as exc:
            raise NetworkError(str(exc), ls.loc if ls else self.spec.groups[name].loc,
                               key="links" if ls else name) from None

    def memory(self) -> int:
        """Bytes held by the built network's arrays (what :mod:`neurosim.limits` checks)."""
        return sum(footprint(self).values())

    def _compile(self) -> None:
        """Prepare the per-tick plan: for each group, its period and what feeds each of its ports.

        A feed is ``(port, forward, source_dict, key)``: the link's ``forward`` applied to
        ``source_dict[key]`` (the source group's ``out``, or a delay buffer's view).
        """
        delays: dict[tuple[str, str, int], _Delay] = {}
        self._delays = []
        feeds = {name: {"update": [], "learn": []} for name in self.groups}
        for ls, link in zip(self.spec.links, self.links):
            src = self.groups[ls.src]
            source = src.out
            if ls.params.delay:
                k = (ls.src, ls.output, ls.params.delay)
                if k not in delays:
                    delays[k] = _Delay(src, ls.output, ls.params.delay, self.batch)
                    self._delays.append(delays[k])
                source = delays[k].view
            at = self.groups[ls.dst].ports[ls.port].at
            feeds[ls.dst][at].append((ls.port, link.forward, source, ls.output))

        self._feeds = feeds
        self._schedule()
        self._actuators = [g for g in self.groups.values() if g.actuator]
        self._last_x = {g: {} for g in self.groups.values()}

    def _schedule(self) -> None:
        """The per-tick plan from the feeds and each group's current ``every`` and ``phase``: for
        each group, its bound ``update`` (taken now: a method replaced later is seen from the next
        reset) and, when one link feeds it, that feed's ``(port, forward, source, key)``."""
        def plan(items):                 # the feeds, and how to gather them (see step)
            ports = [port for port, *_ in items]
            return tuple(items), _SUMMED if len(set(ports)) != len(ports) else min(len(items), _MANY)

        self._plan = []
        self._learners = []
        for name in self.order:
            g = self.groups[name]
            learns = g.learn is not None                 # its update's x is kept for its learn()
            feeds, gather = plan(self._feeds[name]["update"])
            one = feeds[0] if gather == _ONE else (None,) * 4    # the one feed's (port, fwd, src, key)
            self._plan.append((g, g.update, g.p.every, g.p.phase, *one, feeds, gather, learns))
            if learns:
                self._learners.append((g, g.p.every, g.p.phase, *plan(self._feeds[name]["learn"])))

    @property
    def learning(self) -> bool:
        return self._learning

    @learning.setter
    def learning(self, on: bool) -> None:
        if on and self.batch > 1:
            raise NetworkError("learning runs only with batch 1 (learned state is shared across the batch); "
                               "run with learning off", Loc(str(self.spec.path)))
        self._learning = self._switch.on = bool(on)

    @staticmethod
    def _gather_sum(feeds) -> dict:
        """Inputs of a group with a port fed by several links: their contributions are summed."""
        x = {}
        for port, fwd, src, key in feeds:
            v = fwd(src[key])
            x[port] = v if port not in x else x[port] + v
        return x

    def step(self) -> None:
        """Advance the network and its devices by one tick."""
        try:
            t = self.t
            gather_sum = self._gather_sum
            last_x = self._last_x
            for dev in self.devices.values():
                dev.invalidate()
            for g, update, every, phase, port, fwd, src, key, feeds, gather, learns in self._plan:
                if every != 1 and t % every != phase:
                    continue
                if gather == _ONE:                         # the common case: its feed is in the plan
                    x = {port: fwd(src[key])}
                elif gather == _NONE:
                    x = {}
                elif gather == _MANY:
                    x = {port: fwd(src[key]) for port, fwd, src, key in feeds}
                else:
                    x = gather_sum(feeds)
                if learns:
                    last_x[g] = x
                update(x)
            if self._learning:
                for g, every, phase, feeds, gather in self._learners:
                    if (every != 1 and t % every != phase) or not g.p.learning:
                        continue
                    x = last_x[g]
                    if feeds:
                        x = {**x, **(gather_sum(feeds) if gather == _SUMMED else
                                     {port: fwd(src[key]) for port, fwd, src, key in feeds})}
                    g.learn(x)
            for g in self._actuators:
                g.send()
            for dev in self.devices.values():
                dev.advance(self.dt)
            for d in self._delays:
                d.push()
            self.t = t + 1
        except Exception as exc:               # a group's, link's or device's own error: which, where, when
            if not isinstance(exc, NetworkError):
                self._note_culprit(exc)
            raise

    def _note_culprit(self, exc: Exception) -> None:
        """Add to ``exc``, raised during :meth:`step`, a note naming the group, link or device whose
        own code it came from (the first such frame of its traceback), with its place in the network
        file and the tick."""
        tb = exc.__traceback__
        while tb is not None:
            obj = tb.tb_frame.f_locals.get("self")
            method = tb.tb_frame.f_code.co_name
            if isinstance(obj, Group) and self.groups.get(obj.name) is obj:
                what = f"{named(obj.name, obj)} at {self.spec.groups[obj.name].loc}"
            elif isinstance(obj, Link) and any(link is obj for link in self.links):
                ls = self.spec.links[next(i for i, link in enumerate(self.links) if link is obj)]
                what = f"the {ls.params.kind} link {obj.name} at {ls.loc}"
            elif isinstance(obj, Device) and self.devices.get(obj.name) is obj:
                what = f"device {obj.name!r} ({obj.type_name})"
            else:
                tb = tb.tb_next
                continue
            exc.add_note(f"raised in {method}() of {what}, at tick {self.t}")
            return

    def run(self, steps: int, callback=None) -> None:
        for _ in range(steps):
            self.step()
            if callback is not None:
                callback(self)

    def check_outputs(self) -> None:
        """A NetworkError at the first group whose output is not a numpy array of real numbers
        (integers, booleans or floats) of the shape it declared (``(batch, *shape)``): a group
        type's bug (a plugin's), caught after a tick rather than recorded with another shape, or
        complex, object or string values that no link, recording or weights file takes."""
        for name, g in self.groups.items():
            for out, shape in g.shapes.items():
                v = g.out.get(out)
                got = np.shape(v)
                if got != (self.batch, *shape):
                    raise NetworkError(f"{named(name, g)} wrote its output {out!r} with shape {got}, "
                                       f"not the {(self.batch, *shape)} (batch, *shape) it declared: a bug of "
                                       "the group type", self.spec.groups[name].loc, key=name)
                if not isinstance(v, np.ndarray) or v.dtype.kind not in "biuf":
                    got = f"dtype {v.dtype}" if isinstance(v, np.ndarray) else f"a {type(v).__name__}"
                    raise NetworkError(f"{named(name, g)} wrote its output {out!r} as {got}, not a numpy array of "
                                       "real numbers (float, int or bool): a bug of the group type",
                                       self.spec.groups[name].loc, key=name)

    def output(self, ref: str) -> np.ndarray:
        """The current value of ``group`` or ``group.output``."""
        gname, _, out = ref.partition(".")
        g = self.groups[gname]
        return g.out[out or g.outputs[0]]

    def close(self) -> None:
        """Close every device (a PyBullet client is disconnected); safe to call twice."""
        for dev in getattr(self, "devices", {}).values():
            dev.close()

