"""A fuzzer over the shipped network and world files (neurosim/fuzz.py, docs/reliability.md).

Each example is a shipped file with 1-3 mistakes of the kinds users make; ``neurosim check`` on
it (in this process) must exit 0 or 2, with an ``error:`` line when 2, never raise, never take
more than a few seconds, and never accept a file holding a NaN or an infinity. Hypothesis draws
the mutations from a fixed seed (``derandomize``), so the suite checks the same mutants each time.
"""
from __future__ import annotations

import random

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from neurosim import fuzz

SETTINGS = dict(derandomize=True, deadline=None, database=None, print_blob=False,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
FAST = [p for p in fuzz.NETWORKS + fuzz.WORLDS if "type: pybullet" not in p.read_text()]
PYBULLET = [p for p in fuzz.NETWORKS + fuzz.WORLDS if "type: pybullet" in p.read_text()]


def _check_one(source, rnd, tmp_path):
    data = fuzz.mutate(fuzz.prepared(source), rnd)
    try:
        status, err, nonfinite = fuzz.try_mutant(source, data, tmp_path, timeout=10.0)
    except fuzz.Hang as exc:
        pytest.fail(f"{exc}\n--- mutant of {source.name}:\n{data.decode('utf-8', 'replace')}")
    assert status in (0, 2), (status, err, data)
    if status == 2:
        assert "error:" in err, err
    assert not (status == 0 and nonfinite), f"NaN or infinity accepted in a mutant of {source.name}:\n{data!r}"


@settings(max_examples=100, **SETTINGS)
@given(source=st.sampled_from(FAST), rnd=st.randoms(use_true_random=False))
def test_mutants_of_2d_networks_and_worlds_exit_0_or_2(source, rnd, tmp_path):
    _check_one(source, rnd, tmp_path)


@settings(max_examples=20, **SETTINGS)
@given(source=st.sampled_from(PYBULLET), rnd=st.randoms(use_true_random=False))
def test_mutants_of_pybullet_networks_and_worlds_exit_0_or_2(source, rnd, tmp_path):
    _check_one(source, rnd, tmp_path)


def test_the_mutator_makes_the_mistakes_it_claims():
    """Each kind of mutation is produced: invalid bytes, NaN, deleted lines, misspelt keys."""
    text = fuzz.prepared(fuzz.ROOT / "scripts" / "perac_2d.yaml")
    rng = random.Random(3)
    mutants = [fuzz.mutate(text, rng) for _ in range(300)]
    def not_utf8(b):
        try:
            b.decode("utf-8")
            return False
        except UnicodeDecodeError:
            return True
    assert any(not_utf8(m) for m in mutants)
    assert any(b".nan" in m or b".inf" in m for m in mutants)
    assert any(m.count(b"\n") < text.count("\n") for m in mutants)
    assert sum(m != text.encode() for m in mutants) > 250
