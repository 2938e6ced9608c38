"""The registry (neurosim.registry): built-in modules load, a broken one is not skipped."""
from __future__ import annotations

import pytest

from neurosim import registry


def test_every_builtin_module_exists_and_registers_something():
    registry.load_builtins()
    assert registry.GROUP_TYPES and registry.LINK_KINDS and registry.DEVICE_TYPES
    import importlib
    for mod in registry.BUILTIN_MODULES:
        importlib.import_module(mod)        # would raise for a module listed but absent


def test_a_missing_builtin_module_fails_loudly(monkeypatch):
    monkeypatch.setattr(registry, "_loaded", False)
    monkeypatch.setattr(registry, "BUILTIN_MODULES", (*registry.BUILTIN_MODULES, "neurosim.groups.nothere"))
    with pytest.raises(ModuleNotFoundError, match="nothere"):
        registry.load_builtins()
