"""The live page in a real headless Chromium against a ``neurosim live`` subprocess.

The tests share one server (``scripts/perac_live.yaml`` at 20 ticks per second) and run in this
order; the last interrupts it with SIGINT and replays the session it recorded.
"""
from __future__ import annotations

import json
import time

import numpy as np

from tests.live.conftest import ROOT, wait_for

# where the vigilance group is in the file: a refused edit points there, as a file's mistake would
VIGILANCE_LINE = next(i for i, line in enumerate((ROOT / "scripts/perac_live.yaml").read_text().splitlines(), 1)
                      if line.startswith("  vigilance:"))


def open_page(browser, live):
    page = browser.new_page(viewport={"width": 1600, "height": 1000})
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(live.url)
    page.errors = errors
    wait_for(lambda: page.evaluate("(liveState.counts.world || 0) > 0 && liveState.status !== null"))
    return page


def status(page):
    return page.evaluate("liveState.status")


def heading(page):
    return page.evaluate("liveState.frames.world.pose.data[2]")


def tick_of_world(page):
    return page.evaluate("liveState.counts.world")


def canvas_ink(page, selector):
    """How many pixels of a canvas are drawn (not transparent)."""
    return page.evaluate(f"""(() => {{ const c = document.querySelector({json.dumps(selector)});
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; let n = 0;
        for (let i = 3; i < d.length; i += 4) if (d[i]) n++; return n; }})()""")


def test_page_opens_world_and_a_group_plot_update(browser, live):
    page = open_page(browser, live)
    assert page.evaluate("document.title") == "neurosim live: perac_live"
    n0 = tick_of_world(page)
    wait_for(lambda: tick_of_world(page) >= n0 + 3)          # the world view keeps coming
    assert canvas_ink(page, "#world") > 1000                  # route, landmarks, robot drawn
    # choose an output from the list, as a user does
    page.select_option("#output-list", "places.activity")
    page.click("#add-plot")
    wait_for(lambda: page.evaluate("(liveState.counts['group:places.activity'] || 0) >= 3"))
    assert canvas_ink(page, "canvas[data-ref='places.activity']") > 50
    # a scalar is a time series that grows
    page.evaluate("addPlot('vigilance.out')")
    wait_for(lambda: page.evaluate("liveState.plots.find(p => p.ref === 'vigilance.out').hist.length >= 3"))
    # the network drawing: clicking a box opens its plot and its parameters
    box = page.evaluate("liveState.boxes['places']")
    rect = page.evaluate("(() => { const r = document.querySelector('#graph').getBoundingClientRect(); return [r.left, r.top]; })()")
    page.mouse.click(rect[0] + box[0], rect[1] + box[1])
    wait_for(lambda: page.evaluate("document.querySelector('#params h3') && document.querySelector('#params h3').textContent")
             == "places (place_cells)")
    assert page.evaluate("liveState.plots.some(p => p.ref === 'places.activity')")
    assert page.evaluate("liveState.counts.activity") > 0
    assert page.errors == []
    page.close()


def test_plots_named_in_the_address_open_with_the_page_and_paints_are_throttled(browser, live):
    page = browser.new_page(viewport={"width": 1600, "height": 1000})
    page.goto(live.url + "?plot=vigilance,places.activity&plot=nosuch.out")
    wait_for(lambda: page.evaluate("(liveState.counts['group:places.activity'] || 0) >= 3"))
    assert page.evaluate("liveState.plots.map(p => p.ref)") == ["vigilance.out", "places.activity"]
    assert "no output nosuch.out" in page.inner_text("#messages")
    # the page paints on its own clock: at most 8 paints a second however many frames come in
    p0, t0 = page.evaluate("[liveState.paints, performance.now()]")
    time.sleep(2.0)
    p1, t1 = page.evaluate("[liveState.paints, performance.now()]")
    assert 0 < p1 - p0 <= 8 * (t1 - t0) / 1000 + 1
    page.close()


def test_arrow_keys_turn_the_robot_and_release_hands_control_back(browser, live):
    page = open_page(browser, live)
    assert status(page)["driving"] is False
    h0 = heading(page)
    page.keyboard.down("ArrowLeft")
    wait_for(lambda: status(page)["driving"])
    time.sleep(0.4)
    turned = (heading(page) - h0) % 360.0
    assert 30.0 < turned < 330.0                               # left = counter-clockwise, 8 deg a tick
    page.keyboard.up("ArrowLeft")
    t_release = time.monotonic()
    wait_for(lambda: not status(page)["driving"], timeout=2.0)
    assert time.monotonic() - t_release < 1.0                  # the release itself stops driving (+ status period)
    log = [json.loads(x) for x in (live.out / "inputs.jsonl").read_text().splitlines()]
    person = [e for e in log if e["input"] == "person"]
    assert any(e["active"] and e["turn"] == 1.0 for e in person) and not person[-1]["active"]
    page.close()


