"""How long an annotator actively works on an item (SPEC §2 "active seconds")."""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from collections.abc import Callable

IDLE_SECONDS = 120.0
"""A gap between two edits longer than this counts as a break, not as annotation time."""


class ActiveTime:
    """Seconds each user has spent on their open item: gaps between edits count up to ``idle`` seconds.

    Kept per app (not in the browser), bounded, and seeded from a restored draft after a reload or restart.
    """

    def __init__(
        self, idle: float = IDLE_SECONDS, capacity: int = 10_000, clock: Callable[[], float] = time.monotonic
    ) -> None:
        self.idle = idle
        self.capacity = capacity
        self.clock = clock
        self._entries: OrderedDict[tuple[str, str], tuple[float, float]] = OrderedDict()
        self._lock = threading.Lock()

    def start(self, user: str, item_id: str, already: float = 0.0) -> None:
        with self._lock:
            active, _last = self._entries.get((user, item_id), (0.0, 0.0))
            self._put((user, item_id), max(active, already), self.clock())

    def touch(self, user: str, item_id: str) -> float:
        """Count the time since the last edit (if not a break) and return the total."""
        with self._lock:
            now = self.clock()
            active, last = self._entries.get((user, item_id), (0.0, now))
            gap = now - last
            active += gap if 0 < gap < self.idle else 0.0
            self._put((user, item_id), active, now)
            return round(active, 1)

    def finish(self, user: str, item_id: str) -> float:
        total = self.touch(user, item_id)
        with self._lock:
            self._entries.pop((user, item_id), None)
        return total

    def _put(self, key: tuple[str, str], active: float, last: float) -> None:
        self._entries[key] = (active, last)
        self._entries.move_to_end(key)
        while len(self._entries) > self.capacity:
            self._entries.popitem(last=False)
