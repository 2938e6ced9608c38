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


@pytest.mark.parametrize("text, value", [
    ("1e300", 1e300), ("1e-3", 0.001), ("1.0e6", 1e6), ("-2E2", -200.0),   # YAML 1.1 read these as strings
    ("1.0e+6", 1e6), (".5", 0.5), ("17", 17), ("-0", 0),
    ("017", "017"), ("0x10", "0x10"), ("1:30", "1:30"), ("0b11", "0b11"),  # were 15, 16, 90, 3
])
def test_numbers_are_read_as_yaml_1_2_writes_them(text, value):
    from neurosim.yamlio import load_text
    got = load_text(f"x: {text}")["x"]
    assert got == value and type(got) is type(value)


def test_an_octal_or_sexagesimal_size_is_refused_not_converted(error):
    for text in ("1:30", "017", "0x10"):
        e = error(f"""
        groups:
          a: {{type: neurons, size: {text}}}
        """)
        assert e.key == "size" and f"valid integer (got '{text}')" in e.message


def test_dumped_strings_that_look_like_numbers_are_quoted():
    import yaml
    from neurosim.yamlio import dump, load_text
    data = {"a": "1e3", "b": "017", "c": "1:30", "d": 1e300, "e": 17, "f": "yes"}
    text = dump(data)
    assert load_text(text) == data and yaml.safe_load(text) == data


def test_an_integer_too_long_to_convert_is_an_error_at_its_place():
    from neurosim.errors import NetworkError
    from neurosim.yamlio import load_text

    with pytest.raises(NetworkError, match=r"f.yaml:2:7: error: YAML syntax error: an integer of 5000 digits is too long"):
        load_text("a: 1\nsize: " + "9" * 5000 + "\n", "f.yaml")
