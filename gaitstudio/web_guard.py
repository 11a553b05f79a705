"""The web app's websocket, guarded: its own origin only, bounded frames and uploads.

A page on any other site, open in the user's browser, could otherwise
connect to ``ws://127.0.0.1:8080`` and drive the app (cross-site websocket
hijacking): browsers do not apply the same-origin policy to websockets, they
only send the page's ``Origin``. :func:`guarded_server` starts viser's server
with a check of that header in the opening handshake: a websocket from
another origin gets ``403 Forbidden`` before any message is read.

- Allowed: the origins of the address served (``http://127.0.0.1:PORT``,
  with ``localhost`` and ``[::1]`` for a loopback address; the bound port,
  also when a taken port moved it), and each ``--allow-origin``. Bound to a
  wildcard address (``0.0.0.0``, ``::``), a page's origin is allowed when it
  is the request's own ``Host`` and that host is an IP address, ``localhost``
  or this machine's name (a DNS name of an attacker's, rebound to this
  machine, is not).
- No ``Origin`` header: allowed. Every browser sends one on a websocket
  handshake, so a client without it is a program on this machine (a script,
  a test), which could reach the files directly anyway.
- ``Origin: null`` (a sandboxed frame, a ``file://`` page): refused.

viser 1.1.1 offers no hook for the handshake: it calls
``websockets.asyncio.server.serve`` inside its server thread. While the
server is created, that name is replaced (under a lock, restored at once) by
a wrapper that adds the check and a smaller frame limit
(:data:`~gaitstudio.limits.MAX_FRAME_BYTES` instead of viser's 50 MB); if
viser ever stops calling it, :func:`guarded_server` refuses to serve.

:func:`bound_uploads` drops an upload declared or sent over
:data:`~gaitstudio.limits.MAX_UPLOAD_BYTES` (viser buffers every part until
the last arrives), and :func:`quiet_websocket_errors` turns the traceback
websockets logs for each malformed frame into one line (and the event
loop's handler does the same for viser's handler of a malformed message).
"""

from __future__ import annotations

import http
import ipaddress
import logging
import socket
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any
from urllib.parse import urlsplit

import viser
import viser.infra._infra as viser_infra
from viser import _messages

from gaitstudio.errors import GaitstudioError
from gaitstudio.limits import MAX_FRAME_BYTES, MAX_UPLOAD_BYTES, MAX_UPLOADS_IN_FLIGHT

_LOG = logging.getLogger("gaitstudio.web")
_PATCH_LOCK = threading.Lock()
_LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")
_WILDCARDS = ("", "0.0.0.0", "::")
MAX_UPLOAD_PARTS = 64
"""An upload declared in more parts than this is dropped (viser's browser
client sends 512 KB parts: a 1 MB file is 2)."""


def parse_origin(text: str) -> tuple[str, int]:
    """(host, port) of an origin ``scheme://host[:port]`` (lower-case host,
    IPv6 without brackets; the scheme's default port when none is written).

    Raises:
        ValueError: not an http(s) origin (a path, user info, ``null``...).
    """
    parts = urlsplit(text.strip())
    if parts.scheme not in ("http", "https") or not parts.hostname:
        raise ValueError(f"an origin such as http://host:8080, got {text!r}")
    if parts.path not in ("", "/") or parts.query or parts.fragment or parts.username:
        raise ValueError(f"an origin (scheme://host[:port], no path), got {text!r}")
    port = parts.port  # ValueError for a port that is no number
    return parts.hostname.lower(), port or (443 if parts.scheme == "https" else 80)


def _is_ip(host: str) -> bool:
    try:
        ipaddress.ip_address(host)
    except ValueError:
        return False
    return True


