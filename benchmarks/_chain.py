"""The rate chain both engine benchmarks time: ``n`` tanh ``neurons`` groups joined by ``one_to_all``.

:func:`chain_runners` builds it in neurosim and as a hand-written numpy loop over the same
weights, checks that the two give the same output after one tick, and returns both as
``run(ticks)`` callables (with the engine, for a peer simulator to copy its weights).
"""
from __future__ import annotations

import numpy as np

from neurosim.engine import Engine
from neurosim.loader import load_network


def chain_network(n_groups: int, size: int) -> dict:
    groups = {"g0": {"type": "constant", "value": 0.5, "size": size}}
    links = []
    for i in range(1, n_groups + 1):
        groups[f"g{i}"] = {"type": "neurons", "size": size, "transfer": "tanh"}
        links.append({"from": f"g{i - 1}", "to": f"g{i}", "kind": "one_to_all",
                      "init": {"dist": "normal", "std": float(1.0 / np.sqrt(size))}})
    return {"name": "chain", "seed": 1, "groups": groups, "links": links}


def chain_runners(size: int, n_groups: int = 10):
    """``(engine, engine_loop, numpy_loop)`` of the chain, checked to agree."""
    eng = Engine(load_network(chain_network(n_groups, size)))
    Ws = [link.W.copy() for link in eng.links]
    x0 = np.full((1, size), 0.5)

    def engine_loop(n):
        step = eng.step
        for _ in range(n):
            step()

    def numpy_loop(n):
        for _ in range(n):
            x = x0
            for W in Ws:
                x = np.tanh(x @ W.T)

    eng.step()                                   # same arithmetic: check the outputs agree
    x = x0
    for W in Ws:
        x = np.tanh(x @ W.T)
    assert np.allclose(eng.output(f"g{n_groups}"), x), "engine and hand loop disagree (chain)"
    return eng, engine_loop, numpy_loop
