"""The web app's websocket guard (web_guard.py): origins, frames, uploads,
checked with a raw websockets client as an attacker's page would connect."""

from __future__ import annotations

import asyncio
import logging
import time
import uuid
from collections.abc import Callable, Iterator
from typing import Any

import msgspec
import pytest
import viser
from viser import _messages
from websockets.asyncio.client import connect
from websockets.exceptions import InvalidStatus

from gaitstudio.limits import MAX_UPLOAD_BYTES
from gaitstudio.web_guard import OriginPolicy, bound_uploads, guarded_server, parse_origin

PROTOCOL = [f"viser-v{viser.__version__}"]


@pytest.fixture
def server() -> Iterator[viser.ViserServer]:
    srv = guarded_server("127.0.0.1", 0, allow_origins=["https://studio.example.org"])
    try:
        yield srv
    finally:
        srv.stop()


def _frame(message: _messages.Message) -> bytes:
    """A client->server websocket frame, as viser's browser client sends it."""
    return msgspec.msgpack.encode(message.as_serializable_dict())


_CAMERA = _messages.ViewerCameraMessage(
    (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 1.0, 0.1, 100.0, 480, 640, (0.0, 0.0, 0.0),
    (0.0, 0.0, 1.0),
)  # fmt: skip


async def _session(
    port: int,
    origin: str | None,
    frames: list[bytes],
    wait_s: float = 0.3,
    during: Callable[[], None] | None = None,
    received: list[dict[str, Any]] | None = None,
    headers: list[tuple[str, str]] | None = None,
) -> None:
    """Connect as viser's browser client does (a camera message first: viser
    counts a client from it), send ``frames``, wait, close; the messages the
    server sent meanwhile go into ``received``."""
    async with connect(
        f"ws://127.0.0.1:{port}",
        origin=origin,  # type: ignore[arg-type]
        subprotocols=PROTOCOL,  # type: ignore[arg-type]
        open_timeout=5,
        additional_headers=headers,
    ) as ws:
        for frame in (_frame(_CAMERA), *frames):
            await ws.send(frame)
        await asyncio.sleep(wait_s)
        if during is not None:  # the connection still open
            during()
        while received is not None:
            try:
                raw = await asyncio.wait_for(ws.recv(), 0.2)
            except TimeoutError:
                break
            received.extend(_decode(raw))  # type: ignore[arg-type]


def test_an_evil_origin_is_refused_at_the_handshake(server: viser.ViserServer) -> None:
    port = server.get_port()
    seen: list[int] = []
    server.on_client_connect(lambda client: seen.append(client.client_id))
    name = server.gui.add_text("Name", initial_value="mine")
    forged = [_frame(_messages.GuiUpdateMessage(name._impl.uuid, {"value": "pwned"}))]
    for evil in ("http://evil.example.com", "null", f"http://127.0.0.1.evil.example.com:{port}"):
        with pytest.raises(InvalidStatus) as info:
            asyncio.run(_session(port, evil, forged))
        assert info.value.response.status_code == 403
    with pytest.raises(InvalidStatus):  # two Origin headers, one of them the app's own
        asyncio.run(
            _session(port, f"http://127.0.0.1:{port}", forged, headers=[("Origin", "http://e.com")])
        )
    time.sleep(0.3)
    assert seen == [] and name.value == "mine"  # nothing read, nothing changed
    for own in (f"http://127.0.0.1:{port}", f"http://localhost:{port}", None):
        asyncio.run(_session(port, own, []))  # the app's own page, a local script
    asyncio.run(_session(port, "https://studio.example.org", []))  # --allow-origin
    time.sleep(0.3)
    assert len(seen) == 4


def test_policy_of_every_interface_takes_only_its_own_host() -> None:
    policy = OriginPolicy.serving("0.0.0.0", ["http://proxy.lan:9000"])

    def allows(origin: str | None, host: str | None) -> bool:
        return policy.allows(origin, host, 8080)

    assert allows("http://192.168.1.5:8080", "192.168.1.5:8080")
    assert allows("http://[::1]:8080", "[::1]:8080") and allows("http://localhost:8080", None)
    assert allows("http://proxy.lan:9000", "proxy.lan:9000")
    assert not allows("http://evil.example.com:8080", "evil.example.com:8080")  # DNS rebinding
    assert not allows("http://192.168.1.6:8080", "192.168.1.5:8080")
    assert not allows("http://192.168.1.5:8081", "192.168.1.5:8081")  # another port's
    assert not allows("null", "192.168.1.5:8080")
    assert allows(None, None)  # no Origin header: not a browser
    loopback = OriginPolicy.serving("127.0.0.1")
    assert not loopback.allows("http://192.168.1.5:8080", "192.168.1.5:8080", 8080)
    assert loopback.allows("http://localhost:8080", "localhost:8080", 8080)
    assert parse_origin("HTTPS://Studio.Example.org") == ("studio.example.org", 443)
    for bad in ("evil.example.com", "http://x:8080/path", "ftp://x", "http://u@x"):
        with pytest.raises(ValueError):
            parse_origin(bad)


def test_a_malformed_frame_is_logged_in_one_line(
    server: viser.ViserServer, caplog: pytest.LogCaptureFixture, capfd: pytest.CaptureFixture[str]
) -> None:
    port = server.get_port()
    number = server.gui.add_number("N", 1.0)
    text_for_a_number = _frame(_messages.GuiUpdateMessage(number._impl.uuid, {"value": "abc"}))
    with caplog.at_level(logging.WARNING):
        for frame in (b"\x00\x01garbage", b"\x81\xa4type\xa3Bad", text_for_a_number):
            asyncio.run(_session(port, None, [frame]))
        time.sleep(0.3)
    failed = [r for r in caplog.records if "connection handler failed" in r.getMessage()]
    assert len(failed) == 2
    assert all(r.exc_info is None and "\n" not in r.getMessage() for r in failed)
    assert "DecodeError" in failed[0].getMessage() and "KeyError" in failed[1].getMessage()
    (refused,) = [r for r in caplog.records if "websocket message refused" in r.getMessage()]
    assert "ValueError: could not convert string to float" in refused.getMessage()
    assert refused.exc_info is None and number.value == 1.0
    assert "Traceback" not in capfd.readouterr().err


def _decode(raw: bytes) -> list[dict[str, Any]]:
    """The messages of one server->client frame (viser's wire format)."""
    import zstandard

    size, compressed = int.from_bytes(raw[:8], "little"), int.from_bytes(raw[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(raw[16 : 16 + compressed], size)
    return list(msgspec.msgpack.decode(inner)["messages"])


def _uploads(srv: viser.ViserServer) -> dict[str, Any]:
    return srv.gui._current_file_upload_states


def test_an_oversized_upload_is_dropped(server: viser.ViserServer) -> None:

    refused: list[tuple[str, str]] = []
    bound_uploads(server, lambda _client, name, reason: refused.append((name, reason)))
    button = server.gui.add_upload_button("Import YAML")
    got: list[bytes] = []
    button.on_upload(lambda event: got.append(event.target.value.content))
    port = server.get_port()
    part = b"x" * (512 * 1024)

    def start(name: str, size: int, parts: int) -> tuple[str, bytes]:
        transfer = str(uuid.uuid4())
        message = _messages.FileTransferStartUpload(
            button._impl.uuid, transfer, name, "text/yaml", parts, size
        )
        return transfer, _frame(message)

    def parts(transfer: str, count: int) -> list[bytes]:
        return [
            _frame(_messages.FileTransferPart(button._impl.uuid, transfer, i, part))
            for i in range(count)
        ]

    buffered: list[int] = []

    def measure() -> None:  # bytes of parts viser holds for unfinished uploads
        states = tuple(_uploads(server).values())
        buffered.append(sum(len(p) for st in states for p in tuple(st["parts"].values())))

    huge, huge_start = start("huge.yaml", 100_000_000, 200)  # declared 100 MB
    liar, liar_start = start("liar.yaml", 1000, 40)  # declares 1 kB, sends 20 MB
    small, small_start = start("ok.yaml", 5, 1)
    ok_part = _frame(_messages.FileTransferPart(button._impl.uuid, small, 0, b"hello"))
    received: list[dict[str, Any]] = []
    asyncio.run(_session(port, None, [huge_start, *parts(huge, 20)], 0.5, measure, received))
    asyncio.run(_session(port, None, [liar_start, *parts(liar, 40)], 0.5, measure))
    asyncio.run(_session(port, None, [small_start, ok_part], wait_s=0.5))
    assert [name for name, _ in refused] == ["huge.yaml", "liar.yaml"]
    assert f"at most {MAX_UPLOAD_BYTES} bytes" in refused[0][1]
    assert got == [b"hello"] and _uploads(server) == {}
    assert max(buffered) == 0  # 30 MB of parts went by while connected; none was kept
    acks = [m for m in received if m["type"] == "FileTransferPartAck"]
    assert acks[-1]["transfer_uuid"] == huge  # the browser's progress notification ends
    assert acks[-1]["transferred_bytes"] == acks[-1]["total_bytes"] == 100_000_000