@dataclass(frozen=True)
class OriginPolicy:
    """Which ``Origin`` headers the websocket accepts (see the module doc).

    Attributes:
        own: the host names of the address served (its port is the one the
            connection came in on: the bound port, also for port 0).
        extra: (host, port) pairs of each ``--allow-origin``.
        wildcard: bound to every interface: a page whose origin is the
            request's own ``Host`` (an IP, or one of ``local_names``) is the
            app's own page.
        local_names: this machine's names (lower case).
    """

    own: frozenset[str]
    extra: frozenset[tuple[str, int]] = frozenset()
    wildcard: bool = False
    local_names: frozenset[str] = frozenset({"localhost"})

    @classmethod
    def serving(cls, host: str, allow_origins: Iterable[str] = ()) -> OriginPolicy:
        """The policy of a server bound to ``host``."""
        bound = host.strip("[]").lower()
        names = {bound, *_LOOPBACK_NAMES} if bound in _LOOPBACK_NAMES else {bound}
        wildcard = bound in _WILDCARDS
        if wildcard:
            names = set(_LOOPBACK_NAMES)
        extra = frozenset(parse_origin(o) for o in allow_origins)
        local = frozenset({"localhost", socket.gethostname().lower()})
        return cls(frozenset(names), extra, wildcard, local)

    def allows(self, origin: str | None, host_header: str | None, port: int) -> bool:
        """Whether a handshake with this ``Origin`` (None: no header) and
        ``Host`` header, that came in on ``port``, may proceed."""
        if origin is None:
            return True  # not a browser: a program on this machine
        try:
            where = parse_origin(origin)
        except ValueError:
            return False  # "null", garbage
        if (where[1] == port and where[0] in self.own) or where in self.extra:
            return True
        if not self.wildcard or host_header is None:
            return False
        try:
            host = parse_origin(f"http://{host_header}")
        except ValueError:
            return False
        same = where == host and where[1] == port
        return same and (_is_ip(host[0]) or host[0] in self.local_names)

    def describe(self, port: int) -> str:
        """The allowed origins, for messages."""
        pairs = sorted({(h, port) for h in self.own} | self.extra)
        text = ", ".join(f"{f'[{h}]' if ':' in h else h}:{p}" for h, p in pairs)
        return text + (" and this machine's own addresses" if self.wildcard else "")


def _origin_check(policy: OriginPolicy, inner: Callable[..., Any] | None) -> Callable[..., Any]:
    """A websockets ``process_request``: 403 for a websocket from a foreign
    origin, else viser's own (which serves the page's files)."""
    refused: set[str] = set()

    def process_request(connection: Any, request: Any) -> Any:
        headers = request.headers
        if "websocket" in ",".join(headers.get_all("Upgrade")).lower():
            origins, hosts = headers.get_all("Origin"), headers.get_all("Host")
            origin = origins[0] if len(origins) == 1 else None
            port = int(connection.local_address[1])
            doubled = len(origins) > 1 or len(hosts) > 1  # ambiguous: refused
            if doubled or not policy.allows(origin, hosts[0] if hosts else None, port):
                shown = str(origin) if not doubled else ", ".join(origins)
                if shown not in refused and len(refused) < 100:  # one line per origin
                    refused.add(shown)
                    _LOG.warning(
                        "refused a websocket from origin %r (allowed: %s; add others with "
                        "gaitstudio serve --allow-origin)",
                        shown,
                        policy.describe(port),
                    )
                return connection.respond(
                    http.HTTPStatus.FORBIDDEN, "gaitstudio: this origin may not connect\n"
                )
        return None if inner is None else inner(connection, request)

    return process_request


def guarded_server(
    host: str, port: int, *, allow_origins: Iterable[str] = (), verbose: bool = False
) -> viser.ViserServer:
    """A started ``viser.ViserServer`` whose websocket takes only the
    origins of :class:`OriginPolicy` and frames up to :data:`MAX_FRAME_BYTES`.

    Raises:
        ValueError: a bad ``allow_origins`` entry.
        GaitstudioError: the check could not be installed (viser changed).
    """
    extra = tuple(allow_origins)
    for origin in extra:
        parse_origin(origin)
    module = viser_infra.websockets.asyncio.server
    original = module.serve
    installed: list[OriginPolicy] = []

    def serve(handler: Any, bind_host: Any, bind_port: Any, **kwargs: Any) -> Any:
        policy = OriginPolicy.serving(str(bind_host), extra)
        installed.append(policy)
        kwargs["process_request"] = _origin_check(policy, kwargs.get("process_request"))
        kwargs["max_size"] = MAX_FRAME_BYTES
        return original(handler, bind_host, bind_port, **kwargs)

    with _PATCH_LOCK:
        setattr(module, "serve", serve)  # noqa: B010 (a module attribute, restored below)
        try:
            server = viser.ViserServer(host=host, port=port, verbose=verbose)
        finally:
            setattr(module, "serve", original)  # noqa: B010
    if not installed:
        server.stop()
        raise GaitstudioError("cannot guard the web app's websocket (viser changed): not serving")
    quiet_websocket_errors()
    loop = server._websock_server._background_event_loop
    if loop is not None:  # viser's message handlers run as tasks of its own loop
        loop.set_exception_handler(_one_line_task_error)
    return server


