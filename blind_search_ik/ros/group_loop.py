"""One offloaded callback group's thread (:class:`GroupLoop`), with a lean wait loop.

rclpy's ``Executor.wait_for_ready_callbacks`` rebuilds its entity lists from every entity of
every node, in Python, before each wait, and runs each callback as a Task: about 175 us per
cycle for the node's target group on this machine, more than the tracking solve it serves.
A group loop waits on its own group's entities alone: the lists are built once and again
only when the executor is woken (rclpy wakes it whenever a node's entities are added or
removed) or a handle turns out to be gone. Each cycle builds the C wait set from those
lists, takes every ready message, request and timer call, and runs their callbacks on this
thread, in rclpy's order (timers, subscriptions, guard conditions, services, then
waitables), inside the group's ``beginning_execution``/``ending_execution`` and the
executor's work tracker. Waitables (QoS event handlers) and coroutine callbacks go through
rclpy's own handler.
"""

from __future__ import annotations

import inspect
import threading

from rclpy.exceptions import InvalidHandle
from rclpy.executors import (ConditionReachedException, Executor, ExternalShutdownException,
                             ShutdownException, TimeoutException)
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription
from rclpy.waitable import NumberOfEntities

ENDED = (ExternalShutdownException, ShutdownException, TimeoutException,
          ConditionReachedException)
_KINDS = ("subs", "timers", "guards", "services", "waitables")


class _NoWake:
    """A guard condition's ``trigger`` that does nothing (:meth:`GroupLoop._make_handler`)."""

    @staticmethod
    def trigger() -> None:
        pass


_NO_WAKE = _NoWake()


class _Entities:
    """The group's entities, in wait-set order, and the wait set's sizes."""

    def __init__(self, loop: "GroupLoop"):
        self.lists = {k: [] for k in _KINDS}
        self.nodes = {}  # entity -> its node (for rclpy's handler)
        for node in loop.get_nodes():
            for kind, entities in zip(_KINDS, (node.subscriptions, node.timers, node.guards,
                                               node.services, node.waitables)):
                for entity in entities:
                    if loop.can_execute(entity):
                        self.lists[kind].append(entity)
                        self.nodes[entity] = node
        self.subs, self.timers, self.guards, self.services, self.waitables = (
            self.lists[k] for k in _KINDS)
        self.own_guards = [g for g in (loop._wake_guard, loop._sigint_gc) if g is not None]
        self.count = NumberOfEntities(len(self.subs), len(self.guards) + len(self.own_guards),
                                      len(self.timers), 0, len(self.services))
        for waitable in self.waitables:
            self.count += waitable.get_num_entities()
        self.handles = ([e.handle for e in self.subs + self.timers + self.guards
                         + self.services + self.own_guards])
        callbacks = [e.callback for e in self.subs + self.timers + self.guards + self.services]
        self.plain = not any(inspect.iscoroutinefunction(c) for c in callbacks)


