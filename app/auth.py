"""Login for the app: passwords checked by the library, a pause after repeated failures, roles on every call.

Gradio keeps the session (a cookie minted by its ``/login`` route); this module decides who may log in and,
on every handler call, who the caller is and what they may do. Identity only ever comes from the authenticated
request, never from an input value, and anything unexpected means "no access".
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import anyio

from curation.errors import CurationError
from curation.project import Project
from curation.users import authenticate, get_user
from schemas.annotation import Role, User


@dataclass
class _Failures:
    count: int = 0
    paused_until: float = 0.0


@dataclass
class LoginThrottle:
    """Counts failed logins per user name; after ``max_failures`` in a row the name is paused.

    While a name is paused every attempt is refused, even with the right password, so guessing cannot
    continue at full speed. A success (outside a pause) clears the count.
    """

    max_failures: int
    pause_seconds: float
    clock: Callable[[], float] = time.monotonic
    capacity: int = 10_000
    """Names remembered at most (the oldest are forgotten first), so guessing names cannot exhaust memory."""
    _failures: OrderedDict[str, _Failures] = field(default_factory=OrderedDict, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def paused(self, name: str) -> float:
        """Seconds left in this name's pause (0 when it may try)."""
        with self._lock:
            entry = self._failures.get(name)
            if entry is None:
                return 0.0
            left = entry.paused_until - self.clock()
            if left > 0:
                return left
            if entry.paused_until:  # the pause is over: start counting afresh
                del self._failures[name]
            return 0.0

    def record(self, name: str, success: bool) -> None:
        with self._lock:
            if success:
                self._failures.pop(name, None)
                return
            entry = self._failures.setdefault(name, _Failures())
            self._failures.move_to_end(name)
            while len(self._failures) > self.capacity:
                self._failures.popitem(last=False)
            entry.count += 1
            if entry.count >= self.max_failures:
                entry.paused_until = self.clock() + self.pause_seconds
                entry.count = 0


class LoginGate:
    """The ``auth`` callable handed to Gradio: the project's password check behind a :class:`LoginThrottle`."""

    def __init__(self, project: Project, throttle: LoginThrottle | None = None) -> None:
        self.project = project
        self.throttle = throttle or LoginThrottle(
            project.config.server.max_failed_logins, project.config.server.login_pause_seconds
        )

    def check(self, name: str, password: str) -> bool:
        """True when the password is right and the name is not paused (blocking; runs the password hash)."""
        name = str(name or "").strip()
        if not name or len(name) > 64 or not isinstance(password, str) or len(password) > 1024:
            return False
        if self.throttle.paused(name):
            return False
        user = authenticate(self.project, name, password)
        self.throttle.record(name, user is not None)
        return user is not None

    async def login(self, name: str, password: str) -> bool:
        """The coroutine handed to Gradio as ``auth``: Gradio awaits it only because it is a coroutine
        function (a callable object would be called without awaiting, and a coroutine is always truthy), and
        the password hash runs in a worker thread so a login never stalls the event loop."""
        return await anyio.to_thread.run_sync(self.check, name, password)


def request_user_name(request: Any) -> str | None:
    """The logged-in user name carried by a Gradio request, or None."""
    name = getattr(request, "username", None) if request is not None else None
    return name if isinstance(name, str) and name else None


def current_user(project: Project, request: Any) -> User | None:
    """The authenticated, still active user behind a request; None for anything else (fail closed)."""
    name = request_user_name(request)
    if name is None:
        return None
    try:
        user = get_user(project, name)
    except CurationError:
        return None
    return user if user.roles else None


def has_role(user: User | None, role: Role) -> bool:
    return user is not None and user.has(role)
