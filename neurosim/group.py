"""The interface of a neural group type.

A group type is a short class registered under a name with :func:`neurosim.registry.group_type`.
It declares

* ``Params`` — its parameters (a :class:`~neurosim.params.Params` model; the common keys
  ``every``, ``phase``, ``device`` and ``learning`` come from :class:`GroupParams`);
* ``ports`` — its input ports (:class:`Port`), each with a role: ``input``, ``desired`` or
  ``modulation``;
* ``outputs`` — the names of its outputs, the first being the default (``from: places`` means
  ``places.<outputs[0]>``).

and implements

* ``port_shape(port)`` — the per-sample shape a link must deliver to ``port``, or ``None`` when
  the port takes whatever its source gives (then dense link kinds cannot target it);
* ``output_shapes(inputs)`` — per-sample output shapes given the shapes delivered to each port
  (``inputs[port]`` is a list, one shape per link); raise :class:`~neurosim.errors.ShapeError`
  when they do not fit;
* ``reset(batch)`` — allocate state and initial outputs for ``batch`` samples;
* ``update(x)`` — compute outputs from ``x``, a dict ``port -> array (B, *shape)`` (the sum of the
  links into that port; an unconnected optional port is absent), writing ``self.out[name]``;
* ``learn(x)`` — optional; runs after every group has updated, on the ticks the group updated
  and only while :attr:`Group.learning_on`, with the ``x`` its ``update`` got plus the values of
  the ports declared ``at="learn"``: everything a rule needs is in ``x`` and in its links.
  Incoming links are in ``self.links[port]``; a learning rule uses only what
  :mod:`neurosim.links.base` documents for learning (``learnable``, ``matrix``, ``pre``, ``W`` and
  ``apply_delta(dW)``), never a link's kind name or private attributes.

What a group is given when it is built (constructor arguments; nothing is written on it later):

* ``rng`` — its own ``numpy.random.Generator``, seeded from the network seed and the group's name;
  the engine rewinds it to its first state at every reset, so a reset run repeats exactly. Draw
  every random number from it.
* ``device`` — the device named by its ``device:`` key (or ``None``). A group reads it only
  through the device contract (:mod:`neurosim.device`): ``observe()``, ``sensors()`` (the declared
  shapes and periods of the sensors), ``act()``, ``pose()``, ``route()``.
* ``base_dir`` — the network file's directory, for parameters that name files.
* ``learning`` — the engine's :class:`LearningSwitch`; read it through :attr:`Group.learning_on`
  (the group's own ``learning:`` key and the engine's flag), e.g. in a group that learns inside
  ``update``.

Every output array has a leading batch axis. A group that holds learned state overrides
``state_dict``/``load_state_dict`` (arrays only).

:func:`check_type` refuses, when the type is registered, a declaration that breaks this contract
(a ``Params`` that is not a :class:`GroupParams`, ``outputs`` that are not a tuple of names, a
port that is not a :class:`Port` of a known role, no ``update``, a ``state_dict`` without its
``load_state_dict`` ...): a plugin's mistake is named when its module is imported.

Parameters change between ticks (a phase's ``set:``, :meth:`neurosim.engine.Engine.set_param`):
every parameter takes effect from the next tick, except those a type lists in ``shape_params``
(they size an output, a port or the state; the change is refused) and ``device``. A type that
derives something from its parameters when it is reset (a kernel, a table of preferred values)
rebuilds it in ``params_changed(keys, tick)``, keeping its state; a type that reads ``self.p``
when it updates needs nothing. ``inert_params`` lists, with the reason, the parameters whose
change cannot alter what the group computes (``neurosim groups TYPE`` shows both lists;
``tests/test_params_live.py`` checks every other parameter of every type has an effect).
``self.p`` is frozen: parameters change only through the engine (docs/live-parameters.md).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import field_validator, model_validator

from neurosim.params import MAX_COUNT, Field, Params


@dataclass(frozen=True)
class Port:
    """An input port of a group type.

    Parameters
    ----------
    role : {'input', 'desired', 'modulation'}
        ``input``: ordinary (possibly learnable) input; ``desired``: an unconditional/teaching
        signal; ``modulation``: a scalar per sample, such as vigilance or a learning rate.
    required : bool
        The loader rejects a network that leaves a required port unconnected.
    multiple : bool
        Whether several links may target the port (their contributions are summed).
    at : {'update', 'learn'}
        ``learn``: the port is read only in the learning phase, after every group has updated,
        so its links do not order the update (a signal computed downstream can gate learning).
    doc : str
        One line for ``neurosim groups``.
    """

    role: Literal["input", "desired", "modulation"] = "input"
    required: bool = True
    multiple: bool = False
    at: Literal["update", "learn"] = "update"
    doc: str = ""


ROLES = ("input", "desired", "modulation")


class GroupParams(Params):
    """Keys every group accepts besides its own parameters."""

    every: int | str = Field(1, description="period in ticks: the group runs when tick % every == phase; or the "
                                         "name of another group: run on its ticks (its every and phase)")
    # every and phase count ticks: bounded like the other tick counts (MAX_COUNT, see neurosim/params.py)
    phase: int = Field(0, ge=0, le=MAX_COUNT, description="offset of the ticks the group runs on")
    device: str | None = Field(None, description="name of the device (in `devices:`) this group talks to")
    learning: bool = Field(True, description="false freezes this group's learning")

    model_config = dict(Params.model_config, frozen=True)   # changed only by Engine.set_params

    @field_validator("every")
    @classmethod
    def _period(cls, v):
        if isinstance(v, int) and v < 1:
            raise ValueError("every must be greater than or equal to 1 (or the name of a group)")
        if isinstance(v, int) and v > MAX_COUNT:
            raise ValueError(f"every must be less than or equal to {MAX_COUNT} (or the name of a group)")
        return v

    @model_validator(mode="after")
    def _phase_within_period(self):
        if isinstance(self.every, str):
            if self.phase != 0:
                raise ValueError(f"every: {self.every} runs on that group's ticks, its phase included; "
                                 "give no phase")
        elif isinstance(self.every, int) and self.phase >= self.every:
            raise ValueError(f"phase must be smaller than every ({self.every}), or the group never runs")
        return self


class LearningSwitch:
    """The engine's learning flag, shared by all its groups (the engine sets ``on``, groups read it
    through :attr:`Group.learning_on`). A group built alone gets one that is on."""

    __slots__ = ("on",)

    def __init__(self, on: bool = True):
        self.on = bool(on)


#: The reason ``learning`` cannot matter to a type without a learning rule.
NO_LEARNING = "the type has no learning rule"


class Group:
    """Base class of all group types (see the module docstring for the contract)."""

    type_name: ClassVar[str] = ""
    Params: ClassVar[type[GroupParams]] = GroupParams
    ports: ClassVar[dict[str, Port]] = {}
    outputs: ClassVar[tuple[str, ...]] = ("out",)
    #: True for groups that send commands to their device (called after learning, each tick).
    actuator: ClassVar[bool] = False
    #: Parameters that size an output, a port or the state: fixed once the group is built.
    shape_params: ClassVar[tuple[str, ...]] = ()
    #: Parameters whose change cannot alter what the group computes, each with the reason.
    inert_params: ClassVar[dict[str, str]] = {"learning": NO_LEARNING}

    def __init__(self, name: str, params: GroupParams, rng: np.random.Generator, device: Any = None,
                 base_dir: str = ".", learning: LearningSwitch | None = None):
        self.name = name
        self.p = params
        self.rng = rng
        self.device = device
        #: Directory of the network file, for parameters that name files.
        self.base_dir = str(base_dir)
        self._switch = learning if learning is not None else LearningSwitch()
        self.links: dict[str, list] = {port: [] for port in self.ports}
        self.out: dict[str, np.ndarray] = {}
        self.shapes: dict[str, tuple] = {}
        self.batch = 1

    # -- declared by subclasses -------------------------------------------------------------
    def port_shape(self, port: str) -> tuple | None:
        return None

    def output_shapes(self, inputs: dict[str, list[tuple]]) -> dict[str, tuple]:
        raise NotImplementedError

    def reset(self, batch: int) -> None:
        """Allocate state for ``batch`` samples; default: zero outputs."""
        self.batch = batch
        self.out = {k: np.zeros((batch, *s)) for k, s in self.shapes.items()}

    def update(self, x: dict[str, np.ndarray]) -> None:
        raise NotImplementedError

    learn = None  # a subclass that learns defines learn(self, x)

    def params_changed(self, keys: frozenset[str], tick: int) -> None:
        """Rebuild what was derived from the parameters ``keys``, just changed in ``self.p``.

        Called between ticks; ``tick`` is the first tick that runs with the new values. State
        (activities, learned values) is kept. Default: nothing to rebuild.
        """

    @classmethod
    def fixed_params(cls) -> dict[str, str]:
        """Parameters a running network cannot change: name -> why (for messages)."""
        fixed = {"device": "is the device the group was built with"}
        fixed.update({k: "sets its shape" for k in cls.shape_params})
        return fixed

    def send(self) -> None:
        """Actuators: give the latest command to ``self.device`` (called after learning)."""

    # -- state --------------------------------------------------------------------------------
    def state_dict(self) -> dict[str, np.ndarray]:
        return {}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore what :meth:`state_dict` gave; the default has nothing to restore."""

    # -- helpers ------------------------------------------------------------------------------
    @property
    def learning_on(self) -> bool:
        """Whether the group may learn now: its ``learning:`` key and the engine's learning flag."""
        return self.p.learning and self._switch.on

    def zeros(self, shape: tuple) -> np.ndarray:
        return np.zeros((self.batch, *shape))

    def __repr__(self) -> str:
        return f"<{self.type_name} {self.name!r}>"


