"""Targets taken while a long solve runs on the target thread.

The node takes, solves and answers its targets on one thread. While a solve
takes longer than :data:`WATCH_PERIOD` (a far or unreachable target can use
the whole ``timeout``), :class:`LongSolveWatch` takes the targets queued behind
it from a thread of its own, every period, so that they are superseded
(PREEMPTED) or refused (stale, invalid) as they arrive, as they would be if the
target thread were free, and the newest is solved as soon as the long solve
ends. Short solves (the tracking solve takes about 50 us) never meet it.
"""

from __future__ import annotations

import threading
import time

# [s] a solve running longer than this has the targets queued behind it taken by the watch;
# the watch looks this often
WATCH_PERIOD = 0.01


class LongSolveWatch:
    """Takes queued targets (``take()``) while the target thread's solve runs long.

    ``lock`` orders every take of queued targets: the target thread holds it when it takes
    a batch, and the watch holds it for its takes, so the targets are submitted in the
    order they were taken."""

    def __init__(self, take, period: float = WATCH_PERIOD):
        """Start the watch thread (a daemon; :meth:`stop` ends it).

        Args:
            take: ``take()`` takes and submits the queued targets (called with :attr:`lock`
                held, only while a solve has run longer than ``period``).
            period: :data:`WATCH_PERIOD` [s].
        """
        self.lock = threading.Lock()
        self._take, self._period = take, period
        self._since = None  # monotonic start of the work in progress, or None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="ros-long-solves", daemon=True)
        self._thread.start()

    def begin(self) -> None:
        """The target thread starts to work (solve) on what it has taken."""
        with self.lock:
            self._since = time.monotonic()

    def end(self, more) -> bool:
        """The target thread is done unless ``more()`` (a target the watch took is waiting):
        True when done (the watch takes nothing from now on), False to work again."""
        with self.lock:
            if more():
                return False
            self._since = None
            return True

    def _run(self) -> None:
        while not self._stop.wait(self._period):
            with self.lock:
                since = self._since
                if since is not None and time.monotonic() - since >= self._period:
                    self._take()

    def stop(self) -> None:
        """End the watch thread (after a take in progress)."""
        self._stop.set()
        if self._thread is not threading.current_thread():
            self._thread.join()


__all__ = ["WATCH_PERIOD", "LongSolveWatch"]
