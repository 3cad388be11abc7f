"""Spin an executor in a thread, and stop it in the one order that is safe at exit.

A process must not end, nor shut its context down, while a thread is still
inside the executor: a daemon spin thread that wakes up in a finalising
interpreter is unwound through rclpy's C++ frames, and the process aborts with
``terminate called without an active exception`` (SIGABRT), after its work is
done (seen with the demo on a loaded machine). :class:`SpinThread` therefore
spins in short ``spin_once`` slices on a non-daemon thread, and :meth:`stop`
ends the loop, joins the thread, waits for callbacks still running on a
MultiThreadedExecutor's pool (or a GroupExecutor's workers) and only then
shuts the executor down. After that the caller destroys its nodes and shuts
the context down, in that order (:func:`close`).
"""

from __future__ import annotations

import threading
import time

from rclpy.executors import ExternalShutdownException, ShutdownException


class SpinThread:
    """``executor.spin_once`` in a loop on its own (non-daemon) thread, until :meth:`stop`."""

    def __init__(self, executor, slice_sec: float = 0.05):
        self.executor, self._slice = executor, slice_sec
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="ros-spin", daemon=False)
        self.error = None  # an exception a callback raised, which ended the loop

    def start(self) -> "SpinThread":
        self._thread.start()
        return self

    def _run(self) -> None:
        try:
            while not self._stop.is_set() and self.executor.context.ok():
                self.executor.spin_once(timeout_sec=self._slice)
        except (ExternalShutdownException, ShutdownException, KeyboardInterrupt):
            pass
        except Exception as exc:  # noqa: BLE001 - kept for the caller, the loop must end
            self.error = exc

    def stop(self, timeout: float = 10.0) -> bool:
        """End the loop, join the thread, let running callbacks finish, shut the executor down.

        Returns:
            True if the thread ended within ``timeout`` [s].
        """
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout)
        ended = not self._thread.is_alive()
        # rclpy 7.1.6's Executor.shutdown does not wait for callbacks that are still running
        # on a MultiThreadedExecutor's pool or a GroupExecutor's workers: wait for them first.
        pool = getattr(self.executor, "_executor", None)
        if ended and pool is not None and hasattr(pool, "shutdown"):
            pool.shutdown(wait=True)
        if ended and hasattr(self.executor, "join_workers"):
            self.executor.join_workers()
        self.executor.shutdown()
        return ended


def close(nodes, context=None, spinner: SpinThread | None = None, executor=None) -> None:
    """Stop spinning, then destroy ``nodes``, then shut the context down (in that order).

    Args:
        nodes: the nodes to destroy (None entries are skipped).
        context: the context to shut down; rclpy's default context if None.
        spinner: a running :class:`SpinThread`, stopped first.
        executor: an executor spun in this thread, shut down first (without a spinner).
    """
    import sys

    import rclpy

    if spinner is not None:
        if not spinner.stop():
            print("warning: the spin thread did not stop within 10 s", file=sys.stderr)
        if spinner.error is not None:
            print(f"warning: a callback failed and ended the spin loop: {spinner.error!r}",
                  file=sys.stderr)
    elif executor is not None:
        executor.shutdown()
    for node in nodes:
        if node is not None:
            node.destroy_node()
    rclpy.try_shutdown(context=context)


def spin_until_done(node, future, seconds: float) -> bool:
    """Spin ``node`` in this thread until ``future`` is done or ``seconds`` [s] pass
    (monotonic clock); True when it is done."""
    import rclpy

    deadline = time.monotonic() + seconds
    while not future.done() and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    return future.done()