class GroupLoop(Executor):
    """One offloaded callback group's thread: waits on that group's entities of the parent's
    nodes and runs their callbacks itself. Started and ended by the parent executor
    (:class:`~.executor.GroupExecutor`), which it asks for its nodes and tells of failures."""

    def __init__(self, parent, group, index: int):
        super().__init__(context=parent.context)
        self._parent, self._group, self._stop = parent, group, threading.Event()
        self._wake_guard = self._guard
        self._entities = None  # built by the first cycle; None again after a wake
        self.cycles = 0  # wait cycles so far (for tests and benchmarks)
        self.thread = threading.Thread(target=self._run, name=f"ros-group{index}", daemon=True)

    def wake(self) -> None:
        if self._guard is None:  # shut down
            return
        try:
            self._wake_guard.trigger()
        except InvalidHandle:  # destroyed meanwhile
            pass

    def _make_handler(self, entity, node, take_from_wait_list):
        """rclpy's handler, minus its two wake-ups of this executor after the callback: the
        loop runs each callback itself and builds its next wait set after it anyway, so they
        would only cost one more empty wait-set cycle per callback."""
        guard, self._guard = self._guard, _NO_WAKE
        try:
            return super()._make_handler(entity, node, take_from_wait_list)
        finally:
            self._guard = guard

    def get_nodes(self) -> list:
        return self._parent.get_nodes()

    def can_execute(self, entity) -> bool:
        return entity.callback_group is self._group and super().can_execute(entity)

    def _run(self) -> None:
        while not self._stop.is_set() and self.context.ok():
            try:
                if self._entities is None:
                    self._entities = _Entities(self)
                if self._entities.plain:
                    self._cycle(self._entities)
                else:
                    self._rclpy_cycle()
            except (_rclpy.RCLError, InvalidHandle) as exc:
                if self.context.ok() and not self._stop.is_set():
                    self._parent.failed(exc)  # raised on the spinning thread
                    raise
                return  # the context was shut down (a signal) between the check and the wait

    def _rclpy_cycle(self) -> None:
        """One wait and callback through rclpy's own machinery (a coroutine callback)."""
        try:
            # no timeout: rclpy would make a timer for each wait; stop() and the context's
            # shutdown wake this wait instead
            handler, _entity, _node = self.wait_for_ready_callbacks(None, None,
                                                                    self._stop.is_set)
        except ENDED:
            self._entities = None
            return
        self._entities = None  # entities may have changed: look again next cycle
        self._run_handler(handler)

    def _run_handler(self, handler) -> None:
        handler()
        if handler.exception() is not None:  # raised on the spinning thread
            self._parent.failed(handler.exception())

    def _cycle(self, e: _Entities) -> None:
        """Wait for the group's entities, take what is ready, run the callbacks."""
        calls, ready_waitables, rebuild = self._wait_and_take(e)
        self.cycles += 1
        if rebuild:
            self._entities = None  # woken, or a handle is gone: build the lists again
        for entity, args in calls:
            self._call(entity, args)
        for waitable in ready_waitables:
            self._run_handler(self._make_handler(waitable, e.nodes[waitable],
                                                 self._take_waitable))

    def _wait_and_take(self, e: _Entities):
        """``(calls, waitables, rebuild)``: ``(entity, args)`` of each ready callback (its
        message or request taken), the ready waitables, and whether the lists are to be
        built again (the loop was woken, or a handle is gone)."""
        entered = []
        try:
            for handle in e.handles:
                handle.__enter__()
                entered.append(handle)
            for waitable in e.waitables:
                waitable.__enter__()
                entered.append(waitable)
            ws = self._wait(e)
            if ws is None:
                return [], (), True
            return self._take(e, ws)
        except InvalidHandle:
            return [], (), True
        finally:
            for handle in reversed(entered):
                handle.__exit__(None, None, None)

    def _wait(self, e: _Entities):
        """The wait set once something is ready; None when the executor is ending."""
        with self._context.handle:
            c = e.count
            ws = _rclpy.WaitSet(c.num_subscriptions, c.num_guard_conditions, c.num_timers,
                                c.num_clients, c.num_services, c.num_events,
                                self._context.handle)
            for sub in e.subs:
                ws.add_subscription(sub.handle)
            for srv in e.services:
                ws.add_service(srv.handle)
            for tmr in e.timers:
                ws.add_timer(tmr.handle)
            for gc in e.guards + e.own_guards:
                ws.add_guard_condition(gc.handle)
            for waitable in e.waitables:
                waitable.add_to_wait_set(ws)
            ws.wait(-1)
        if self._is_shutdown or self._stop.is_set() or not self._context.ok():
            return None
        return ws

    def _take(self, e: _Entities, ws):
        """What :meth:`_wait_and_take` returns, from a wait set that is ready. Woken, it
        takes nothing: the node's entities may have changed (one destroyed must not run
        again), so the lists are built again first, and what is ready stays queued."""
        guards = ws.get_ready_entities("guard_condition")
        if self._wake_guard.handle.pointer in guards:
            return [], (), True
        timers = ws.get_ready_entities("timer")
        subs = ws.get_ready_entities("subscription")
        services = ws.get_ready_entities("service")
        calls = []
        for tmr in e.timers:
            if (tmr.handle.pointer in timers and tmr.handle.is_timer_ready()
                    and tmr.callback_group.can_execute(tmr)):
                tmr.handle.call_timer()
                calls.append((tmr, ()))
        for sub in e.subs:
            if sub.handle.pointer in subs and sub.callback_group.can_execute(sub):
                got = sub.handle.take_message(sub.msg_type, sub.raw)
                if got is not None:
                    message_only = sub._callback_type is Subscription.CallbackType.MessageOnly
                    calls.append((sub, (got[0],) if message_only else got))
        for gc in e.guards:
            if gc.handle.pointer in guards and gc.callback_group.can_execute(gc):
                calls.append((gc, ()))
        for srv in e.services:
            if srv.handle.pointer in services and srv.callback_group.can_execute(srv):
                request, header = srv.handle.service_take_request(srv.srv_type.Request)
                if header is not None:
                    calls.append((srv, (request, header)))
        waitables = [w for w in e.waitables
                     if w.is_ready(ws) and w.callback_group.can_execute(w)]
        return calls, waitables, False

    def _call(self, entity, args) -> None:
        """Run one taken callback inside its group's execution and the work tracker; an
        exception is raised on the spinning thread."""
        group = entity.callback_group
        began = group.beginning_execution(entity)
        try:
            with self._work_tracker:
                if hasattr(entity, "srv_type"):  # a service: args are (request, header)
                    request, header = args
                    entity.send_response(entity.callback(request, entity.srv_type.Response()),
                                         header)
                else:
                    entity.callback(*args)
        except Exception as exc:  # noqa: BLE001 - raised again on the spinning thread
            self._parent.failed(exc)
        finally:
            if began:
                group.ending_execution(entity)

    def stop(self, timeout: float | None = None) -> None:
        """End the loop (after the callback in progress) and join its thread."""
        self._stop.set()
        self.wake()
        if self.thread.is_alive() and self.thread is not threading.current_thread():
            self.thread.join(timeout)


__all__ = ["GroupLoop"]
