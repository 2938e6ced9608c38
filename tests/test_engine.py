"""The scheduler (neurosim.engine): execution order, delays, every/phase, the phases of a tick,
the batch axis, determinism, and state (state_dict / load_state_dict / weights.npz).

The test group types (tst_counter, tst_probe, tst_learner, tst_noise, the tst_device cart with its
tst_sensor and tst_motor) are in conftest.py; they log their calls into ``events``.
"""
from __future__ import annotations

import numpy as np
import pytest

from neurosim.engine import Engine, group_seed
from neurosim.fileio import save_npz
from neurosim.errors import NetworkError


def updates(events, tick_len):
    """Group names in the order they updated, split into ticks of ``tick_len`` events."""
    names = [name for what, name, _ in events if what == "update"]
    return [names[i:i + tick_len] for i in range(0, len(names), tick_len)]


def seen(probe) -> list:
    """The first value of what a tst_probe received each tick (0 for nothing yet)."""
    return [float(v[0, 0]) for v in probe.seen]


# -- order ----------------------------------------------------------------------------------------
def test_chain_declared_in_reverse_runs_sources_first(engine, events):
    eng = engine("""
    groups:
      c: {type: tst_probe}
      b: {type: tst_probe}
      a: {type: tst_counter}
    links:
      - {from: b, to: c}
      - {from: a, to: b}
    """)
    assert eng.order == ["a", "b", "c"]
    eng.run(3)
    assert updates(events, 3) == [["a", "b", "c"]] * 3
    # zero delay: the value computed by a this tick reaches c in the same tick
    assert seen(eng.groups["c"]) == [1.0, 2.0, 3.0]


def test_ties_are_broken_by_declaration_order(engine, events):
    eng = engine("""
    groups:
      p2: {type: tst_probe}
      s: {type: tst_counter}
      p1: {type: tst_probe}
      q: {type: tst_counter}
      r: {type: tst_probe}
    links:
      - {from: s, to: p1}
      - {from: s, to: p2}
      - {from: q, to: r}
    """)
    # ready at the start: s, q -> s first (declared before q); then p2, p1 (declared before q) ...
    assert eng.order == ["s", "p2", "p1", "q", "r"]
    eng.run(2)
    assert updates(events, 5) == [["s", "p2", "p1", "q", "r"]] * 2


def test_order_is_the_same_for_every_engine(load):
    text = """
    groups:
      z: {type: tst_probe}
      y: {type: tst_probe}
      x: {type: tst_counter}
      w: {type: tst_counter}
    links:
      - {from: w, to: z}
      - {from: x, to: z}
      - {from: x, to: y}
    """
    orders = {tuple(Engine(load(text)).order) for _ in range(5)}
    assert orders == {("x", "y", "w", "z")}


# -- delays ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("k", [1, 3])
def test_delay_k_arrives_exactly_k_ticks_late(engine, k):
    eng = engine(f"""
    groups:
      a: {{type: tst_counter, size: 2}}
      b: {{type: tst_probe}}
    links:
      - {{from: a, to: b, delay: {k}}}
    """)
    eng.run(6)
    # a gives 1, 2, 3, ... on ticks 1, 2, 3 ...; b sees zeros for k ticks, then a's value from k ticks back
    expected = [0.0] * k + [float(n) for n in range(1, 7 - k)]
    assert seen(eng.groups["b"]) == expected
    assert eng.groups["b"].seen[0].shape == (1, 2)


def test_two_delays_from_one_source(engine):
    eng = engine("""
    groups:
      a: {type: tst_counter}
      b: {type: tst_probe}
    links:
      - {from: a, to: b, delay: 1}
      - {from: a, to: b, delay: 3}
      - {from: a.twice, to: b, delay: 1}
    """)
    eng.run(5)
    # tick n: (n-1) + (n-3) + 2 (n-1), missing terms are zeros
    assert seen(eng.groups["b"]) == [0.0, 3.0, 6.0, 10.0, 14.0]


