"""neurosim.analysis.plots: what the trajectory figure calls each phase's track."""
from neurosim.analysis.plots import track_kind


def test_a_phase_is_training_only_when_something_can_learn():
    assert track_kind(True, False, "train", learns=True) == "training"
    # a reactive vehicle (no learnable link) with learning on is not "training": its phase's name
    assert track_kind(True, False, "run", learns=False) == "run"
    assert track_kind(False, True, "test", learns=True) == "autonomous"
    assert track_kind(True, True, "test", learns=False) == "autonomous"
    assert track_kind(False, False, "warmup", learns=True) == "warmup"


def test_the_title_names_only_the_phases_drawn():
    from neurosim.analysis.plots import trajectory_title
    assert trajectory_title(["training", "autonomous"], True) == "route, training and autonomous laps"
    assert trajectory_title(["training"], True) == "route, training laps"   # cut before the test
    assert trajectory_title(["warmup", "training", "autonomous"], True) == \
        "route, warmup, training and autonomous laps"
    assert trajectory_title(["run"], False) == "route and trajectory"
    assert trajectory_title([], True) == "route and trajectory"