def test_a_stubbed_gamepad_steers(browser, live):
    page = browser.new_page()
    # the standard mapping: the left stick's x is axes[0]; -1 is full left
    page.add_init_script("window.__axes = [0, 0]; navigator.getGamepads = () => "
                         "[{id: 'stub', mapping: 'standard', axes: window.__axes, buttons: []}];")
    page.goto(live.url)
    wait_for(lambda: page.evaluate("(liveState.counts.world || 0) > 0 && liveState.status !== null"))
    h0 = heading(page)
    page.evaluate("window.__axes[0] = 1.0")                    # full right
    wait_for(lambda: status(page)["driving"])
    time.sleep(0.4)
    assert 30.0 < (h0 - heading(page)) % 360.0 < 330.0         # right = clockwise
    page.evaluate("window.__axes[0] = 0.0")                    # stick released: dead-man
    wait_for(lambda: not status(page)["driving"], timeout=2.0)
    page.close()


def test_pause_step_resume(browser, live):
    page = open_page(browser, live)
    page.click("#pause")
    wait_for(lambda: status(page)["paused"])
    t0 = status(page)["tick"]
    time.sleep(0.5)
    assert status(page)["tick"] == t0                          # no tick while paused
    page.click("#step")
    wait_for(lambda: status(page)["tick"] == t0 + 1)
    time.sleep(0.3)
    assert status(page)["tick"] == t0 + 1 and status(page)["paused"]
    page.click("#resume")
    wait_for(lambda: status(page)["tick"] > t0 + 3)
    assert not status(page)["paused"]
    page.close()


def test_edit_a_parameter_valid_then_invalid(browser, live):
    page = open_page(browser, live)
    page.evaluate("selectGroup('vigilance')")
    wait_for(lambda: page.query_selector("#params input[name='tP_plus']"))
    assert "confidence" in page.inner_text("#params").lower() or "tP_plus" in page.inner_text("#params")
    page.fill("#params input[name='tP_plus']", "0.9")
    page.press("#params input[name='tP_plus']", "Enter")
    msg = wait_for(lambda: page.evaluate("liveState.lastSet"))
    assert msg["group"] == "vigilance" and msg["key"] == "tP_plus" and msg["old"] == 0.95 and msg["new"] == 0.9
    assert page.inner_text("#param-result").startswith("vigilance.tP_plus: 0.95 → 0.9 from tick")
    log = [json.loads(x) for x in (live.out / "inputs.jsonl").read_text().splitlines()]
    assert {"tick": msg["tick"], "input": "param", "group": "vigilance", "key": "tP_plus", "old": 0.95,
            "new": 0.9} in log
    # an invalid value: the file's message, nothing changed
    page.fill("#params input[name='tEa_plus']", "-3")               # declared >= 0
    page.press("#params input[name='tEa_plus']", "Enter")
    err = wait_for(lambda: page.evaluate("liveState.lastError"))
    assert err["message"].endswith(f"perac_live.yaml:{VIGILANCE_LINE}:3: error: 'tEa_plus': group 'vigilance' (vigilance): "
                                   "input should be greater than or equal to 0 (got -3)"), err
    assert page.inner_text("#param-result") == err["message"]
    page.evaluate("send({type: 'params', group: 'vigilance'})")      # read back: nothing changed
    wait_for(lambda: page.evaluate("document.querySelector(\"#params input[name='tEa_plus']\").value") == "30")
    page.close()


def test_lost_page_stops_driving_within_half_a_second(browser, live):
    watcher = open_page(browser, live)
    page = open_page(browser, live)
    page.check("#takeover")                                    # drives with no key held
    wait_for(lambda: status(watcher)["driving"])
    n = len((live.out / "inputs.jsonl").read_text().splitlines())
    page.close()                                               # the tab is closed mid-drive
    t0 = time.monotonic()

    def released():
        lines = (live.out / "inputs.jsonl").read_text().splitlines()[n:]
        return any(json.loads(x).get("input") == "person" and not json.loads(x)["active"] for x in lines)

    wait_for(released, timeout=2.0, every=0.01)
    assert time.monotonic() - t0 < 0.5
    watcher.close()


def test_five_pages_at_once(browser, live):
    pages = [browser.new_page(viewport={"width": 640, "height": 400}) for _ in range(5)]
    for p in pages:
        p.goto(live.url)
    for p in pages:
        wait_for(lambda: p.evaluate("(liveState.counts.world || 0) > 0"))
    counts = [p.evaluate("liveState.counts.world") for p in pages]
    time.sleep(0.6)
    assert all(p.evaluate("liveState.counts.world") > c for p, c in zip(pages, counts))
    for p in pages:
        p.close()


def test_ctrl_c_saves_a_loadable_run_directory_and_replay_is_bit_identical(live):
    from neurosim.engine import Engine
    from neurosim.live.replay import replay
    from neurosim.network import load_network

    rc, err = live.interrupt()
    assert rc == 130, err
    assert f"saved weights, record and metrics in {live.out}" in err
    for name in ("network.yaml", "record.npz", "weights.npz", "metrics.json", "inputs.jsonl"):
        assert (live.out / name).exists(), name
    metrics = json.loads((live.out / "metrics.json").read_text())
    assert metrics["status"] == "interrupted" and metrics["ticks"] > 0
    assert metrics["teacher_active_fraction"] > 0                 # the person's driving was counted
    eng = Engine(load_network(live.out / "network.yaml"))
    eng.load(live.out / "weights.npz")
    eng.close()
    run, same = replay(live.out, out=live.out.parent / "replay")
    assert same
    with np.load(live.out / "record.npz") as a, np.load(live.out.parent / "replay" / "record.npz") as b:
        assert len(a["t"]) == metrics["ticks"] and np.array_equal(a["pose"], b["pose"])
