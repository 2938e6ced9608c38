"""A JSON Schema of network files, generated from the registry (``neurosim schema``).

Editors that understand JSON Schema for YAML (VS Code's YAML extension, for example) validate and
complete a network file while it is typed; see the README.
"""
from __future__ import annotations

from neurosim import registry
from neurosim.runspec import RunParams


def _model_schema(model, extra_props: dict | None = None) -> dict:
    s = model.model_json_schema(by_alias=True)
    defs = s.pop("$defs", {})
    if extra_props:
        s.setdefault("properties", {}).update(extra_props)
        s.setdefault("required", [])
        s["required"] = [*extra_props, *s["required"]]
    return s, defs


def network_schema() -> dict:
    registry.load_builtins()
    defs: dict = {}
    group_variants = []
    for name, cls in sorted(registry.GROUP_TYPES.items()):
        if cls.__module__.startswith("neurosim.testing"):
            continue
        s, d = _model_schema(cls.Params, {"type": {"const": name, "description": (cls.__doc__ or "").strip().split("\n")[0]}})
        defs.update(d)
        defs[f"group_{name}"] = s
        group_variants.append({"$ref": f"#/$defs/group_{name}"})
    link_variants = []
    for name, cls in sorted(registry.LINK_KINDS.items()):
        s, d = _model_schema(cls.Params)
        s["properties"]["kind"] = {"const": name}
        defs.update(d)
        defs[f"link_{name}"] = s
        link_variants.append({"$ref": f"#/$defs/link_{name}"})
    device_variants = []
    for name, cls in sorted(registry.DEVICE_TYPES.items()):
        s, d = _model_schema(cls.Params, {"type": {"const": name}})
        defs.update(d)
        defs[f"device_{name}"] = s
        device_variants.append({"$ref": f"#/$defs/device_{name}"})
    run_schema, d = _model_schema(RunParams)
    defs.update(d)
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "neurosim network file",
        "type": "object",
        "additionalProperties": False,
        "properties": {
            "name": {"type": "string"},
            "description": {"type": "string"},
            "dt": {"type": "number", "exclusiveMinimum": 0},
            "seed": {"type": "integer", "minimum": 0},
            "plugins": {"type": "array", "items": {"type": "string"}},
            "include": {"type": "array", "items": {"anyOf": [
                {"type": "string"},
                {"type": "object", "properties": {"file": {"type": "string"}, "prefix": {"type": "string"}},
                 "required": ["file"], "additionalProperties": False}]}},
            "devices": {"type": "object", "additionalProperties": {"oneOf": device_variants}},
            "groups": {"type": "object", "additionalProperties": {"oneOf": group_variants}},
            "links": {"type": "array", "items": {"anyOf": link_variants}},
            "record": {"type": "array", "items": {"type": "string"}},
            "run": run_schema,
            # blocks reused through YAML anchors (docs/groups.md, Templates); dropped by the loader
            "templates": {"type": "object"},
        },
        "patternProperties": {"^x-": {}},          # `x-...` keys: templates too
        "required": ["groups"],
        "$defs": defs,
    }
