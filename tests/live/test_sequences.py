"""Sequences of a live session that once broke its run directory or its replay: edits that reach the
run as it ends, a session with no tick, a replay with no live record to compare with, and an edit
that a phase's own ``set:`` made valid."""
from __future__ import annotations

import asyncio
import json
import time

import aiohttp

from neurosim.cli import main
from neurosim.live.session import Session
from neurosim.network import load_network
from neurosim.run import Run
from tests.live.conftest import ROOT, LiveProcess

LIVE = str(ROOT / "scripts/perac_live.yaml")


async def _flood(port: int, seconds: float) -> tuple[int, dict]:
    """Send parameter edits as fast as possible for ``seconds``; count the answers of each kind."""
    sent, got = 0, {"ok": 0, "finished": 0, "other": 0}
    async with aiohttp.ClientSession() as http:
        async with http.ws_connect(f"http://127.0.0.1:{port}/ws") as ws:
            async def send():
                nonlocal sent
                end = time.monotonic() + seconds
                while time.monotonic() < end:
                    await ws.send_str(json.dumps({"type": "set", "group": "vigilance", "key": "tEa_plus",
                                                  "value": str(20 + sent % 7)}))
                    sent += 1
                    await asyncio.sleep(0.001)

            async def receive():
                end = time.monotonic() + seconds + 3
                while time.monotonic() < end and (time.monotonic() < end - 3 or sum(got.values()) < sent):
                    try:
                        msg = await ws.receive(timeout=max(0.01, end - time.monotonic()))
                    except asyncio.TimeoutError:
                        break
                    if msg.type != aiohttp.WSMsgType.TEXT:
                        continue
                    d = json.loads(msg.data)
                    if d.get("ok"):
                        got["ok"] += 1
                    elif d.get("type") == "error" and d["message"].startswith("the run has finished"):
                        got["finished"] += 1
                    elif d.get("type") != "status":
                        got["other"] += 1
            await asyncio.gather(send(), receive())
    return sent, got


def test_every_edit_is_answered_when_the_run_ends_under_it(tmp_path):
    """Edits sent while the last phase ends and the run directory is saved were queued and never
    answered (nor applied, nor logged): each is now applied and logged, or refused as too late."""
    live = LiveProcess(tmp_path / "run", "--speed", "max", "--steps", "600")
    try:
        sent, got = asyncio.run(_flood(live.port, 3.0))
        rc, err = live.interrupt()
    finally:
        live.kill()
    assert rc == 0, err
    assert got["other"] == 0 and got["finished"] > 0 and got["ok"] + got["finished"] == sent, (sent, got)
    log = [json.loads(x) for x in (tmp_path / "run/inputs.jsonl").read_text().splitlines()]
    assert sum(e["input"] == "param" for e in log) == got["ok"]


def test_a_session_with_no_tick_has_its_log_and_replays(tmp_path, capsys):
    assert main(["run", LIVE, "--serve", "--port", "0", "--steps", "0", "--quiet", "--out", str(tmp_path / "a")]) == 0
    log = [json.loads(x) for x in (tmp_path / "a/inputs.jsonl").read_text().splitlines()]
    assert [e["input"] for e in log] == ["start", "session"] and log[0]["steps"] == 0
    assert main(["replay", str(tmp_path / "a"), "--quiet"]) == 0
    assert "identical to the live session's" in capsys.readouterr().out


def test_a_replay_with_no_live_record_says_it_cannot_compare(tmp_path, capsys):
    """A session killed before it saved has no record.npz: the replay said it DIFFERS."""
    assert main(["run", LIVE, "--serve", "--port", "0", "--steps", "10", "--quiet", "--out", str(tmp_path / "a")]) == 0
    (tmp_path / "a/record.npz").unlink()
    (tmp_path / "a/metrics.json").unlink()
    assert main(["replay", str(tmp_path / "a"), "--quiet"]) == 1
    out = capsys.readouterr().out
    assert "DIFFERS" not in out and "no live record.npz to compare it with" in out


TINY = """name: tiny
seed: 1
groups:
  noise: {type: noise, dist: uniform, size: 3, low: 0.0, high: 1.0}
record: [noise.out]
run:
  phases:
    - {name: a, steps: 20}
    - {name: b, steps: 20, set: {noise: {low: 2.0, high: 3.0}}}
"""


def test_an_edit_valid_after_a_phase_set_is_replayed(tmp_path, capsys):
    """`low: 2.5` at tick 25 is valid live (phase b set high to 3); the replay checked it against the
    file's `high: 1` and refused the session."""
    (tmp_path / "tiny.yaml").write_text(TINY)
    run = Run(load_network(tmp_path / "tiny.yaml"), out=tmp_path / "live", quiet=True)
    session = Session(run)
    replies = []

    def before_tick(r):
        if r.engine.t == 25:
            session.inputs.put(({"type": "set", "group": "noise", "key": "low", "value": "2.5"}, replies.append))
        session.before_tick(r)
    run.before_tick = before_tick
    run.execute()
    session.close()
    assert replies[0]["ok"] and replies[0]["tick"] == 25
    assert main(["replay", str(tmp_path / "live"), "--quiet"]) == 0, capsys.readouterr().err
    assert "identical to the live session's" in capsys.readouterr().out
    # and the check still refuses what no phase makes valid: high below the file's low in phase a
    log = tmp_path / "live/inputs.jsonl"
    log.write_text(log.read_text().replace('"tick": 25, "input": "param", "group": "noise", "key": "low", '
                                           '"old": 2.0, "new": 2.5',
                                           '"tick": 5, "input": "param", "group": "noise", "key": "high", '
                                           '"old": 1.0, "new": -1.0'))
    assert main(["replay", str(tmp_path / "live"), "--quiet"]) == 2
    assert "inputs.jsonl:3:1: error: 'high': group 'noise' (noise): value error, high (-1.0) is below low" \
        in capsys.readouterr().err
