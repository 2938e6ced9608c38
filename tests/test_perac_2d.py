"""The perac_2d network (paper Fig. 2 and 4) end to end: a short run through the command line,
the adaptive paving of the default world, and a basin analysis of a trained run."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from neurosim.analysis.plots import place_centres
from neurosim.cli import main
from neurosim.network import load_network
from neurosim.run import Run

ROOT = Path(__file__).resolve().parents[1]
NET = ROOT / "scripts" / "perac_2d.yaml"
METRICS = ("e_t", "e_t_integral", "e_p", "max_deviation", "places", "laps_trained", "laps_tested",
           "teacher_active_fraction", "ticks", "wall_s", "ticks_per_s")


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """One training lap, a quarter lap to settle and half a lap of test, through ``neurosim run``."""
    out = tmp_path_factory.mktemp("perac_2d") / "run"
    status = main(["run", str(NET), "--laps", "1", "--set", "run.phases.1.laps=0.25",
                   "--set", "run.phases.2.laps=0.5", "--out", str(out), "--quiet"])
    assert status == 0
    return out


def test_short_run_metrics_and_figure(short_run):
    m = json.loads((short_run / "metrics.json").read_text())
    for key in METRICS:
        assert key in m, key
    assert m["status"] == "finished"
    assert m["laps_trained"] == pytest.approx(1.0, abs=0.01)
    assert m["laps_tested"] == pytest.approx(0.5, abs=0.01)
    assert m["places"] >= 5 and 0.0 < m["teacher_active_fraction"] < 1.0     # the human model corrects
    assert np.isfinite(m["e_t"]) and m["e_t"] >= 0 and m["max_deviation"] >= m["e_t"]
    assert (short_run / "trajectory.png").stat().st_size > 0
    assert (short_run / "weights.npz").exists()
    assert m["places_refused"] == 0 and m["capacity_reached_tick"] == -1     # capacity 400: none refused


def test_a_route_needing_more_places_than_the_capacity_is_reported(tmp_path, capsys):
    """With 5 place cells one lap needs more: metrics.json says how many recruitments were refused
    and from which tick, and stderr has one warning naming the group and the parameter."""
    out = tmp_path / "run"
    status = main(["run", str(NET), "--laps", "1", "--set", "run.phases.1.laps=0", "--set", "run.phases.2.laps=0",
                   "--set", "groups.places.capacity=5", "--out", str(out), "--quiet"])
    assert status == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["places"] == 5 and m["places_refused"] >= 1
    assert 0 <= m["capacity_reached_tick"] < m["ticks"]
    err = capsys.readouterr().err
    assert err.count("warning: place_cells 'places'") == 1
    assert f"at tick {int(m['capacity_reached_tick'])}" in err and "`capacity`" in err


def test_basin_of_a_short_run(short_run, capsys):
    status = main(["basin", str(short_run), "--grid", "3", "--headings", "2", "--steps", "200"])
    assert status == 0
    assert "basin fraction" in capsys.readouterr().out
    b = json.loads((short_run / "basin.json").read_text())
    for key in ("starts", "grid", "headings", "steps", "window", "counts", "basin_fraction", "n_attractors",
                "n_parasitic", "attractors", "route_attractor", "tolerances", "wall_s", "extend", "unsettled"):
        assert key in b, key
    assert b["starts"] == 3 * 3 * 2 and b["steps"] == 200
    assert sum(b["counts"].values()) == b["starts"]
    assert 0.0 <= b["basin_fraction"] <= 1.0
    assert b["n_attractors"] == len(b["attractors"])
    assert (short_run / "basin.png").stat().st_size > 0


def test_basin_grid_from_the_network_file(short_run, tmp_path, capsys):
    """Without --grid/--headings/--steps the file's ``run.basin`` gives them; a flag overrides one."""
    out = tmp_path / "b"
    status = main(["basin", str(short_run), "--set", "run.basin={grid: 2, headings: 1, steps: 150, extend: 1}",
                   "--headings", "3", "--out", str(out)])
    assert status == 0
    capsys.readouterr()
    b = json.loads((out / "basin.json").read_text())
    assert (b["grid"], b["headings"], b["steps"], b["starts"], b["extend"]) == (2, 3, 150, 2 * 2 * 3, 1)
    assert main(["basin", str(short_run), "--set", "run.basin={extend: 1}", "--extend", "0", "--grid", "2",
                 "--headings", "1", "--steps", "150", "--out", str(out)]) == 0
    capsys.readouterr()
    assert json.loads((out / "basin.json").read_text())["extend"] == 0     # --extend 0 overrides the file


def sharp_bends(route, min_turn: float = 90.0) -> np.ndarray:
    """Arc lengths of the route's vertices where it turns by ``min_turn`` degrees or more."""
    pts, n, out = route.points, len(route.points), []
    for i in range(n):
        u, v = pts[i] - pts[i - 1], pts[(i + 1) % n] - pts[i]
        if abs(np.degrees(np.arctan2(u[0] * v[1] - u[1] * v[0], u @ v))) >= min_turn:
            out.append(route.s0[i])
    return np.array(out)


