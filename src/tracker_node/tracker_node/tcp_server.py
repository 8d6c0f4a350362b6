"""The seed's TCP/IP server: the robot's coordinates and visibility, live.

Line protocol (ASCII, one command or reply per line, ``\\n``-terminated; the
server ignores surrounding whitespace, so ``\\r\\n`` works; commands are
case-insensitive)::

    client: GET\\n     server: <x_m> <y_m> <visible> <stamp_s> <source>\\n
                               or NONE\\n before the first observation
    client: STREAM\\n  server: the latest observation line now (if any), then
                               one line per new observation until the client
                               disconnects or sends QUIT
    client: QUIT\\n    server closes the connection
    anything else     server: ERR unknown command\\n

Fields: ``x_m``, ``y_m`` in m with 6 decimals (``nan`` when not visible),
``visible`` is ``1`` or ``0``, ``stamp_s`` the sim time in s with 6 decimals,
``source`` is ``camera`` or ``head``. Example: ``0.412000 -0.035500 1 12.400000 camera``.

A STREAM client is sent the newest observation each time the server thread
wakes; if several updates arrive between two wake-ups only the newest is sent
(the stamps show it). A client that lets more than 64 KiB of replies pile up
is disconnected, so a stalled reader cannot grow the server's memory; so is
one that sends a line longer than 256 bytes. At most ``max_clients`` clients
are served at once; a client that is not streaming and has sent nothing for
``idle_timeout_s`` (10 s by default) is sent ``ERR idle timeout`` and closed,
so idle connections cannot lock the others out; one that connects while all
places are taken by active clients is sent ``ERR server full`` and closed.

The server binds to 127.0.0.1 by default: the tracker's data is for the lab's
own PC, not the network.
"""

from __future__ import annotations

import math
import selectors
import socket
import threading
import time
from dataclasses import dataclass, field

from tracker_node.observation import Observation

DEFAULT_HOST = "127.0.0.1"
MAX_LINE_BYTES = 256
MAX_PENDING_BYTES = 64 * 1024
IDLE_TIMEOUT_S = 10.0
"""Default: a connected client that neither streams nor sends a command for this long is dropped [s]."""


def format_observation(obs: Observation) -> str:
    """The protocol line for ``obs``, with its trailing newline."""
    return f"{obs.x_m:.6f} {obs.y_m:.6f} {int(obs.visible)} {obs.stamp_s:.6f} {obs.source}\n"


def parse_observation(line: str) -> Observation | None:
    """Inverse of :func:`format_observation`; None for the ``NONE`` reply.

    Raises:
        ValueError: the line is neither an observation nor ``NONE``.
    """
    text = line.strip()
    if text == "NONE":
        return None
    parts = text.split()
    if len(parts) != 5 or parts[2] not in ("0", "1"):
        raise ValueError(f"not an observation line: {line!r}")
    visible = parts[2] == "1"
    x_m = float(parts[0]) if visible else math.nan
    y_m = float(parts[1]) if visible else math.nan
    return Observation(float(parts[3]), x_m, y_m, visible, parts[4])


def request_observation(host: str, port: int, timeout_s: float = 1.0) -> Observation | None:
    """Blocking one-shot client: connect, send ``GET``, parse the reply.

    Returns None when the server has no observation yet. Raises OSError
    (including ``TimeoutError`` after ``timeout_s`` s) on connection problems.
    """
    with socket.create_connection((host, port), timeout=timeout_s) as sock:
        sock.sendall(b"GET\n")
        reply = bytearray()
        while not reply.endswith(b"\n"):
            chunk = sock.recv(4096)
            if not chunk:
                raise ConnectionError("server closed the connection before replying")
            reply += chunk
    return parse_observation(reply.decode("ascii"))


