"""YAML reading (neurosim.yamlio): syntax errors with their line, duplicate keys, safe loading.

Every network text starts at line 1 with its first line (the ``write`` fixture drops the newline
after the opening quotes); columns are 1-based and point at the key (or the item) to fix.
"""
from __future__ import annotations

import os

import numpy as np
import pytest

from neurosim.errors import NetworkError
from neurosim.network import load_network


# -- YAML ---------------------------------------------------------------------------------------
def test_yaml_syntax_error_flow(error):
    e = error("""
    groups:
      a: {type: constant, value: [1, 2}
    """)
    assert "YAML syntax error" in e.message
    assert "expected ',' or ']'" in e.message
    assert (e.loc.line, e.loc.col) == (2, 35)      # the '}' that should have been ']'
    assert e.loc.file.endswith("net.yaml")


def test_yaml_syntax_error_indentation(error):
    e = error("""
    groups:
      a:
        type: constant
       value: 3
    """)
    assert "YAML syntax error" in e.message
    assert (e.loc.line, e.loc.col) == (4, 4)       # the badly indented 'value'


def test_duplicate_key(error):
    e = error("""
    groups:
      a: {type: constant}
      a: {type: neurons}
    """)
    assert "duplicate key" in e.message
    assert (e.loc.line, e.loc.col, e.key) == (3, 3, "a")


def test_file_not_a_mapping(error):
    e = error("""
    - a
    - b
    """)
    assert "must be a mapping" in e.message
    assert e.loc.line == 1


def test_missing_file(tmp_path):
    with pytest.raises(NetworkError) as info:
        load_network(tmp_path / "nothere.yaml")
    assert "cannot read file" in info.value.message
    assert "nothere.yaml" in str(info.value)


# -- safe loading -------------------------------------------------------------------------------
def test_python_tags_are_rejected_not_executed(error, tmp_path):
    marker = tmp_path / "executed"
    e = error(f"""
    groups:
      a: !!python/object/apply:os.system ["touch {marker}"]
    """)
    assert not marker.exists()
    assert (e.loc.line, e.loc.col) == (2, 6)
    assert "python/object/apply:os.system" in e.message
    assert "safe" in e.message


def test_python_object_tag_is_rejected(error):
    e = error("""
    groups:
      a: !!python/object:neurosim.errors.Loc {file: x}
    """)
    assert isinstance(e, NetworkError) and e.loc.line == 2 and "not allowed" in e.message


def test_plain_yaml_values_are_read(load):
    spec = load("""
    groups:
      a: {type: constant, value: [1.0e-3, .5, -2]}
    """)
    assert np.allclose(spec.groups["a"].params.value, [0.001, 0.5, -2.0])


def test_no_unsafe_loader_in_the_package():
    import neurosim
    root = os.path.dirname(neurosim.__file__)
    for dirpath, _, files in os.walk(root):
        for f in files:
            if f.endswith(".py"):
                text = open(os.path.join(dirpath, f), encoding="utf-8").read()
                for bad in ("yaml.unsafe_load", "yaml.full_load", "Loader=yaml.Loader", "Loader=yaml.FullLoader",
                            "Loader=yaml.UnsafeLoader", "allow_pickle=True"):
                    assert bad not in text, f"{f} uses {bad}"