def test_delay_breaks_a_loop(engine):
    # a accumulates: a(t) = 1 + a(t-1) through b (zero delay) and a delayed link back
    eng = engine("""
    groups:
      one: {type: constant, value: [1]}
      a: {type: neurons}
      b: {type: neurons}
    links:
      - {from: one, to: a}
      - {from: b, to: a, delay: 1}
      - {from: a, to: b}
    """)
    assert eng.order == ["one", "a", "b"]
    vals = []
    for _ in range(4):
        eng.step()
        vals.append(float(eng.output("a")[0, 0]))
    assert vals == [1.0, 2.0, 3.0, 4.0]


def test_delay_restarts_with_zeros_after_reset(engine):
    eng = engine("""
    groups:
      a: {type: tst_counter}
      b: {type: tst_probe}
    links:
      - {from: a, to: b, delay: 2}
    """)
    eng.run(4)
    eng.reset()
    eng.run(3)
    assert seen(eng.groups["b"]) == [0.0, 0.0, 1.0]


# -- every / phase --------------------------------------------------------------------------------
def test_every_and_phase_hold_the_output_between_runs(engine, events):
    eng = engine("""
    groups:
      slow: {type: tst_counter, every: 3, phase: 1}
      p: {type: tst_probe}
    links:
      - {from: slow, to: p}
    """)
    ran = []
    for _ in range(8):
        events.clear()
        eng.step()
        ran.append([name for _, name, _ in events])
    # slow runs when tick % 3 == 1 (ticks counted from 0): ticks 1, 4, 7; p runs every tick
    assert [t for t, names in enumerate(ran) if "slow" in names] == [1, 4, 7]
    assert all("p" in names for names in ran)
    # between its runs, slow's output holds (and it starts at zeros)
    assert seen(eng.groups["p"]) == [0.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 3.0]


def test_every_with_default_phase(engine):
    eng = engine("""
    groups:
      slow: {type: tst_counter, every: 2}
      p: {type: tst_probe}
    links:
      - {from: slow, to: p}
    """)
    eng.run(5)
    assert seen(eng.groups["p"]) == [1.0, 1.0, 2.0, 2.0, 3.0]


def test_a_learning_group_with_every_learns_only_on_its_ticks(engine):
    eng = engine("""
    groups:
      a: {type: tst_counter}
      l: {type: tst_learner, every: 2, phase: 1}
    links:
      - {from: a, to: l}
    """)
    eng.run(6)
    assert eng.groups["l"].count == 3
    assert [float(x[0, 0]) for x, _ in eng.groups["l"].learned] == [2.0, 4.0, 6.0]


# -- the phases of a tick -------------------------------------------------------------------------
LEARN_NET = """
groups:
  l: {type: tst_learner}
  src: {type: tst_counter}
  after: {type: tst_probe}
links:
  - {from: src, to: l}
  - {from: l, to: after}
  - {from: after, to: l, port: teach}
"""


def test_learning_runs_after_every_activity(engine, events):
    eng = engine(LEARN_NET)
    # the teach link (at="learn") does not order the updates: no cycle, and l still runs before after
    assert eng.order == ["src", "l", "after"]
    eng.run(3)
    phases = [(what, name) for what, name, _ in events]
    tick = [("update", "src"), ("update", "l"), ("update", "after"), ("learn", "l")]
    assert phases == tick * 3
    l = eng.groups["l"]
    # learn() sees the output 'after' computed in this same tick (src's n), through the learn port
    assert [float(teach[0, 0]) for _, teach in l.learned] == [1.0, 2.0, 3.0]
    assert [float(x[0, 0]) for x, _ in l.learned] == [1.0, 2.0, 3.0]
    # the learn port is present only in learn()
    assert l.ports_seen[:2] == [("update", ["input"]), ("learn", ["input", "teach"])]
    assert l.memory.tolist() == [6.0]