@dataclass
class _Client:
    sock: socket.socket
    inbuf: bytearray = field(default_factory=bytearray)
    outbuf: bytearray = field(default_factory=bytearray)
    streaming: bool = False
    close_after_flush: bool = False
    sent_seq: int = 0
    last_active: float = field(default_factory=time.monotonic)  # monotonic s of the last bytes received


class ObservationServer:
    """Threaded TCP server of the latest tracker observation (protocol above).

    One background thread multiplexes all clients with ``selectors``; the
    caller's :meth:`update` only swaps the latest observation under a lock and
    pokes the thread through a socket pair, so it never blocks on the network.
    The socket is bound and listening when the constructor returns.
    """

    def __init__(self, host: str = DEFAULT_HOST, port: int = 0, max_clients: int = 16,
                 idle_timeout_s: float = IDLE_TIMEOUT_S) -> None:
        """Bind IPv4 ``host``:``port`` (0 = an ephemeral port) and start serving.

        ``idle_timeout_s`` (s, finite, > 0): drop a client that neither streams nor sends for this long.

        Raises:
            ValueError: bad port, max_clients or idle_timeout_s.
            OSError: the address cannot be bound.
        """
        if not 0 <= port <= 65535:
            raise ValueError(f"port must be in 0..65535, got {port}")
        if max_clients < 1:
            raise ValueError(f"max_clients must be >= 1, got {max_clients}")
        if not (math.isfinite(idle_timeout_s) and idle_timeout_s > 0):
            raise ValueError(f"idle_timeout_s must be finite and > 0 s, got {idle_timeout_s!r}")
        self._max_clients = max_clients
        self._idle_timeout_s = float(idle_timeout_s)
        self._lock = threading.Lock()
        self._latest: Observation | None = None
        self._seq = 0
        self._closed = False

        self._listener = socket.create_server((host, port))
        self._listener.setblocking(False)
        self._address: tuple[str, int] = self._listener.getsockname()[:2]
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._wake_w.setblocking(False)
        self._selector = selectors.DefaultSelector()
        # Client keys carry their _Client as data; these two carry None.
        self._selector.register(self._listener, selectors.EVENT_READ)
        self._selector.register(self._wake_r, selectors.EVENT_READ)
        self._clients: dict[socket.socket, _Client] = {}
        self._thread = threading.Thread(target=self._run, name="tracker-tcp-server", daemon=True)
        self._thread.start()

    @property
    def address(self) -> tuple[str, int]:
        """The bound (host, port)."""
        return self._address

    @property
    def latest(self) -> Observation | None:
        """The observation GET would return now."""
        return self._snapshot()[1]

    def _snapshot(self) -> tuple[int, Observation | None]:
        with self._lock:
            return self._seq, self._latest

    def update(self, observation: Observation) -> None:
        """Publish a new observation to GET and STREAM clients; thread-safe, non-blocking."""
        if not isinstance(observation, Observation):
            raise TypeError(f"expected an Observation, got {type(observation).__name__}")
        with self._lock:
            self._latest = observation
            self._seq += 1
            closed = self._closed
        if not closed:
            self._wake()

    def close(self) -> None:
        """Stop the server thread, join it and close every socket; idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        self._wake()
        self._thread.join()
        self._wake_w.close()

    def __enter__(self) -> ObservationServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _wake(self) -> None:
        try:
            self._wake_w.send(b"\0")
        except OSError:
            # Either the pair's buffer is full of wake-ups already (the thread
            # will run anyway) or close() won a race with update(): both fine.
            pass

    def _run(self) -> None:
        try:
            sweep_s = min(1.0, max(0.02, self._idle_timeout_s / 4))
            while True:
                for key, events in self._selector.select(timeout=sweep_s):
                    client: _Client | None = key.data
                    if client is not None:
                        if events & selectors.EVENT_READ:
                            self._read(client)
                        if events & selectors.EVENT_WRITE and client.sock in self._clients:
                            self._flush(client)
                    elif key.fileobj is self._wake_r:
                        self._drain_wake()
                    else:
                        self._accept()
                with self._lock:
                    if self._closed:
                        return
                self._drop_idle()
                self._broadcast()
        finally:
            for client in list(self._clients.values()):
                self._drop(client)
            self._selector.close()
            self._listener.close()
            self._wake_r.close()

    def _broadcast(self) -> None:
        seq, latest = self._snapshot()
        if latest is None:
            return
        line = format_observation(latest).encode("ascii")
        # Per-client sequence numbers: a client that just got this observation
        # as the answer to STREAM must not get it twice.
        for client in [c for c in self._clients.values() if c.streaming and c.sent_seq != seq]:
            client.sent_seq = seq
            self._send(client, line)

    def _drop_idle(self) -> None:
        limit = time.monotonic() - self._idle_timeout_s
        for client in [c for c in self._clients.values()
                       if not c.streaming and not c.close_after_flush and c.last_active < limit]:
            client.close_after_flush = True
            self._send(client, b"ERR idle timeout\n")

    def _drain_wake(self) -> None:
        try:
            while self._wake_r.recv(4096):
                pass
        except BlockingIOError:
            pass

    def _accept(self) -> None:
        while True:
            try:
                sock, _ = self._listener.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                # e.g. the peer reset before accept or fds ran out: keep serving.
                return
            if len(self._clients) >= self._max_clients:
                self._drop_idle()
            if len(self._clients) >= self._max_clients:
                try:
                    sock.send(b"ERR server full\n")
                except OSError:
                    pass
                sock.close()
                continue
            sock.setblocking(False)
            client = _Client(sock)
            self._clients[sock] = client
            self._selector.register(sock, selectors.EVENT_READ, data=client)

    def _read(self, client: _Client) -> None:
        try:
            data = client.sock.recv(4096)
        except (BlockingIOError, InterruptedError):
            return
        except OSError:
            self._drop(client)
            return
        if not data:
            self._drop(client)
            return
        client.last_active = time.monotonic()
        client.inbuf += data
        while b"\n" in client.inbuf and client.sock in self._clients:
            raw, _, rest = client.inbuf.partition(b"\n")
            client.inbuf = bytearray(rest)
            self._handle(client, raw.decode("ascii", errors="replace").strip().upper())
        if len(client.inbuf) > MAX_LINE_BYTES and client.sock in self._clients:
            client.inbuf.clear()
            client.streaming = False
            client.close_after_flush = True
            self._send(client, b"ERR line too long\n")

    def _handle(self, client: _Client, command: str) -> None:
        if client.close_after_flush or not command:
            return
        if command == "QUIT":
            client.streaming = False
            client.close_after_flush = True
            self._flush(client)
            return
        if command in ("GET", "STREAM"):
            seq, latest = self._snapshot()
            if command == "STREAM":
                client.streaming = True
            if latest is not None:
                client.sent_seq = seq
                self._send(client, format_observation(latest).encode("ascii"))
            elif command == "GET":
                self._send(client, b"NONE\n")
            return
        self._send(client, b"ERR unknown command\n")

    def _send(self, client: _Client, payload: bytes) -> None:
        client.outbuf += payload
        if len(client.outbuf) > MAX_PENDING_BYTES:
            self._drop(client)
            return
        self._flush(client)

    def _flush(self, client: _Client) -> None:
        try:
            while client.outbuf:
                n = client.sock.send(client.outbuf)
                del client.outbuf[:n]
        except (BlockingIOError, InterruptedError):
            pass
        except OSError:
            self._drop(client)
            return
        if not client.outbuf and client.close_after_flush:
            self._drop(client)
            return
        events = selectors.EVENT_READ | (selectors.EVENT_WRITE if client.outbuf else 0)
        self._selector.modify(client.sock, events, data=client)

    def _drop(self, client: _Client) -> None:
        if self._clients.pop(client.sock, None) is None:
            return
        self._selector.unregister(client.sock)
        client.sock.close()
