"""A link's random weights come from its own ends (source, target, port), not its place in the list:
adding or moving a link leaves every other link's weights as they were (issue 9, "edits stay local")."""
from __future__ import annotations

import numpy as np

from neurosim.engine import Engine
from neurosim.loader import load_network

GROUPS = {"a": {"type": "constant", "value": [1.0, 2.0, 3.0]},
          "b": {"type": "neurons", "size": 4},
          "c": {"type": "neurons", "size": 2},
          "d": {"type": "neurons", "size": 5}}
LINKS = [{"from": "a", "to": "b", "kind": "one_to_all", "init": {"dist": "normal", "std": 1.0}},
         {"from": "b", "to": "c", "kind": "random", "p": 0.5, "init": "uniform"},
         {"from": "a", "to": "c", "kind": "one_to_all", "init": "uniform"},
         {"from": "a", "to": "c", "kind": "one_to_all", "init": "uniform"}]       # the same ends twice


def weights(links) -> dict:
    eng = Engine(load_network({"name": "seeds", "seed": 5, "groups": GROUPS, "links": links}))
    return {link.name: (link.W.copy(), getattr(link, "mask", None)) for link in eng.links}


def same(x, y):
    return np.array_equal(x[0], y[0]) and (x[1] is None) == (y[1] is None) and (x[1] is None or np.array_equal(x[1], y[1]))


def test_inserting_a_link_leaves_the_others_weights_identical():
    before = weights(LINKS)
    extra = {"from": "a", "to": "d", "kind": "one_to_all", "init": "normal"}
    for at in range(len(LINKS) + 1):                     # above each link, and at the end
        after = weights(LINKS[:at] + [extra] + LINKS[at:])
        assert set(after) == set(before) | {"a.out->d.input"}
        for name, w in before.items():
            assert same(after[name], w), f"inserting a link at {at} changed {name}"


def test_moving_links_keeps_their_weights_and_duplicates_are_told_apart_by_order():
    before = weights(LINKS)
    after = weights(LINKS[::-1])
    assert set(after) == set(before) == {"a.out->b.input", "b.out->c.input",
                                         "a.out->c.input#0", "a.out->c.input#1"}
    for name in ("a.out->b.input", "b.out->c.input"):
        assert same(after[name], before[name])
    # the two links a -> c are the first and second with those ends, whatever their place
    assert same(after["a.out->c.input#0"], before["a.out->c.input#0"])
    assert not np.array_equal(before["a.out->c.input#0"][0], before["a.out->c.input#1"][0])
    # another seed, other weights
    other = Engine(load_network({"name": "seeds", "seed": 6, "groups": GROUPS, "links": LINKS}))
    assert not np.array_equal(other.links[0].W, before["a.out->b.input"][0])