def test_learning_off_in_the_engine_or_the_group(engine, load, events):
    eng = engine(LEARN_NET, learning=False)
    eng.run(3)
    assert eng.groups["l"].count == 0 and not any(what == "learn" for what, _, _ in events)
    eng.learning = True
    eng.run(1)
    assert eng.groups["l"].count == 1
    frozen = engine(LEARN_NET, ["groups.l.learning=false"])
    frozen.run(3)
    assert frozen.groups["l"].count == 0


CART_NET = """
devices:
  cart: {type: tst_device, start: 10}
groups:
  pos: {type: tst_sensor, device: cart}
  pos2: {type: tst_sensor, device: cart}
  speed: {type: constant, value: [2]}
  motor: {type: tst_motor, device: cart}
  l: {type: tst_learner}
links:
  - {from: speed, to: motor}
  - {from: pos, to: l}
"""


def test_devices_sense_once_then_act_and_advance_after_learning(engine, events):
    eng = engine(CART_NET)
    eng.run(2)
    assert eng.order == ["pos", "pos2", "speed", "motor", "l"]
    tick = [("update", "pos"), ("sense", "cart"), ("update", "pos2"),
            ("update", "motor"), ("update", "l"), ("learn", "l"), ("act", "cart"), ("advance", "cart")]
    # sense() is called once a tick although two groups read the cart ('speed', a constant, logs nothing)
    got = [(what, name) for what, name, _ in events]
    assert got == tick * 2
    # the cart moved by speed * dt after the tick: the sensor sees 10 then 12
    assert [float(x[0, 0]) for x in eng.groups["l"].updates] == [10.0, 12.0]
    assert eng.devices["cart"].x.tolist() == [14.0]


# -- batch ----------------------------------------------------------------------------------------
BATCH_NET = """
groups:
  a: {type: constant, value: [1, 2]}
  noise: {type: tst_noise, size: 4}
  n: {type: neurons, size: 2}
  d: {type: tst_probe}
  l: {type: tst_learner, size: 2}
links:
  - {from: a, to: n}
  - {from: noise, to: n, kind: one_to_all, init: {dist: uniform}}
  - {from: n, to: d, delay: 1}
  - {from: a, to: l}
"""


def test_batch_of_three_with_learning_off(engine):
    eng = engine(BATCH_NET, batch=3, learning=False)
    eng.run(2)
    assert eng.output("a").shape == (3, 2)
    assert eng.output("noise").shape == (3, 4)
    assert eng.output("n").shape == (3, 2)
    assert eng.output("d").shape == (3, 2)
    assert eng.output("l").shape == (3, 2)
    assert np.array_equal(eng.output("a"), np.tile([1.0, 2.0], (3, 1)))
    # every sample gets its own noise, and the dense link maps each sample on its own
    noise = eng.output("noise")
    assert not np.allclose(noise[0], noise[1])
    W = eng.links[1].W
    assert np.allclose(eng.output("n"), noise @ W.T + [1.0, 2.0])
    assert eng.groups["l"].count == 0


def test_batch_with_learning_is_refused(load):
    spec = load(BATCH_NET)
    with pytest.raises(NetworkError) as info:
        Engine(spec, batch=3, learning=True)
    assert "learning runs only with batch 1" in info.value.message
    assert "learning off" in info.value.message
    eng = Engine(spec, batch=3, learning=False)
    with pytest.raises(NetworkError, match="batch 1"):
        eng.learning = True
    eng1 = Engine(spec)
    eng1.run(2)
    with pytest.raises(NetworkError, match="batch 1"):
        eng1.reset(batch=3)
    assert eng1.batch == 1 and eng1.t == 2          # the refused reset changed nothing
    eng1.step()
    assert eng1.output("n").shape == (1, 2)


def test_batch_must_be_positive(load):
    with pytest.raises(NetworkError, match="batch must be >= 1"):
        Engine(load(BATCH_NET), batch=0)


# -- determinism ----------------------------------------------------------------------------------
DET_NET = """
seed: 5
groups:
  noise: {type: tst_noise, size: 4}
  noise2: {type: tst_noise, size: 3}
  n: {type: neurons, size: 3, transfer: tanh}
links:
  - {from: noise, to: n, kind: one_to_all, init: {dist: normal, std: 0.5}}
  - {from: noise2, to: n, kind: one_to_all, init: uniform}
  - {from: n, to: n, kind: one_to_all, init: normal, delay: 1}
"""


