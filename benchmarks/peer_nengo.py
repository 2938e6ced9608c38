"""neurosim beside a peer simulator (Nengo) and a hand-written numpy loop, on the same two networks.

Run:  .venv/bin/python benchmarks/peer_nengo.py [--ticks T] [--repeats R]
      (Nengo is the optional ``bench`` extra: ``pip install -e .[bench]``; without it the Nengo
      column is left out.)

1. **LMS**: 200 one-hot place inputs (a ``signal`` read from an NPY file, one place a tick, in
   turn) -> 36 action neurons whose weights learn by LMS the action code assigned to each place
   (a second ``signal`` file): ``s = W x``, ``W += rate (d - s) x^T``. In Nengo: a Node feeding
   200 rectified-linear neurons (gain 1, bias 0: their rate is the input), a PES-learned
   connection from them to a 36-d Node (PES with ``learning_rate = rate n / dt`` is the same
   update) and the error ``s - d`` fed back, all without synapses; its learned weights are
   checked against the hand loop's.
2. **Chain**: 10 groups of N tanh neurons joined by dense one_to_all links from a constant (as in
   benchmarks/engine_overhead.py). In Nengo: 10 ensembles of ``Tanh(tau_ref=1)`` neurons (rate
   tanh(J)) connected neuron to neuron by the same matrices, without synapses.

Each is timed with ``time.process_time`` (the machine is shared), the three runs interleaved (the
order reversed every other repeat), ``R`` repeats; printed: the steps/s of each (median repeat)
and its ratio to the hand loop as the median over the repeats of the ratio within each repeat,
with the quartiles (a single run's speed drifts by up to 30 % on a shared virtual machine; the
runs of one repeat see the same load). Before timing, the
engine and the hand loop are checked to compute the same numbers.
"""
from __future__ import annotations

import neurosim  # noqa: F401  (first: one BLAS thread, see neurosim/__init__.py)

import argparse
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from neurosim.engine import Engine  # noqa: E402
from neurosim.loader import load_network  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _chain import chain_runners  # noqa: E402

try:
    import nengo
except ImportError:                         # the optional bench extra
    nengo = None

PLACES, ACTIONS, RATE = 200, 36, 0.5