@pytest.mark.parametrize("seed", [1, 2])
def test_adaptive_paving_denser_in_the_bends(tmp_path, seed):
    """Paper Sec. III-B: more places per unit of route length in the bends than on the straight parts.

    After the 4 training laps on the default world, each place is put on the route by projecting
    its centre (the mean position of the robot while it was the winner); the places within 30 of
    the arc length of a sharp bend (the route turns by >= 90 deg: the five corners of the default
    route) are compared with the others, per unit of route length.
    """
    spec = load_network(NET, ["run.phases.1.laps=0", "run.phases.2.laps=0"])     # training only
    run = Run(spec, out=tmp_path / "run", quiet=True, seed=seed)
    run.execute()
    train = run.logs[0]
    assert train.learning and train.laps == pytest.approx(4.0, abs=0.01)
    centres = place_centres(train.track(), np.asarray(run.centre_hits[:train.ticks]))
    centres = centres[np.all(np.isfinite(centres), axis=1)]
    assert len(centres) >= 20
    route, window = run.route, 30.0
    _, s = route.project(centres)
    bends = sharp_bends(route)
    assert len(bends) == 5
    L = route.length
    near = np.abs((s[:, None] - bends[None] + L / 2) % L - L / 2).min(axis=1) <= window
    bend_length = 2 * window * len(bends)
    in_bends = near.sum() / bend_length
    on_straights = (~near).sum() / (L - bend_length)
    assert in_bends > 1.4 * on_straights, (in_bends, on_straights)


def test_encode_fast_wrap_gives_the_same_numbers():
    """encode wraps large arrays by masked shifts: the same numbers as d - 360 rint(d / 360)."""
    from neurosim.groups.angles import _MASKED_WRAP, encode, preferred

    rng = np.random.default_rng(0)
    edges = np.array([-180.0, -179.999, 0.0, 5.0, 175.0, 180.0, 185.0, 359.999, 539.999])
    inside = np.concatenate([edges, rng.uniform(-180.0, 540.0, _MASKED_WRAP)])
    outside = np.concatenate([inside, [-1e5, 720.0, 1e6]])                 # takes the rint path

    def reference(theta, n, sigma):
        d = np.asarray(theta, float)[..., None] - preferred(n)
        d -= 360.0 * np.rint(d * (1.0 / 360.0))
        return np.exp(-0.5 * (d / sigma) ** 2)

    for theta in (inside, outside, inside[:4104].reshape(-1, 3)):
        for n, sigma in ((36, 6.0), (36, 15.0), (7, 30.0)):
            np.testing.assert_allclose(encode(theta, n, sigma), reference(theta, n, sigma), rtol=1e-12, atol=0)


def test_encode_fast_wrap_is_the_masked_shift_bit_for_bit():
    """On large arrays within [-180, 540), encode's |d| wrap gives the very numbers of the masked
    shifts it replaced (d - 360 where d > 180, then d + 360 where d < -180), which produced the
    shipped figures: compared bit for bit, at the edges of each shift and of the range."""
    from neurosim.groups.angles import _MASKED_WRAP, encode, preferred

    rng = np.random.default_rng(1)
    edges = np.array([-180.0, np.nextafter(-180.0, 0), 0.0, -0.0, 1e-300, 180.0, np.nextafter(180.0, 360),
                      np.nextafter(180.0, 0), 359.99999999999994, 360.0, 539.9999999999999, 500.0, -100.0])
    phi = preferred(36)
    near = (phi[None, :] + np.array([[-180.0], [180.0], [0.0]])).ravel()    # d exactly +-180 and 0
    theta = np.concatenate([edges, near[(near >= -180) & (near < 540)], rng.uniform(-180.0, 540.0, _MASKED_WRAP)])

    def masked(theta, n, sigma):
        d = np.subtract(theta[..., None], preferred(n))
        np.subtract(d, 360.0, out=d, where=d > 180.0)
        np.add(d, 360.0, out=d, where=d < -180.0)
        d *= 1.0 / sigma
        d *= d
        d *= -0.5
        return np.exp(d)

    for th in (theta, theta[:4101].reshape(-1, 3), rng.uniform(0.0, 360.0, (400, 12))):
        for n, sigma in ((36, 6.0), (36, 15.0), (7, 30.0), (360, 1.0)):
            got, want = encode(th, n, sigma), masked(th, n, sigma)
            assert got.shape == want.shape and np.array_equal(got.view(np.int64), want.view(np.int64))


def test_interrupt_between_a_ticks_pose_and_its_winner_keeps_the_figure(tmp_path):
    """Ctrl-C on tick 30 after the pose was logged, while the winner (run.centres) is read: the
    figure is still drawn, from the 29 ticks that have both (it was skipped on a shape mismatch)."""
    run = Run(load_network(NET), out=tmp_path / "run", steps=100, quiet=True)
    output = run.engine.output

    def interrupt_at_the_30th_winner(ref):
        if ref == run.centres_ref and run.engine.t == 30:        # the 30th tick is done, its pose logged
            raise KeyboardInterrupt
        return output(ref)

    run.engine.output = interrupt_at_the_30th_winner
    with pytest.raises(KeyboardInterrupt):
        run.execute()
    assert len(run.logs[0].poses) == 30 and len(run.centre_hits) == 29
    assert (tmp_path / "run" / "trajectory.png").stat().st_size > 0
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["status"] == "interrupted"


def test_an_interrupted_phase_counts_its_laps(tmp_path):
    """Ctrl-C mid-phase: metrics.json and the figure's legend give the laps the phase drove (they
    were counted only when a phase ended, so a cut phase said 0.0 laps)."""
    run = Run(load_network(NET), out=tmp_path / "run", steps=100000, quiet=True)
    step = run.engine.step

    def interrupt_at_tick_800():
        if run.engine.t == 800:
            raise KeyboardInterrupt
        step()

    run.engine.step = interrupt_at_tick_800
    with pytest.raises(KeyboardInterrupt):
        run.execute()
    phase = json.loads((tmp_path / "run" / "metrics.json").read_text())["phases"][0]
    assert phase["ticks"] == 800
    # the default world's loop is ~550 ticks long: 800 ticks are between 1 and 2 laps
    assert 1.0 < phase["laps"] < 2.0
    assert phase["laps"] == pytest.approx(float(run.device.laps()[0]), abs=1e-3)