def trace(eng, steps=100):
    out = []
    for _ in range(steps):
        eng.step()
        out.append(np.concatenate([eng.output(g).ravel() for g in ("noise", "noise2", "n")]))
    return np.stack(out)


def test_same_seed_is_bit_identical(load):
    a = Engine(load(DET_NET))
    b = Engine(load(DET_NET))
    for la, lb in zip(a.links, b.links):
        assert np.array_equal(la.W, lb.W)
    assert np.array_equal(trace(a), trace(b))      # exact equality, not allclose


def test_other_seed_differs(load):
    a = trace(Engine(load(DET_NET)))
    b = trace(Engine(load(DET_NET), seed=6))
    c = trace(Engine(load(DET_NET, ["seed=6"])))
    assert not np.allclose(a, b)
    assert np.array_equal(b, c)                    # Engine(seed=) and the file's seed agree


def test_groups_have_their_own_streams(load):
    eng = Engine(load(DET_NET))
    eng.step()
    # two groups of one type do not share a generator
    assert not np.allclose(eng.output("noise")[0, :3], eng.output("noise2")[0])
    # a group's stream comes from the seed and its own name: adding a group does not change it
    other = Engine(load(DET_NET.replace("groups:\n", "groups:\n  extra: {type: tst_noise}\n")))
    other.step()
    assert np.array_equal(eng.output("noise"), other.output("noise"))
    expected = np.random.default_rng(group_seed(5, "noise")).normal(size=(1, 4))
    assert np.array_equal(eng.output("noise"), expected)


# -- state ----------------------------------------------------------------------------------------
STATE_NET = """
name: stateful
groups:
  a: {type: tst_counter, size: 2}
  l: {type: tst_learner, size: 3}
links:
  - {from: a, to: l, kind: one_to_all, learn: true}
"""
WKEY = "link:a.out->l.input"


def test_state_dict_names_link_weights_and_group_state(engine):
    eng = engine(STATE_NET)
    state = eng.state_dict()
    assert set(state) == {WKEY, "group:l:memory", "group:l:count"}
    assert state[WKEY].shape == (3, 2) and not state[WKEY].any()   # learnable: zeros by default
    eng.run(4)
    assert np.array_equal(eng.state_dict()[WKEY], np.full((3, 2), 4.0))   # +1 per learn()
    assert eng.structure() == {WKEY: (3, 2), "group:l:memory": (3,), "group:l:count": (1,)}


def test_state_round_trip_through_weights_npz(engine, tmp_path):
    eng = engine(STATE_NET)
    eng.run(5)
    eng.groups["l"].memory = np.array([1.0, 2.0, 3.0])
    path = eng.save(tmp_path / "weights.npz")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["net.yaml", "weights.npz"]   # no temporary left
    with np.load(path, allow_pickle=False) as f:
        assert set(f.files) == {WKEY, "group:l:memory", "group:l:count", "meta:network", "meta:network_hash"}
        assert np.array_equal(f[WKEY], np.full((3, 2), 5.0))
    fresh = engine(STATE_NET)
    fresh.load(path)
    assert np.array_equal(fresh.links[0].W, np.full((3, 2), 5.0))
    assert fresh.groups["l"].memory.tolist() == [1.0, 2.0, 3.0] and fresh.groups["l"].count == 5
    fresh.run(1)                                   # learning goes on from there
    # the update used the loaded weights: each of the 3 neurons gets 5 * 1 + 5 * 1 from a = (1, 1)
    assert fresh.groups["l"].updates[0].tolist() == [[10.0] * 3]
    assert np.array_equal(fresh.links[0].W, np.full((3, 2), 6.0))
    assert fresh.groups["l"].count == 6


