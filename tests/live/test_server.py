"""The live server without a browser: its protocol, bad messages, the dead-man rule, loopback only.

A small run of ``scripts/perac_live.yaml`` goes on in a thread of the test (the server in its
own), on a free loopback port.
"""
from __future__ import annotations

import asyncio
import json
import threading
import time
from pathlib import Path

import aiohttp
import pytest

from neurosim.live.frames import unpack
from neurosim.live.info import static_info
from neurosim.live.server import LiveServer
from neurosim.live.session import Session
from neurosim.network import load_network
from neurosim.run import Run

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    run = Run(load_network(ROOT / "scripts/perac_live.yaml"), out=tmp_path_factory.mktemp("srv") / "run",
              steps=None, quiet=True)
    session = Session(run, speed=50.0)
    server = LiveServer(session, static_info(run), "127.0.0.1", 0).start()
    thread = threading.Thread(target=lambda: _execute(run), daemon=True)
    thread.start()
    end = time.monotonic() + 10
    while run.engine.t < 5 and time.monotonic() < end:             # the run is under way
        time.sleep(0.02)
    yield server, session
    run._stop = True
    thread.join(10)
    server.stop()


def _execute(run):
    try:
        run.execute()
    except KeyboardInterrupt:
        pass


async def _talk(port, messages, expect, timeout=3.0):
    """Send ``messages`` on one websocket; collect JSON answers until ``expect`` of them have come."""
    answers = []
    async with aiohttp.ClientSession() as http:
        async with http.ws_connect(f"http://127.0.0.1:{port}/ws") as ws:
            for m in messages:
                if isinstance(m, bytes):
                    await ws.send_bytes(m)
                else:
                    await ws.send_str(m)
            end = time.monotonic() + timeout
            while len(answers) < expect and time.monotonic() < end:
                msg = await ws.receive(timeout=end - time.monotonic())
                if msg.type == aiohttp.WSMsgType.TEXT:
                    answers.append(json.loads(msg.data))
                elif msg.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED):
                    break
    return answers


def test_garbage_and_oversized_messages_get_an_error_and_the_server_goes_on(served):
    server, session = served
    bad = ["garbage", "[1, 2]", json.dumps({"type": "explode"}), json.dumps({"type": "set", "group": "x"}),
           json.dumps({"type": "drive", "active": True, "turn": 7}), "x" * 100_000, b"\x00\x01binary",
           "[" * 2000 + "]" * 2000, json.dumps({"type": "set", "group": [], "key": "k", "value": 1}),
           json.dumps({"type": "params", "group": {"a": 1}}), json.dumps({"type": ["set"]})]
    answers = asyncio.run(_talk(server.port, bad, expect=len(bad)))
    assert [a["type"] for a in answers] == ["error"] * len(bad)
    msgs = [a["message"] for a in answers]
    assert msgs[0] == "not JSON" and msgs[1].startswith("expected {\"type\": ...}")
    assert msgs[3] == "message 'set' needs key, value"
    assert msgs[4] == "'turn' must be a number in [-1, 1]"
    assert msgs[5] == "message too long (100000 bytes; at most 4096)"
    assert msgs[6] == "binary messages are not understood"
    assert msgs[7] == "JSON nested too deep" and msgs[8] == msgs[9] == "'group' must be a string"
    assert msgs[10].startswith("expected {\"type\": ...}")
    assert session.drive[0] is False                            # the bad drive changed nothing
    # still serving: a status frame and a world frame arrive on a new connection
    frames = asyncio.run(_frames(server.port, ["status", "world"]))
    assert frames["status"]["type"] == "status" and frames["status"]["tick"] > 0
    head, parts = frames["world"]
    assert head["view"] == "world" and parts["pose"].shape == (1, 3) and parts["trajectory"].shape[1] == 2


async def _frames(port, views, timeout=3.0):
    got = {}
    async with aiohttp.ClientSession() as http:
        async with http.ws_connect(f"http://127.0.0.1:{port}/ws") as ws:
            await ws.send_str(json.dumps({"type": "subscribe", "views": views}))
            end = time.monotonic() + timeout
            while len(got) < len(views) and time.monotonic() < end:
                msg = await ws.receive(timeout=end - time.monotonic())
                if msg.type == aiohttp.WSMsgType.TEXT:
                    d = json.loads(msg.data)
                    got.setdefault(d["type"], d)
                elif msg.type == aiohttp.WSMsgType.BINARY:
                    head, parts = unpack(msg.data)
                    got.setdefault(head["view"], (head, parts))
    return got


