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


def _register(table: dict, name: str, what: str, decorator: str, check=None):
    """The decorator registering a class in ``table`` as ``name``, after ``check(cls, name)``.

    A name that is not a non-empty string (``@group_type`` without its name: the class itself)
    is a TypeError at once; a name taken by another class (a built-in one too, even when the
    plugin is imported first), or a class already registered under another name, a ValueError:
    nothing is replaced silently.
    """
    if not isinstance(name, str) or not name.strip() or name != name.strip() or not name.isprintable():
        raise TypeError(f"@{decorator}(name) takes the {what}'s name, a non-empty string without padding: "
                        f"@{decorator}(\"my_name\") (got {name!r})")

    def deco(cls):
        if not _loaded and getattr(cls, "__module__", None) not in BUILTIN_MODULES:
            load_builtins()             # a plugin imported first still meets the built-in names
        if name in table and table[name] is not cls:
            raise ValueError(f"{what} '{name}' registered twice ({table[name]} and {cls})")
        if check is not None:
            check(cls, name)
        own = vars(cls).get("type_name", "") if isinstance(cls, type) else ""
        if own and own != name:
            raise ValueError(f"{cls} is already registered as {what} '{own}'; one class, one name "
                             "(subclass it to register it again)")
        cls.type_name = name
        table[name] = cls
        return cls
    return deco


def group_type(name: str):
    """Class decorator: register a :class:`~neurosim.group.Group` subclass as ``type: name``
    (its declaration checked: :func:`neurosim.group.check_type`)."""
    from neurosim.group import check_type
    return _register(GROUP_TYPES, name, "group type", "group_type", check_type)


def link_kind(name: str):
    """Class decorator: register a :class:`~neurosim.links.base.Link` subclass as ``kind: name``
    (its declaration checked: :func:`neurosim.links.base.check_kind`)."""
    from neurosim.links.base import check_kind
    return _register(LINK_KINDS, name, "link kind", "link_kind", check_kind)


def device_type(name: str):
    """Class decorator: register a :class:`~neurosim.device.Device` subclass as ``type: name``."""
    return _register(DEVICE_TYPES, name, "device type", "device_type")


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