def check_type(cls, name: str) -> None:
    """Refuse a group type whose declaration breaks the contract (module docstring): a TypeError
    naming the type and its class, raised when it is registered."""
    what = f"group type {name!r} ({getattr(cls, '__module__', '?')}.{getattr(cls, '__qualname__', cls)!s})"
    if not (isinstance(cls, type) and issubclass(cls, Group)):
        raise TypeError(f"{what}: a group type is a subclass of neurosim.group.Group")
    problem = _declaration_problem(cls)
    if problem:
        raise TypeError(f"{what}: {problem}")


def _declaration_problem(cls) -> str | None:
    """What is wrong with the class attributes of group type ``cls``, or None."""
    if not (isinstance(cls.Params, type) and issubclass(cls.Params, GroupParams)):
        return f"its Params must be a subclass of neurosim.group.GroupParams (got {cls.Params!r})"
    outs = cls.outputs
    if (not isinstance(outs, tuple) or not outs or len(set(outs)) != len(outs)
            or not all(isinstance(o, str) and o for o in outs)):
        return f"outputs must be a non-empty tuple of distinct names, the first the default (got {outs!r})"
    if not isinstance(cls.ports, dict):
        return f"ports must be a dict of name -> Port (got {cls.ports!r})"
    for port, decl in cls.ports.items():
        if not (isinstance(port, str) and port) or not isinstance(decl, Port):
            return f"ports must be a dict of name -> Port (got {port!r}: {decl!r})"
        if decl.role not in ROLES or decl.at not in ("update", "learn"):
            return (f"port {port!r}: role must be one of {', '.join(ROLES)} and at 'update' or 'learn' "
                    f"(got role {decl.role!r}, at {decl.at!r})")
    fields = cls.Params.model_fields
    if (not isinstance(cls.shape_params, tuple) or not isinstance(cls.inert_params, dict)
            or any(k not in fields for k in (*cls.shape_params, *cls.inert_params))):
        return (f"shape_params (a tuple) and inert_params (a dict) name its parameters (got {cls.shape_params!r} "
                f"and {cls.inert_params!r}; parameters: {', '.join(fields)})")
    for method in ("output_shapes", "update"):
        if getattr(cls, method) is getattr(Group, method):
            return f"it defines no {method}()"
    if cls.state_dict is not Group.state_dict and cls.load_state_dict is Group.load_state_dict:
        return ("it defines state_dict() but not load_state_dict(): its state would be saved in weights.npz "
                "and never restored")
    return None
