"""An executor that runs most callbacks on the spinning thread and a few callback groups
each on a thread of their own, which waits for that group's work itself.

rclpy's MultiThreadedExecutor hands every ready callback to a thread pool: at
1,000 targets per second the hand-over and the threads' contention for the GIL
cost more than the callbacks themselves. :class:`GroupExecutor` waits for work
like a SingleThreadedExecutor and runs the callbacks in the spinning thread,
except for the callback groups it is told to offload (the node's targets,
solves and control ticks; compute_ik). Each of those has a thread of its own
that waits on its group's entities alone (:class:`GroupLoop`) and runs their
callbacks where it took them: a target message is taken, solved and answered on
one thread, and a compute_ik request is taken, answered and responded to on
another, with no hand-over between threads. A long solve therefore never holds
up the parameter services or ``~/stop``, and those cost no more than on a single
thread. A loop builds its wait set from its own group's entities, not from every
entity of the node (``ros.group_loop``), and the groups' own rules still hold (each
callback runs inside the group's ``beginning_execution``/``ending_execution``), so a
mutually exclusive group runs one callback at a time.
"""

from __future__ import annotations

import gc
import sys

from rclpy.executors import Executor

from .group_loop import ENDED, GroupLoop


class GroupExecutor(Executor):
    """Callbacks in the spinning thread, except those of ``offload`` groups (a
    :class:`GroupLoop` thread each)."""

    def __init__(self, offload=(), *, context=None):
        """Set up one thread per offloaded group (started by the first spin).

        Args:
            offload: callback groups whose callbacks run on a thread of their own.
            context: the context; rclpy's default context if None.
        """
        super().__init__(context=context)
        self._offload = tuple(offload)
        self._loops = [GroupLoop(self, g, i) for i, g in enumerate(self._offload)]
        self._errors = []  # exceptions of the loops' callbacks (raised on the spinning thread)
        self._started = False

    def can_execute(self, entity) -> bool:
        return (all(entity.callback_group is not g for g in self._offload)
                and super().can_execute(entity))

    def wake(self) -> None:
        """Wake this executor and the loops (entities were added or removed)."""
        super().wake()
        for loop in self._loops:
            loop.wake()

    def failed(self, exc: BaseException) -> None:
        """A loop's callback raised ``exc``: raise it on the spinning thread."""
        self._errors.append(exc)
        super().wake()

    def _spin_once_impl(self, timeout_sec=None, wait_condition=lambda: False) -> None:
        if not self._started:
            self._started = True
            for loop in self._loops:
                loop.thread.start()
        try:
            handler, _entity, _node = self.wait_for_ready_callbacks(timeout_sec, None,
                                                                   wait_condition)
        except ENDED:
            handler = None
        if handler is not None:
            handler()
            handler.result()  # raise any exception of the callback
        if self._errors:
            raise self._errors.pop(0)

    def spin_once(self, timeout_sec: float | None = None) -> None:
        self._spin_once_impl(timeout_sec)

    def spin_once_until_future_complete(self, future, timeout_sec=None) -> None:
        future.add_done_callback(lambda _: self.wake())
        self._spin_once_impl(timeout_sec, future.done)

    def join_workers(self) -> None:
        """End the loops' threads, each after its callback in progress (before
        :meth:`shutdown`, which does not wait for them)."""
        for loop in self._loops:
            loop.stop()

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        self.join_workers()
        for loop in self._loops:
            loop.shutdown(timeout_sec)
        return super().shutdown(timeout_sec)


# [s] how long a Python thread keeps the GIL while another waits (CPython's default: 5 ms).
# A thread that has an answer ready would otherwise wait up to that long per hand-over
# behind the thread serving parameters, or the other loop.
SWITCH_INTERVAL = 0.0005


def tune_interpreter() -> None:
    """Shorter GIL hand-overs (:data:`SWITCH_INTERVAL`), and the objects made at start-up
    (modules, the robot, compiled kernels) moved out of the garbage collector's reach, so that
    its full collections stay short (they scan every tracked object)."""
    sys.setswitchinterval(SWITCH_INTERVAL)
    gc.collect()
    gc.freeze()


def make_executor(node, context=None) -> GroupExecutor:
    """The node's executor: parameters, joint_states, ``~/stop`` and the status on the
    spinning thread; targets, solves and control ticks on a thread of their own, compute_ik
    on another (``node.worker_groups``)."""
    executor = GroupExecutor(node.worker_groups, context=context)
    executor.add_node(node)
    return executor


__all__ = ["GroupExecutor", "GroupLoop", "SWITCH_INTERVAL", "tune_interpreter",
           "make_executor"]
