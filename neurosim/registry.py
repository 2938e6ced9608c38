"""Registries of group types, link kinds and devices, filled by decorators.

The built-in modules are imported lazily by :func:`load_builtins`, so that importing
``neurosim`` stays cheap and a plugin can register its own types the same way.
"""
from __future__ import annotations

import importlib

GROUP_TYPES: dict[str, type] = {}
LINK_KINDS: dict[str, type] = {}
DEVICE_TYPES: dict[str, type] = {}

BUILTIN_MODULES = (
    "neurosim.groups.core",
    "neurosim.groups.coding",
    "neurosim.groups.learning",
    "neurosim.groups.fields",
    "neurosim.groups.ops",
    "neurosim.groups.perac",
    "neurosim.groups.motor",
    "neurosim.groups.teachers",
    "neurosim.groups.vision",
    "neurosim.groups.landmarks",
    "neurosim.links.kinds",
    "neurosim.devices.arena2d",
    "neurosim.devices.pybullet_robot",
    "neurosim.devices.ros2",
    "neurosim.devices.replay",
)


def _register(table: dict, name: str, what: str):
    def deco(cls):
        if name in table and table[name] is not cls:
            raise ValueError(f"{what} '{name}' registered twice ({table[name]} and {cls})")
        cls.type_name = name
        table[name] = cls
        return cls
    return deco


def group_type(name: str):
    """Class decorator: register a :class:`~neurosim.group.Group` subclass as ``type: name``."""
    return _register(GROUP_TYPES, name, "group type")


def link_kind(name: str):
    """Class decorator: register a :class:`~neurosim.links.base.Link` subclass as ``kind: name``."""
    return _register(LINK_KINDS, name, "link kind")


def device_type(name: str):
    """Class decorator: register a :class:`~neurosim.device.Device` subclass as ``type: name``."""
    return _register(DEVICE_TYPES, name, "device type")


_loaded = False


def load_builtins() -> None:
    """Import the built-in modules (once). A module that cannot be imported is a broken install,
    not something to skip: its error propagates."""
    global _loaded
    if _loaded:
        return
    for mod in BUILTIN_MODULES:
        importlib.import_module(mod)
    _loaded = True