def test_state_of_included_groups_round_trips(engine, write, tmp_path):
    write(STATE_NET.replace("name: stateful\n", ""), "part.yaml")
    text = """
    include: [{file: part.yaml, prefix: p}]
    groups:
      top: {type: tst_probe}
    links:
      - {from: p/l, to: top}
    """
    eng = engine(text)
    eng.run(2)
    path = eng.save(tmp_path / "w.npz")
    fresh = engine(text)
    fresh.load(path)
    assert np.array_equal(fresh.links[1].W, np.full((3, 2), 2.0))
    assert fresh.groups["p/l"].count == 2


def test_two_links_with_the_same_ends_have_their_own_weights(engine, tmp_path):
    text = STATE_NET + "  - {from: a, to: l, kind: one_to_all, init: uniform, learn: true}\n"
    eng = engine(text)
    state = eng.state_dict()
    assert {WKEY + "#0", WKEY + "#1"} <= set(state)
    assert not state[WKEY + "#0"].any() and state[WKEY + "#1"].any()
    eng.run(2)                                     # each learns: +1 per tick
    fresh = engine(text)
    fresh.load(eng.save(tmp_path / "w.npz"))
    assert np.array_equal(fresh.links[0].W, np.full((3, 2), 2.0))
    assert np.array_equal(fresh.links[1].W, state[WKEY + "#1"] + 2.0)


def test_load_weights_of_another_network(engine, tmp_path):
    eng = engine(STATE_NET)
    path = eng.save(tmp_path / "w.npz")
    other = engine(STATE_NET.replace("links:\n", "  b: {type: tst_counter, size: 2}\nlinks:\n")
                   + "  - {from: b, to: l, kind: one_to_all, learn: true}\n")
    with pytest.raises(NetworkError) as info:
        other.load(path)
    assert "weights do not fit this network" in info.value.message
    assert "missing link:b.out->l.input" in info.value.message
    assert str(info.value.loc) == str(path)
    smaller = engine("""
    groups:
      a: {type: tst_counter, size: 2}
    """)
    with pytest.raises(NetworkError) as info:
        smaller.load(path)
    assert "not in this network: " in info.value.message and WKEY in info.value.message


def test_load_weights_of_other_shapes(engine, tmp_path):
    path = engine(STATE_NET).save(tmp_path / "w.npz")
    other = engine(STATE_NET.replace("size: 3", "size: 4"))
    with pytest.raises(NetworkError) as info:
        other.load(path)
    assert info.value.key == WKEY
    assert "has shape (3, 2), expected (4, 2)" in info.value.message


def test_load_group_state_of_another_shape(engine):
    eng = engine(STATE_NET)
    state = eng.state_dict()
    state["group:l:memory"] = np.zeros(7)
    with pytest.raises(NetworkError) as info:
        eng.load_state_dict(state, "w.npz")
    assert "group:l:memory" in info.value.message and "(7,)" in info.value.message


def test_weights_file_that_is_not_an_npz_or_needs_pickle(engine, tmp_path):
    eng = engine(STATE_NET)
    bad = tmp_path / "bad.npz"
    bad.write_text("not a zip file")
    with pytest.raises(NetworkError, match="cannot read weights"):
        eng.load(bad)
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, **{WKEY: np.array([{"a": 1}], dtype=object)})
    with pytest.raises(NetworkError, match="cannot read weights"):
        eng.load(pickled)
    with pytest.raises(NetworkError, match="cannot read weights"):
        eng.load(tmp_path / "missing.npz")


def test_save_is_atomic(tmp_path, monkeypatch):
    path = save_npz(tmp_path / "w.npz", {"x": np.arange(3)})

    def broken_savez(file, **arrays):
        with open(file, "wb") as f:
            f.write(b"half a file")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", broken_savez)
    with pytest.raises(OSError):
        save_npz(path, {"x": np.arange(5)})
    monkeypatch.undo()
    with np.load(path, allow_pickle=False) as f:
        assert f["x"].tolist() == [0, 1, 2]       # the old file is intact
    assert [p.name for p in tmp_path.iterdir()] == ["w.npz"]   # and no temporary is left
