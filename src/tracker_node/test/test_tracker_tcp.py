"""The seed's TCP server, over real loopback sockets."""

import math
import socket
import threading
import time

import pytest

from tracker_node.observation import Observation
from tracker_node.tcp_server import (
    ObservationServer,
    format_observation,
    parse_observation,
    request_observation,
)

TIMEOUT_S = 2.0


@pytest.fixture
def server():
    srv = ObservationServer()
    yield srv
    srv.close()


def _connect(srv: ObservationServer) -> socket.socket:
    sock = socket.create_connection(srv.address, timeout=TIMEOUT_S)
    return sock


def _read_line(sock: socket.socket) -> str:
    buf = bytearray()
    while not buf.endswith(b"\n"):
        chunk = sock.recv(1)
        if not chunk:
            raise ConnectionError(f"closed after {bytes(buf)!r}")
        buf += chunk
    return buf.decode("ascii")


def test_binds_to_loopback_on_an_ephemeral_port_by_default(server) -> None:
    host, port = server.address
    assert host == "127.0.0.1"
    assert port > 0


def test_get_round_trip(server) -> None:
    assert request_observation(*server.address, timeout_s=TIMEOUT_S) is None
    obs = Observation(12.4, 0.412, -0.0355, True, "camera")
    server.update(obs)
    with _connect(server) as sock:
        sock.sendall(b"GET\n")
        line = _read_line(sock)
        assert line == "0.412000 -0.035500 1 12.400000 camera\n"
        sock.sendall(b"get\r\n")  # case and CRLF tolerated
        assert _read_line(sock) == line
    assert parse_observation(line) == obs
    assert request_observation(*server.address, timeout_s=TIMEOUT_S) == obs


def test_invisible_observation_line(server) -> None:
    server.update(Observation.void(3.0, "head"))
    got = request_observation(*server.address, timeout_s=TIMEOUT_S)
    assert got is not None and not got.visible and math.isnan(got.x_m) and got.source == "head"
    assert format_observation(got) == "nan nan 0 3.000000 head\n"


def test_stream_sends_each_new_observation_once(server) -> None:
    server.update(Observation(0.0, 0.0, 0.0, True, "head"))
    with _connect(server) as sock:
        sock.sendall(b"STREAM\n")
        assert parse_observation(_read_line(sock)).stamp_s == 0.0
        for k in range(1, 6):
            # Wait for each line before the next update: no coalescing.
            server.update(Observation(k / 15.0, 0.01 * k, 0.0, True, "head"))
            got = parse_observation(_read_line(sock))
            assert got.stamp_s == pytest.approx(k / 15.0, abs=1e-6)
            assert got.x_m == pytest.approx(0.01 * k, abs=1e-6)
        sock.sendall(b"QUIT\n")
        assert sock.recv(100) == b""


def test_stream_before_any_observation_waits_for_the_first(server) -> None:
    with _connect(server) as sock:
        sock.sendall(b"STREAM\n")
        server.update(Observation(1.0, 0.5, 0.5, True, "camera"))
        assert _read_line(sock) == "0.500000 0.500000 1 1.000000 camera\n"


def test_unknown_command_and_long_line(server) -> None:
    with _connect(server) as sock:
        sock.sendall(b"HELLO\n")
        assert _read_line(sock) == "ERR unknown command\n"
        sock.sendall(b"G" * 1000)
        assert _read_line(sock) == "ERR line too long\n"
        assert sock.recv(100) == b""


def test_client_limit() -> None:
    with ObservationServer(max_clients=1) as srv:
        first = _connect(srv)
        first.sendall(b"GET\n")
        assert _read_line(first) == "NONE\n"  # the first client is served
        with _connect(srv) as second:  # an active client holds the only place: refused, with the reason
            assert _read_to_eof(second) == b"ERR server full\n"
        first.close()


def _read_to_eof(sock: socket.socket) -> bytes:
    data = bytearray()
    while chunk := sock.recv(100):
        data += chunk
    return bytes(data)


def test_idle_clients_are_dropped_so_they_cannot_lock_others_out() -> None:
    """16 idle connections used to hold every place of the server forever."""
    with ObservationServer(max_clients=16, idle_timeout_s=0.3) as srv:
        srv.update(Observation(1.0, 0.5, 0.25, True, "head"))
        idle = [_connect(srv) for _ in range(16)]
        try:
            time.sleep(0.05)
            # every place taken by clients that are not idle for long yet: a newcomer is refused, with the reason
            with _connect(srv) as refused:
                assert _read_to_eof(refused) == b"ERR server full\n"
            for sock in idle:  # after the timeout each idle client is told why, and closed
                assert _read_to_eof(sock) == b"ERR idle timeout\n"
            assert request_observation(*srv.address, timeout_s=TIMEOUT_S) == srv.latest
        finally:
            for sock in idle:
                sock.close()


def test_a_streaming_client_is_not_idle() -> None:
    with ObservationServer(idle_timeout_s=0.2) as srv:
        with _connect(srv) as client:
            client.sendall(b"STREAM\n")
            time.sleep(0.6)
            srv.update(Observation(2.0, 0.1, 0.2, True, "head"))
            assert _read_line(client).endswith(" 1 2.000000 head\n")


def test_idle_timeout_is_validated() -> None:
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="idle_timeout_s"):
            ObservationServer(idle_timeout_s=bad)


def test_concurrent_updates_are_safe(server) -> None:
    def writer(offset: int) -> None:
        for k in range(500):
            server.update(Observation(float(k), float(offset), 0.0, True, "head"))

    threads = [threading.Thread(target=writer, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for _ in range(20):
        assert request_observation(*server.address, timeout_s=TIMEOUT_S) is not None
    for t in threads:
        t.join()
    assert request_observation(*server.address, timeout_s=TIMEOUT_S) == server.latest


def test_close_joins_and_releases_the_port() -> None:
    srv = ObservationServer()
    address = srv.address
    srv.update(Observation(0.0, 0.0, 0.0, True, "head"))
    with _connect(srv) as sock:
        sock.sendall(b"STREAM\n")
        _read_line(sock)  # the server has taken the command: a clean close follows
        srv.close()
        assert sock.recv(100) == b""
    assert not any(t.name == "tracker-tcp-server" and t.is_alive() for t in threading.enumerate())
    with pytest.raises(ConnectionRefusedError):
        socket.create_connection(address, timeout=TIMEOUT_S)
    srv.close()  # idempotent
    srv.update(Observation(0.0, 0.0, 0.0, True, "head"))  # harmless after close


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="port"):
        ObservationServer(port=70000)
    with pytest.raises(ValueError, match="max_clients"):
        ObservationServer(max_clients=0)
    with ObservationServer() as srv:
        with pytest.raises(TypeError):
            srv.update((0.0, 0.0, True))  # type: ignore[arg-type]
        with pytest.raises(OSError):
            ObservationServer(port=srv.address[1])


@pytest.mark.parametrize("line", ["", "1 2 3", "0.1 0.2 yes 1.0 camera", "ERR unknown command"])
def test_parse_rejects_non_observations(line: str) -> None:
    with pytest.raises(ValueError):
        parse_observation(line)
