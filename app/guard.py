"""An ASGI gate in front of Gradio's routes: deny by default, and bind each browser session to one user.

Gradio protects its data routes with a login check, but it also serves routes this app never uses (uploads,
direct API calls, deep links, proxies, run history, ...), and its queue trusts a client-chosen session id:
whoever knows another browser's session id could read that session's results from ``/queue/data``. This gate

* lets anonymous visitors reach only what the login page needs,
* lets logged-in users reach only the routes the app's own page uses (everything else is 404),
* binds every session id to the user who first used it, and refuses it to anyone else (403),
* caps request bodies (the form is small), so a client cannot make the server buffer without limit.
"""

from __future__ import annotations

import json
import re
import threading
from collections import OrderedDict
from collections.abc import Awaitable, Callable, MutableMapping
from typing import Any
from urllib.parse import parse_qs, unquote

from starlette.requests import Request

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]

MAX_BODY_BYTES = 1_000_000

_ANONYMOUS = re.compile(
    r"^/(?:|login/?|logout/?|favicon\.ico|theme\.css|robots\.txt|manifest\.json"
    r"|(?:assets|static|svelte)/.*|gradio_api/(?:startup-events|theme\.css|login_check/?))$"
)
"""The login page: its HTML shell, built assets, theme, the login form's target and logout."""

_SIGNED_IN = re.compile(
    r"^/(?:config/?|gradio_api/(?:config/?|info/?|queue/join|queue/data|heartbeat/[^/]+|cancel|file=.+))$"
)
"""What the app's own page uses once signed in; ``info`` stays for ``gradio_client`` (it lists no endpoint)."""

_REMOTE_FILE = re.compile(r"^/gradio_api/file=(?:https?:|//)", re.IGNORECASE)


class SessionOwners:
    """Which user a Gradio session id belongs to (bounded: the oldest bindings are forgotten first)."""

    def __init__(self, capacity: int = 20_000) -> None:
        self.capacity = capacity
        self._owners: OrderedDict[str, str] = OrderedDict()
        self._lock = threading.Lock()

    def claim(self, session_hash: str, user: str) -> bool:
        """Bind ``session_hash`` to ``user`` unless another user holds it; True when ``user`` may use it."""
        with self._lock:
            owner = self._owners.get(session_hash)
            if owner is None:
                self._owners[session_hash] = user
                if len(self._owners) > self.capacity:
                    self._owners.popitem(last=False)
                return True
            self._owners.move_to_end(session_hash)
            return owner == user


class RequestGuard:
    """ASGI middleware; ``scope["app"]`` is Gradio's app, which knows the logged-in user of a request."""

    def __init__(self, app: ASGIApp, owners: SessionOwners | None = None) -> None:
        self.app = app
        self.owners = owners if owners is not None else SessionOwners()

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "lifespan":
            await self.app(scope, receive, send)
            return
        if scope["type"] != "http":
            await send({"type": "websocket.close", "code": 1008})
            return
        path = _route_path(scope)
        if _ANONYMOUS.match(path):
            await self.app(scope, receive, send)
            return
        user = await scope["app"].get_current_user(Request(scope))
        if not user:
            await _reply(send, 401, "not signed in")
            return
        if not _SIGNED_IN.match(path) or _REMOTE_FILE.match(path):
            await _reply(send, 404, "not found")
            return
        body, receive = await _buffered(receive)
        if body is None:
            await _reply(send, 413, "request too large")
            return
        session = _session_hash(scope, path, body)
        if session is not None and not self.owners.claim(session, user):
            await _reply(send, 403, "this session belongs to another user")
            return
        await self.app(scope, receive, send)


def _route_path(scope: Scope) -> str:
    """The path below the app's mount point, percent-decoded (``/gradio_api/file=...`` paths contain ``%``)."""
    path = unquote(scope.get("path", "") or "/")
    root = scope.get("root_path", "") or ""
    if root and path.startswith(root):
        path = path[len(root) :] or "/"
    return path


def _session_hash(scope: Scope, path: str, body: bytes) -> str | None:
    """The Gradio session id a request acts on (query string, path or JSON body), if any."""
    if path.startswith("/gradio_api/heartbeat/"):
        return path.rsplit("/", 1)[-1]
    query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
    if "session_hash" in query:
        return query["session_hash"][0]
    if body:
        try:
            data = json.loads(body)
        except ValueError:
            return None
        value = data.get("session_hash") if isinstance(data, dict) else None
        return str(value) if value is not None else None
    return None


async def _buffered(receive: Receive) -> tuple[bytes | None, Receive]:
    """Read the whole request body (up to ``MAX_BODY_BYTES``) and hand the app a receive that replays it."""
    chunks: list[bytes] = []
    size = 0
    more = True
    while more:
        message = await receive()
        if message["type"] != "http.request":
            return b"".join(chunks), _replay([message])
        chunk = message.get("body", b"")
        size += len(chunk)
        if size > MAX_BODY_BYTES:
            return None, receive
        chunks.append(chunk)
        more = message.get("more_body", False)
    body = b"".join(chunks)
    return body, _replay([{"type": "http.request", "body": body, "more_body": False}], after=receive)


def _replay(messages: list[Message], after: Receive | None = None) -> Receive:
    pending = list(messages)

    async def receive() -> Message:
        if pending:
            return pending.pop(0)
        if after is not None:
            return await after()
        return {"type": "http.disconnect"}

    return receive


async def _reply(send: Send, status: int, text: str) -> None:
    body = json.dumps({"detail": text}).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})