def lms_data(ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """One-hot places in turn (ticks, 200) and the action code of each place (ticks, 36)."""
    order = np.arange(ticks) % PLACES
    places = np.eye(PLACES)[order]
    heading = (np.arange(PLACES) * 137.5) % 360.0                      # a heading per place
    d = (heading[:, None] - np.arange(ACTIONS) * 10.0 + 180.0) % 360.0 - 180.0
    codes = np.exp(-d ** 2 / (2 * 15.0 ** 2))
    return places, codes[order]


def lms_network(tmp: Path, places: np.ndarray, codes: np.ndarray) -> Path:
    np.save(tmp / "places.npy", places)
    np.save(tmp / "codes.npy", codes)
    net = {"name": "lms_bench", "seed": 1,
           "groups": {"places": {"type": "signal", "file": "places.npy"},
                      "target": {"type": "signal", "file": "codes.npy"},
                      "assoc": {"type": "lms", "size": ACTIONS, "rate": RATE}},
           "links": [{"from": "places", "to": "assoc", "kind": "one_to_all", "learn": True, "init": "zeros"},
                     {"from": "target", "to": "assoc", "port": "desired"}]}
    path = tmp / "lms.yaml"
    path.write_text(yaml.safe_dump(net))
    return path


# -- the three implementations of each network: callables run(n) ---------------------------------
def lms_runners(ticks: int):
    places, codes = lms_data(ticks)
    with tempfile.TemporaryDirectory() as tmp:
        eng = Engine(load_network(lms_network(Path(tmp), places, codes)), learning=True)
    link = eng.links[0]
    W = np.zeros((ACTIONS, PLACES))

    def engine(n):
        step = eng.step
        for _ in range(n):
            step()

    def hand(n):
        nonlocal W
        for t in range(n):
            x, d = places[t % ticks], codes[t % ticks]
            s = W @ x
            W += RATE * np.outer(d - s, x)

    # the same numbers: one pass over the data each
    engine(ticks)
    hand(ticks)
    assert np.allclose(link.W, W), "engine and hand loop disagree (LMS)"
    runners = {"neurosim": engine, "numpy loop": hand}
    if nengo is not None:
        runners["nengo"] = run = nengo_lms(places, codes)
        run(ticks)
        sim = run.__self__
        conn = next(c for c in sim.model.toplevel.all_connections if c.learning_rule_type is not None)
        W = np.zeros((ACTIONS, PLACES))         # Nengo's weights show its updates one step late
        hand(ticks - 1)
        assert np.allclose(sim.signals[sim.model.sig[conn]["weights"]], W), "Nengo and hand loop disagree (LMS)"
    return runners


def nengo_lms(places, codes):
    dt, ticks = 0.001, len(places)
    with nengo.Network(seed=1) as model, warnings.catch_warnings():
        warnings.simplefilter("ignore")             # "this learning rate is very high": it is LMS's
        # Nengo's step n runs at t = n dt, n from 1: row n - 1, as the engine's n-th tick
        stim = nengo.Node(lambda t: places[(int(round(t / dt)) - 1) % ticks], size_out=PLACES)
        target = nengo.Node(lambda t: codes[(int(round(t / dt)) - 1) % ticks], size_out=ACTIONS)
        ens = nengo.Ensemble(PLACES, 1, neuron_type=nengo.RectifiedLinear(), gain=np.ones(PLACES),
                             bias=np.zeros(PLACES))
        nengo.Connection(stim, ens.neurons, synapse=None)
        out = nengo.Node(size_in=ACTIONS)
        conn = nengo.Connection(ens.neurons, out, transform=np.zeros((ACTIONS, PLACES)), synapse=None,
                                learning_rule_type=nengo.PES(learning_rate=RATE * PLACES / dt, pre_synapse=None))
        error = nengo.Node(size_in=ACTIONS)
        nengo.Connection(out, error, synapse=None)
        nengo.Connection(target, error, transform=-1, synapse=None)
        nengo.Connection(error, conn.learning_rule, synapse=None)
    return _nengo_runner(model)


def chain_runners_with_peer(size: int):
    eng, engine, hand = chain_runners(size)
    runners = {"neurosim": engine, "numpy loop": hand}
    if nengo is not None:
        runners["nengo"] = nengo_chain([link.W.copy() for link in eng.links])
    return runners


def nengo_chain(Ws):
    size = Ws[0].shape[0]
    with nengo.Network(seed=1) as model:
        src = nengo.Node(np.full(size, 0.5))
        prev = None
        for i, W in enumerate(Ws):
            ens = nengo.Ensemble(size, 1, neuron_type=nengo.Tanh(tau_ref=1.0), gain=np.ones(size),
                                 bias=np.zeros(size))
            nengo.Connection(src if prev is None else prev.neurons, ens.neurons, transform=W, synapse=None)
            prev = ens
    return _nengo_runner(model)


def _nengo_runner(model):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = nengo.Simulator(model, dt=0.001, progress_bar=False)
    return sim.run_steps


def timed(runners: dict, ticks: int, repeats: int) -> dict:
    """CPU seconds per tick of each runner in each repeat: ``{name: [s, ...]}``, the runners
    interleaved, their order reversed every other repeat."""
    times = {k: [] for k in runners}
    items = list(runners.items())
    for i in range(repeats):
        for name, run in (items if i % 2 == 0 else items[::-1]):
            t0 = time.process_time()
            run(ticks)
            times[name].append((time.process_time() - t0) / ticks)
    return times


def report(title: str, times: dict) -> None:
    """Steps/s (median over the repeats) and the ratio to the hand loop: the median, over the
    repeats, of each repeat's ratio (both ran side by side in it), with its quartiles."""
    hand = times["numpy loop"]
    cells = []
    for k, v in times.items():
        ratios = np.array(v) / np.array(hand)
        q1, med, q3 = np.percentile(ratios, [25, 50, 75])
        cells.append(f"{k:10s} {1 / np.median(v):9,.0f} steps/s, {med:.2f}x the hand loop (quartiles {q1:.2f}-{q3:.2f})")
    print(f"{title}:\n  " + "\n  ".join(cells))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ticks", type=int, default=500, help="ticks per timed run")
    ap.add_argument("--repeats", type=int, default=40)
    ap.add_argument("--size", type=int, default=32, help="neurons per group in the chain")
    args = ap.parse_args()
    print(f"numpy {np.__version__}, nengo {nengo.__version__ if nengo else '(not installed)'}, "
          f"python {sys.version.split()[0]}; CPU time, {args.repeats} interleaved repeats x {args.ticks} ticks")
    report(f"LMS, {PLACES} one-hot places -> {ACTIONS} actions", timed(lms_runners(args.ticks), args.ticks,
                                                                       args.repeats))
    report(f"chain of 10 groups x {args.size} tanh neurons", timed(chain_runners_with_peer(args.size), args.ticks,
                                                                   args.repeats))


if __name__ == "__main__":
    main()
