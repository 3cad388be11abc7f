"""An executor that runs most callbacks on the spinning thread and a few callback groups
each on a worker thread of their own.

rclpy's MultiThreadedExecutor hands every ready callback to a thread pool: at
1,000 targets per second the hand-over and the threads' contention for the GIL
cost more than the callbacks themselves (measured: README, "Load and soak").
:class:`GroupExecutor` waits for work like a SingleThreadedExecutor and runs
the callback in the spinning thread, except for the callback groups it is told
to offload (the node's solves and control ticks; compute_ik), which run on one
worker thread per group. A long solve therefore never holds up the parameter
services, the target subscription or ``~/stop``, and those cost no more than on
a single thread. The groups' own rules still hold (rclpy's handlers take and
release the group), so a mutually exclusive group runs one callback at a time.
"""

from __future__ import annotations

import gc
import sys
from concurrent.futures import ThreadPoolExecutor

from rclpy.executors import (ConditionReachedException, Executor, ExternalShutdownException,
                             ShutdownException, TimeoutException)


class GroupExecutor(Executor):
    """Callbacks in the spinning thread, except those of ``offload`` groups (one thread each)."""

    def __init__(self, offload=(), *, context=None):
        """Set up one worker thread per offloaded group.

        Args:
            offload: callback groups whose callbacks run on a worker thread of their own.
            context: the context; rclpy's default context if None.
        """
        super().__init__(context=context)
        self._pools = {id(g): ThreadPoolExecutor(1, thread_name_prefix=f"ros-group{i}")
                       for i, g in enumerate(offload)}
        self._running = []  # handlers running on workers (their exceptions are raised here)

    def _spin_once_impl(self, timeout_sec=None, wait_condition=lambda: False) -> None:
        try:
            handler, entity, _node = self.wait_for_ready_callbacks(timeout_sec, None,
                                                                   wait_condition)
        except (ExternalShutdownException, ShutdownException, TimeoutException,
                ConditionReachedException):
            return
        pool = self._pools.get(id(entity.callback_group))
        if pool is None:
            handler()
            handler.result()  # raise any exception of the callback
        else:
            pool.submit(handler)
            self._running.append(handler)
        for done in [h for h in self._running if h.done()]:
            self._running.remove(done)
            done.result()

    def runner(self, group):
        """``run(fn)``: call ``fn()`` on ``group``'s worker thread at once, without a wait-set
        cycle (the node hands a target to its solver so; a guard condition would take one
        more cycle of this executor). The group's callbacks all run on that one thread, so
        they still run one at a time; an exception of ``fn`` is raised here, as a
        callback's is."""
        pool = self._pools[id(group)]

        def run(fn) -> None:
            self._running.append(pool.submit(fn))
        return run

    def spin_once(self, timeout_sec: float | None = None) -> None:
        self._spin_once_impl(timeout_sec)

    def spin_once_until_future_complete(self, future, timeout_sec=None) -> None:
        future.add_done_callback(lambda _: self.wake())
        self._spin_once_impl(timeout_sec, future.done)

    def join_workers(self) -> None:
        """Wait for the callbacks still running on the worker threads, and end the threads
        (before :meth:`shutdown`, which does not wait for them)."""
        for pool in self._pools.values():
            pool.shutdown(wait=True)


# [s] how long a Python thread keeps the GIL while another waits (CPython's default: 5 ms).
# A worker thread that has an answer ready would otherwise wait up to that long per hand-over
# behind the thread taking 1,000 targets per second.
SWITCH_INTERVAL = 0.0005


def tune_interpreter() -> None:
    """Shorter GIL hand-overs (:data:`SWITCH_INTERVAL`), and the objects made at start-up
    (modules, the robot, compiled kernels) moved out of the garbage collector's reach, so that
    its full collections stay short (they scan every tracked object)."""
    sys.setswitchinterval(SWITCH_INTERVAL)
    gc.collect()
    gc.freeze()


def make_executor(node, context=None) -> GroupExecutor:
    """The node's executor: parameters, inputs, ``~/stop`` and the status on the spinning
    thread; solves and control ticks on one worker thread, compute_ik on another. A node
    that takes a runner (``use_runner``) hands its targets to the solve thread directly."""
    executor = GroupExecutor(node.worker_groups, context=context)
    executor.add_node(node)
    if hasattr(node, "use_runner"):
        node.use_runner(executor.runner(node.worker_groups[0]))
    return executor


__all__ = ["GroupExecutor", "SWITCH_INTERVAL", "tune_interpreter", "make_executor"]
