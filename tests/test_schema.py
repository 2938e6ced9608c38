"""neurosim.schema: the JSON Schema an editor checks network files against."""
import re
from pathlib import Path

import yaml

from neurosim.schema import network_schema

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _top_level_key_allowed(schema, key):
    return key in schema["properties"] or any(re.search(p, key) for p in schema.get("patternProperties", {}))


def test_templates_and_x_keys_are_allowed_at_the_top_level():
    # the loader accepts `templates:` and `x-...` keys (docs/groups.md): an editor must not flag them
    schema = network_schema()
    assert _top_level_key_allowed(schema, "templates") and _top_level_key_allowed(schema, "x-sensor")
    assert not _top_level_key_allowed(schema, "tempaltes")     # other unknown keys still are
    assert schema["additionalProperties"] is False


def test_every_shipped_network_uses_only_top_level_keys_of_the_schema():
    schema = network_schema()
    files = sorted(SCRIPTS.glob("*.yaml")) + sorted(SCRIPTS.glob("examples/*.yaml"))
    assert len(files) >= 10
    for f in files:
        for key in yaml.safe_load(f.read_text()):
            assert _top_level_key_allowed(schema, key), (f.name, key)