def test_a_silent_page_stops_driving_after_half_a_second(served):
    """Connected but no repeated command (a frozen tab): the dead-man rule hands control back."""
    server, session = served

    async def drive_once_then_wait():
        async with aiohttp.ClientSession() as http:
            async with http.ws_connect(f"http://127.0.0.1:{server.port}/ws") as ws:
                await ws.send_str(json.dumps({"type": "drive", "active": True, "turn": 0.5}))
                t0 = time.monotonic()
                on = off = None
                while time.monotonic() - t0 < 2.0 and off is None:
                    state = session._applied.get("teacher", (False,))[0]
                    if state and on is None:
                        on = time.monotonic() - t0
                    if on is not None and not state:
                        off = time.monotonic() - t0
                    await asyncio.sleep(0.005)
                return on, off

    on, off = asyncio.run(drive_once_then_wait())
    assert on is not None and on < 0.2
    assert off is not None and 0.45 < off < 0.6                 # 0.5 s, then the next tick boundary (50 ticks/s)


def test_the_server_listens_on_loopback_only(served):
    server, _ = served
    listening = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            addr, port = local.split(":")
            if state == "0A" and int(port, 16) == server.port:     # LISTEN
                listening.append(addr)
    assert listening == ["0100007F"]                              # 127.0.0.1, and nothing else


def test_info_describes_groups_graph_and_world(served):
    server, _ = served

    async def get():
        async with aiohttp.ClientSession() as http:
            async with http.get(f"http://127.0.0.1:{server.port}/api/info") as r:
                info = await r.json()
            async with http.get(f"http://127.0.0.1:{server.port}/") as r:
                page = await r.text()
            async with http.get(f"http://127.0.0.1:{server.port}/static/live.js") as r:
                js = await r.text()
        return info, page, js

    info, page, js = asyncio.run(get())
    assert [g["name"] for g in info["groups"]][:3] == ["percepts", "merge", "places"]
    assert info["groups"][0]["outputs"] == {"what": [14, 14], "where": [14, 36]}
    graph = info["graph"]                                          # neurosim graph's own drawing
    assert set(graph["boxes"]) == {g["name"] for g in info["groups"]}
    assert graph["boxes"]["percepts"]["layer"] == 0 and graph["boxes"]["percepts"]["role"] == "sensor"
    learn = [e for e in graph["edges"] if e["learn"]]
    assert [(e["src"], e["dst"]) for e in learn] == [("places", "pa")] and learn[0]["colour"] == "#c0392b"
    assert all(len(e["points"]) >= 2 for e in graph["edges"])
    assert len(info["world"]["landmarks"]) == 14 and info["world"]["closed"] is True
    assert "http" not in page.replace("http-equiv", "") and "//cdn" not in js   # nothing from elsewhere


def test_only_the_page_itself_is_served(served):
    """Another site's page in the same browser (its Origin), or a DNS name re-pointed at 127.0.0.1, is refused."""
    server, _ = served
    own = f"127.0.0.1:{server.port}"

    async def handshake(**kw):
        async with aiohttp.ClientSession() as http:
            try:
                async with http.ws_connect(f"http://{own}/ws", **kw) as ws:
                    await ws.send_str(json.dumps({"type": "subscribe", "views": ["status"]}))
                    return json.loads((await ws.receive(timeout=3)).data)["type"]
            except aiohttp.WSServerHandshakeError as exc:
                return exc.status

    async def info(origin):
        async with aiohttp.ClientSession() as http:
            async with http.get(f"http://{own}/api/info", headers={"Origin": origin}) as r:
                return r.status

    assert asyncio.run(handshake(origin="http://evil.example")) == 403
    assert asyncio.run(handshake(origin=f"http://evil.example:{server.port}",
                                 headers={"Host": f"evil.example:{server.port}"})) == 403
    assert asyncio.run(info("http://evil.example")) == 403
    assert asyncio.run(handshake(origin=f"http://{own}")) == "status"      # the page's own address
    assert asyncio.run(handshake(origin=f"http://localhost:{server.port}",
                                 headers={"Host": f"localhost:{server.port}"})) == "status"
    assert asyncio.run(handshake()) == "status"                            # a tool: no Origin


def test_unknown_views_and_values_of_the_wrong_type_are_refused(served):
    server, session = served
    learning = session.engine.learning
    msgs = [{"type": "subscribe", "views": ["status", "group:nope", "group:places.nope", 3, "group:places"]},
            {"type": "learning", "on": "false"}, {"type": "drive", "active": "no"}, {"type": "speed", "value": True}]
    answers = asyncio.run(_talk(server.port, [json.dumps(m) for m in msgs] + ["é" * 3000], expect=12))
    errors = [a["message"] for a in answers if a["type"] == "error"]      # the speed's comes from the run
    assert errors[0].startswith("no such view: 'group:nope', 'group:places.nope', 3 (views: status, world")
    assert errors[1:3] == ["'on' must be true or false (got \"false\")", "'active' must be true or false (got \"no\")"]
    assert "message too long (6000 bytes; at most 4096)" in errors                 # 3000 characters
    assert "page: error: 'value': speed must be 'max' or a positive real-time factor (got True)" in errors
    assert session.engine.learning == learning and session.speed == 50.0 and session.drive[0] is False
    assert "group:places" in server.latest                                      # the known views are shown
    kept = set(server.latest) | set(server.sent) | set(session.frames._due)
    assert not {"group:nope", "group:places.nope", "3"} & kept                   # nothing kept for the others
