"""neurosim.analysis.plots: what the trajectory figure calls each phase's track."""
from neurosim.analysis.plots import track_kind


def test_a_phase_is_training_only_when_something_can_learn():
    assert track_kind(True, False, "train", learns=True) == "training"
    # a reactive vehicle (no learnable link) with learning on is not "training": its phase's name
    assert track_kind(True, False, "run", learns=False) == "run"
    assert track_kind(False, True, "test", learns=True) == "autonomous"
    assert track_kind(True, True, "test", learns=False) == "autonomous"
    assert track_kind(False, False, "warmup", learns=True) == "warmup"
