"""A small rosbridge v2 client: JSON over a websocket, reconnecting with back-off.

Why not roslibpy: on CPython it runs on Twisted's reactor, which cannot be restarted within a
process once stopped (roslibpy issues #56, #94, #121) and whose reconnection after a restart of
the bridge has been reported to hang (#44, #119). neurosim connects and disconnects several
times in one process (tests, experiments), so this client is a thread on the ``websockets``
library's synchronous API instead (docs/ros2.md).

Protocol (rosbridge v2): the client sends ``{"op": "advertise", "topic", "type"}``,
``{"op": "publish", "topic", "msg"}``, ``{"op": "subscribe", "topic", "type", "throttle_rate",
"queue_length"}`` and ``{"op": "unsubscribe", "topic"}``; the server sends ``publish`` for the
topics subscribed to and ``status`` messages about errors. After a reconnection every
advertisement and subscription is sent again.
"""
from __future__ import annotations

import json
import logging
import threading
import time
from collections import Counter
from typing import Callable

MAX_MESSAGE = 32 * 2 ** 20           # bytes: an uncompressed colour camera frame in base64 fits
STABLE = 5.0                         # s: a connection that lasts less counts as a failed attempt
CLOSE_TIMEOUT = 1.0                  # s: for a bridge that never answers the closing handshake
PING = 20.0                          # s: keepalive pings; a bridge silent for 2 x PING is lost (websockets' default)
#: websockets' own log, unheard: it prints a traceback when a bridge stops answering pings (the
#: lost connection is reported by the client)
QUIET = logging.getLogger("neurosim.rosbridge")
QUIET.addHandler(logging.NullHandler())
QUIET.propagate = False