def _one_line_task_error(_loop: Any, context: dict[str, Any]) -> None:
    """asyncio's handler of errors nobody awaited (viser's handler of a
    forged message, e.g. text for a number): one line, not a traceback."""
    exc = context.get("exception")
    what = str(context.get("message", "error in the websocket's event loop"))
    if isinstance(exc, BaseException):
        detail = str(exc).splitlines()[0][:200] if str(exc) else ""
        what += f" ({type(exc).__name__}{': ' if detail else ''}{detail})"
    _LOG.warning("websocket message refused: %s", what)


class _OneLine(logging.Filter):
    """Puts a logged exception into its record's one line, without the traceback."""

    def filter(self, record: logging.LogRecord) -> bool:
        if record.exc_info and record.exc_info[1] is not None:
            exc = record.exc_info[1]
            detail = str(exc).splitlines()[0][:200] if str(exc) else ""
            record.msg = f"{record.getMessage()} ({type(exc).__name__}{': ' if detail else ''}"
            record.msg += f"{detail})"
            record.args = None
            record.exc_info = None
            record.exc_text = None
        return True


_ONE_LINE = _OneLine()


def quiet_websocket_errors() -> None:
    """One line, not a traceback, for each connection websockets drops
    (a malformed frame, a garbage handshake). Idempotent."""
    logger = logging.getLogger("websockets.server")
    if _ONE_LINE not in logger.filters:
        logger.addFilter(_ONE_LINE)


def bound_uploads(
    server: viser.ViserServer,
    on_refused: Callable[[int, str, str], None] | None = None,
    max_bytes: int = MAX_UPLOAD_BYTES,
) -> None:
    """Drop uploads over ``max_bytes`` (declared or sent), in more than
    :data:`MAX_UPLOAD_PARTS` parts, or beyond :data:`MAX_UPLOADS_IN_FLIGHT`
    unfinished ones per connection; ``on_refused(client_id, file name,
    reason)`` is told of each.

    Runs after viser's own handlers of the same messages, and removes the
    transfer from viser's table of uploads in progress, so its parts are
    ignored from then on; a last acknowledgement ends the browser's
    progress notification (it would spin forever).
    """
    uploads: dict[str, Any] = server.gui._current_file_upload_states  # viser's, by transfer id
    handler = server._websock_server

    def drop(client_id: int, transfer: str, component: str | None, reason: str) -> None:
        state = uploads.pop(transfer, None)
        if state is None:
            return
        name = str(state.get("filename", "upload"))[:80]
        _LOG.warning("refused the upload %r: %s", name, reason)
        total = int(state.get("total_bytes", 0))
        handler.queue_message(_messages.FileTransferPartAck(component, transfer, total, total))
        if on_refused is not None:
            on_refused(client_id, name, reason)

    def started(client_id: int, message: _messages.FileTransferStartUpload) -> None:
        if message.transfer_uuid not in uploads:
            return
        mine = sum(1 for s in tuple(uploads.values()) if s.get("client_id") == client_id)
        if message.size_bytes > max_bytes:
            reason = f"a file of at most {max_bytes} bytes, this one has {message.size_bytes}"
        elif message.part_count > MAX_UPLOAD_PARTS:
            reason = f"at most {MAX_UPLOAD_PARTS} parts, {message.part_count} announced"
        elif mine > MAX_UPLOADS_IN_FLIGHT:
            reason = f"at most {MAX_UPLOADS_IN_FLIGHT} uploads at a time"
        else:
            return
        drop(client_id, message.transfer_uuid, message.source_component_uuid, reason)

    def part(client_id: int, message: _messages.FileTransferPart) -> None:
        state = uploads.get(message.transfer_uuid)
        if state is not None and state.get("transferred_bytes", 0) > max_bytes:
            reason = f"a file of at most {max_bytes} bytes"
            drop(client_id, message.transfer_uuid, message.source_component_uuid, reason)

    handler.register_handler(_messages.FileTransferStartUpload, started)
    handler.register_handler(_messages.FileTransferPart, part)


__all__ = [
    "MAX_UPLOAD_PARTS",
    "OriginPolicy",
    "bound_uploads",
    "guarded_server",
    "parse_origin",
    "quiet_websocket_errors",
]
