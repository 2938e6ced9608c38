"""The live page's web server: aiohttp in a thread of its own, on 127.0.0.1 unless told otherwise.

``GET /`` is the page (``static/``, nothing fetched from elsewhere), ``GET /api/info`` what does
not change (groups, outputs and shapes, the network's drawing, the world), ``/ws`` a websocket:
the page sends JSON messages (:data:`MESSAGES`), the server sends JSON text (status, answers,
errors) and binary frames (:mod:`neurosim.live.frames`), only the latest of each view, as fast as
the page takes them. A bad message gets ``{"type": "error"}`` and changes nothing.

Only the page itself may talk to the server: a request whose ``Origin`` is another site's (any web
page open in the same browser could otherwise drive the session) is refused (:func:`own_origin`).
"""
from __future__ import annotations

import asyncio
import ipaddress
import json
import threading
import time
from pathlib import Path
from urllib.parse import urlsplit

from aiohttp import WSMsgType, web

from neurosim.errors import Loc, NetworkError

STATIC = Path(__file__).parent / "static"
MAX_MESSAGE = 4096                     # bytes; a longer message is answered with an error
MESSAGES = {"subscribe": ("views",), "drive": ("active",), "pause": (), "resume": (), "step": (),
            "speed": ("value",), "learning": ("on",), "params": ("group",), "set": ("group", "key", "value")}
RUN_INPUTS = {"pause", "resume", "step", "speed", "learning", "set"}     # applied by the run, between ticks
BOOLEANS = {"drive": "active", "learning": "on"}                          # message -> its field that is true/false
VIEWS = ("status", "world", "panorama", "activity")                      # and group:<group>[.<output>]


def own_origin(request) -> bool:
    """Whether ``request`` comes from the page this server serves, or from no browser at all.

    A browser always sends ``Origin`` with a websocket handshake (and with a request that changes
    anything), so a request without one is from a tool (``aiohttp``, ``curl``, the tests), which
    could as well run anything on this machine: allowed. With one, it must be this server's own
    address as the browser reached it (``http://`` + ``Host``), and that address an IP address or
    ``localhost``: a DNS name could be re-pointed at 127.0.0.1 by another site (DNS rebinding).
    """
    origin = request.headers.get("Origin")
    if origin is None:
        return True
    name = urlsplit(f"//{request.host}").hostname or ""
    try:
        ipaddress.ip_address(name)
    except ValueError:
        if name != "localhost":
            return False
    return origin == f"http://{request.host}"


@web.middleware
async def _same_origin(request, handler):
    if not own_origin(request):
        return web.Response(status=403, text="forbidden: this server only answers its own page\n")
    return await handler(request)


class Client:
    """One open page: the views it shows, those with a newer frame, and a wake-up for its sender."""

    def __init__(self, ws):
        self.ws = ws
        self.views: set[str] = set()
        self.dirty: set[str] = set()
        self.wake = asyncio.Event()