class BridgeClient:
    """A connection to a rosbridge server, kept up by a thread.

    Parameters
    ----------
    url : str
        ``ws://host:port``.
    retries : int
        Reconnection attempts in a row before giving up (then :attr:`failed` is set); a connection
        lost within ``STABLE`` s of opening does not end the row.
    backoff, backoff_max : float
        First wait between attempts (s), doubled after each failed one up to ``backoff_max``.
    report : callable(str), optional
        Where problems are told (each kind the first few times).
    """

    def __init__(self, url: str, retries: int = 5, backoff: float = 0.5, backoff_max: float = 4.0,
                 open_timeout: float = 3.0, report: Callable[[str], None] | None = None):
        self.url, self.retries, self.backoff, self.backoff_max = url, retries, backoff, backoff_max
        self.open_timeout = open_timeout
        self.report = report or (lambda text: None)
        self.subscriptions: dict[str, tuple[str, Callable[[dict], None]]] = {}
        self.advertised: dict[str, str] = {}
        self.problems: Counter = Counter()
        self.connected = threading.Event()
        self.failed: str | None = None       # why the client gave up
        self.connections = 0                 # successful connections so far
        self.last_error = ""
        self._ws = None
        self._send_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # -- the connection ---------------------------------------------------------------------------
    def start(self) -> None:
        if self._thread is None or not self._thread.is_alive():
            self.failed = None
            self._stop.clear()
            self._thread = threading.Thread(target=self._run, name=f"rosbridge {self.url}", daemon=True)
            self._thread.start()

    def wait_connected(self, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end and self.failed is None:
            if self.connected.wait(0.05):
                return True
        return self.connected.is_set()

    def close(self) -> None:
        self._stop.set()
        ws = self._ws
        if ws is not None:
            try:
                ws.close()
            except Exception:  # noqa: BLE001 - closing a broken socket
                pass
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=5)

    def _run(self) -> None:
        from websockets.sync.client import connect

        attempts = 0
        while not self._stop.is_set():
            session = False
            try:
                with connect(self.url, open_timeout=self.open_timeout, max_size=MAX_MESSAGE,
                             close_timeout=CLOSE_TIMEOUT, ping_interval=PING, ping_timeout=PING,
                             compression=None, proxy=None, logger=QUIET) as ws:
                    session, opened = True, time.monotonic()
                    self._ws = ws
                    self.connections += 1
                    self._resend_all()
                    self.connected.set()
                    self._receive(ws)
            except Exception as exc:  # noqa: BLE001 - refused, unreachable, handshake failed
                if not session:
                    self.last_error = f"{type(exc).__name__}: {exc}"
            self.connected.clear()
            self._ws = None
            if self._stop.is_set():
                break
            if session:
                self.report(f"lost the connection to {self.url} ({self.last_error}); reconnecting")
                lived = time.monotonic() - opened
                if lived >= STABLE:
                    attempts = 0
                else:                            # a bridge that drops every connection: no endless storm
                    self.last_error = f"{self.last_error or 'closed'}, {lived:.1f} s after connecting"
            attempts += 1
            if attempts > self.retries:
                self.failed = (f"no connection to {self.url} after {self.retries} reconnection attempts "
                               f"(last error: {self.last_error})")
                break
            self._stop.wait(min(self.backoff_max, self.backoff * 2 ** (attempts - 1)))

    def _receive(self, ws) -> None:
        while not self._stop.is_set():
            try:
                text = ws.recv()
            except Exception as exc:  # noqa: BLE001 - closed, reset, protocol error
                self.last_error = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
                return
            self._handle(text)

    def _problem(self, kind: str, detail: str) -> None:
        self.problems[kind] += 1
        if self.problems[kind] <= 3:
            more = " (further ones are counted, not shown)" if self.problems[kind] == 3 else ""
            detail = detail if len(detail) <= 300 else detail[:300] + "..."      # a 30 MB field in a message
            self.report(f"{kind}: {detail}{more}")

    def _handle(self, text) -> None:
        try:
            msg = json.loads(text)
        except (ValueError, TypeError, RecursionError) as exc:       # RecursionError: nested too deep
            self._problem("garbage from the bridge", f"not JSON ({exc}): {str(text)[:60]!r}")
            return
        if not isinstance(msg, dict) or not isinstance(msg.get("op"), str):
            self._problem("garbage from the bridge", f"not a rosbridge message: {str(text)[:60]!r}")
            return
        op = msg["op"]
        if op == "publish":
            topic = msg.get("topic")
            sub = self.subscriptions.get(topic) if isinstance(topic, str) else None
            if sub is None:
                return                                    # a topic unsubscribed from, or never asked for
            try:
                sub[1](msg.get("msg"))
            except (ValueError, KeyError, TypeError) as exc:
                self._problem(f"bad message on {topic}", str(exc))
            except Exception as exc:  # noqa: BLE001 - one bad message never costs the connection
                self._problem(f"bad message on {topic}", f"{type(exc).__name__}: {exc}")
        elif op == "status":
            if msg.get("level") in ("error", "warning"):
                self._problem(f"bridge {msg.get('level')}", str(msg.get("msg"))[:200])
        elif op not in ("set_level", "service_response"):
            self._problem("unknown rosbridge op", repr(op))

    # -- topics -----------------------------------------------------------------------------------
    def send(self, obj: dict) -> bool:
        """Send one rosbridge message; False when not connected or the send failed."""
        ws = self._ws
        if ws is None or not self.connected.is_set():
            return False
        text = json.dumps(obj)
        try:
            with self._send_lock:
                ws.send(text)
            return True
        except Exception as exc:  # noqa: BLE001 - the receiving thread sees the closed socket too
            self.last_error = f"{type(exc).__name__}: {exc}"
            return False

    def _resend_all(self) -> None:
        for topic, kind in self.advertised.items():
            self.send_raw({"op": "advertise", "topic": topic, "type": kind})
        for topic, (kind, _) in self.subscriptions.items():
            self.send_raw({"op": "subscribe", "topic": topic, "type": kind, "queue_length": 1})

    def send_raw(self, obj: dict) -> None:
        ws = self._ws
        if ws is not None:
            try:
                with self._send_lock:
                    ws.send(json.dumps(obj))
            except Exception as exc:  # noqa: BLE001
                self.last_error = f"{type(exc).__name__}: {exc}"

    def subscribe(self, topic: str, kind: str, callback: Callable[[dict], None]) -> None:
        self.subscriptions[topic] = (kind, callback)
        self.send({"op": "subscribe", "topic": topic, "type": kind, "queue_length": 1})

    def unsubscribe(self, topic: str) -> None:
        if self.subscriptions.pop(topic, None) is not None:
            self.send({"op": "unsubscribe", "topic": topic})

    def advertise(self, topic: str, kind: str) -> None:
        self.advertised[topic] = kind
        self.send({"op": "advertise", "topic": topic, "type": kind})

    def publish(self, topic: str, msg: dict) -> bool:
        return self.send({"op": "publish", "topic": topic, "msg": msg})