class LiveServer:
    """Serves a :class:`~neurosim.live.session.Session` to any number of pages.

    Parameters
    ----------
    session : Session
    info : dict
        What ``/api/info`` answers (:func:`neurosim.live.info.static_info`).
    host, port : str, int
        Where to listen (port 0: a free one, see :attr:`port` once started).
    """

    def __init__(self, session, info: dict, host: str = "127.0.0.1", port: int = 8765):
        self.session = session
        self.info = info
        self.host, self.port = host, port
        self.clients: set[Client] = set()
        self.latest: dict[str, bytes | str] = {}
        self.sent: dict[str, int] = {}          # frames sent per view, to all pages
        self.loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._driver: Client | None = None

    # -- the thread ----------------------------------------------------------------------------
    def start(self) -> "LiveServer":
        """Start listening (returns once the socket is bound; raises NetworkError if it cannot)."""
        self._thread = threading.Thread(target=self._serve, name="neurosim-live", daemon=True)
        self._thread.start()
        self._ready.wait(10)
        if self._error is not None:
            raise NetworkError(f"cannot listen on {self.host}:{self.port}: {self._error}", Loc("command line"),
                               key="--port")
        self.session.frames.publish = self.publish
        return self

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}/"

    def _serve(self) -> None:
        loop = self.loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        app = web.Application(middlewares=[_same_origin])
        app.router.add_get("/", self._index)
        app.router.add_get("/api/info", self._info)
        app.router.add_get("/ws", self._ws)
        app.router.add_static("/static/", STATIC)
        self._runner = web.AppRunner(app, handle_signals=False, access_log=None, shutdown_timeout=0.5)
        try:
            loop.run_until_complete(self._runner.setup())
            site = web.TCPSite(self._runner, self.host, self.port)
            loop.run_until_complete(site.start())
            self.port = site._server.sockets[0].getsockname()[1]
        except OSError as exc:
            self._error = exc
            self._ready.set()
            return
        self._ready.set()
        loop.run_forever()
        loop.run_until_complete(self._shutdown())
        loop.close()

    async def _shutdown(self) -> None:
        for c in list(self.clients):
            await c.ws.close()
        await self._runner.cleanup()

    def stop(self) -> None:
        if self.loop is not None and self._thread is not None and self._thread.is_alive():
            self.loop.call_soon_threadsafe(self.loop.stop)
            self._thread.join(5)

    # -- from the run's thread -----------------------------------------------------------------
    def publish(self, view: str, payload) -> None:
        """Keep ``payload`` as the latest frame of ``view`` and wake the pages showing it."""
        self.loop.call_soon_threadsafe(self._put, view, payload)

    def _put(self, view: str, payload) -> None:
        self.latest[view] = payload
        for c in self.clients:
            if view in c.views:
                c.dirty.add(view)
                c.wake.set()

    def _reply(self, client: Client):
        def reply(msg: dict) -> None:
            self.loop.call_soon_threadsafe(asyncio.ensure_future, self._send(client, msg))
        return reply

    async def _send(self, client: Client, msg: dict) -> None:
        try:
            if not client.ws.closed:
                await client.ws.send_str(json.dumps(msg))
        except (ConnectionError, RuntimeError):           # the page went away meanwhile
            pass

    # -- HTTP ------------------------------------------------------------------------------------
    async def _index(self, request):
        return web.FileResponse(STATIC / "index.html")

    async def _info(self, request):
        return web.json_response(self.info)

    async def _ws(self, request):
        ws = web.WebSocketResponse(max_msg_size=1 << 20, heartbeat=None, compress=False)   # frames are not worth the CPU
        await ws.prepare(request)
        client = Client(ws)
        self.clients.add(client)
        sender = asyncio.ensure_future(self._sender(client))
        try:
            async for msg in ws:
                if msg.type == WSMsgType.TEXT:
                    await self._handle(client, msg.data)
                elif msg.type == WSMsgType.BINARY:
                    await self._send(client, {"type": "error", "message": "binary messages are not understood"})
                elif msg.type == WSMsgType.ERROR:
                    break
        finally:
            sender.cancel()
            self.clients.discard(client)
            if self._driver is client:              # a lost page stops driving at once
                self.session.drive = (False, 0.0, time.perf_counter())
                self._driver = None
            self._update_views()
        return ws

    async def _sender(self, client: Client) -> None:
        """Send the latest frame of each view that changed, one at a time, as fast as the page reads."""
        try:
            while not client.ws.closed:
                await client.wake.wait()
                client.wake.clear()
                while client.dirty:
                    view = client.dirty.pop()
                    payload = self.latest.get(view)
                    if isinstance(payload, (bytes, bytearray)):
                        await client.ws.send_bytes(payload)
                    elif payload is not None:
                        await client.ws.send_str(json.dumps(payload))
                    self.sent[view] = self.sent.get(view, 0) + 1
        except (ConnectionError, RuntimeError, asyncio.CancelledError):     # the page went away
            pass

    def _update_views(self) -> None:
        self.session.frames.views = frozenset(v for c in self.clients for v in c.views)

    async def _handle(self, client: Client, text: str) -> None:
        error = self._check(text)
        if isinstance(error, str):
            await self._send(client, {"type": "error", "message": error})
            return
        msg, kind = error, error["type"]
        if kind == "subscribe":
            unknown = [v for v in msg["views"] if not self._known_view(v)]
            if unknown:
                shown = ", ".join(repr(v) for v in unknown[:5]) + (" ..." if len(unknown) > 5 else "")
                await self._send(client, {"type": "error", "for": kind, "message": f"no such view: {shown} (views: "
                                          f"{', '.join(VIEWS)}, group:<group> or group:<group>.<output>)"})
            client.views = {v for v in msg["views"] if v not in unknown}
            self._update_views()
            for v in client.views & set(self.latest):
                client.dirty.add(v)
            client.wake.set()
        elif kind == "drive":
            turn = msg.get("turn", 0.0)
            if not isinstance(turn, (int, float)) or isinstance(turn, bool) or not -1.0 <= turn <= 1.0:
                await self._send(client, {"type": "error", "message": "'turn' must be a number in [-1, 1]"})
                return
            self._driver = client
            self.session.drive = (msg["active"], float(turn), time.perf_counter())
        elif kind == "params":
            await self._send(client, self._params(msg["group"]))
        else:
            self.session.submit(msg, self._reply(client))

    def _known_view(self, view) -> bool:
        """Whether ``view`` is one the run can show (:data:`VIEWS`, a group or one of its outputs)."""
        if not isinstance(view, str):
            return False
        if view in VIEWS:
            return True
        group, _, out = view.removeprefix("group:").partition(".")
        outputs = {g["name"]: g["outputs"] for g in self.info["groups"]}
        return view.startswith("group:") and group in outputs and (not out or out in outputs[group])

    @staticmethod
    def _check(text: str):
        """The message as a dict, or what is wrong with it."""
        size = len(text.encode("utf-8", "surrogatepass"))
        if size > MAX_MESSAGE:
            return f"message too long ({size} bytes; at most {MAX_MESSAGE})"
        try:
            msg = json.loads(text)
        except ValueError:
            return "not JSON"
        except RecursionError:
            return "JSON nested too deep"
        if not isinstance(msg, dict) or not isinstance(msg.get("type"), str) or msg["type"] not in MESSAGES:
            return "expected {\"type\": ...} with a type among " + ", ".join(MESSAGES)
        missing = [k for k in MESSAGES[msg["type"]] if k not in msg]
        if missing:
            return f"message {msg['type']!r} needs " + ", ".join(missing)
        if msg["type"] == "subscribe" and not isinstance(msg["views"], list):
            return "'views' must be a list"
        wrong = [k for k in ("group", "key") if k in msg and not isinstance(msg[k], str)]
        if wrong:
            return f"{wrong[0]!r} must be a string"
        flag = BOOLEANS.get(msg["type"])
        if flag and not isinstance(msg[flag], bool):
            return f"{flag!r} must be true or false (got {json.dumps(msg[flag])})"
        return msg

    def _params(self, group: str) -> dict:
        """A group's parameters: declaration (as ``neurosim groups`` shows it) and current value."""
        from neurosim.live.info import param_rows

        eng = self.session.engine
        if group not in eng.groups:
            return {"type": "error", "message": f"page: error: no group named {group!r}"}
        return {"type": "params", "group": group, "type_name": eng.groups[group].type_name,
                "rows": param_rows(eng.groups[group])}
