"""The node's executor (``ros.executor``) and the long-solve watch (``ros.long_solves``): which
thread runs which callback, and when the watch takes targets."""

import threading
import time

from blind_search_ik.ros.long_solves import LongSolveWatch

WAIT = 10.0  # [s] bound of every wait loop; nothing asserts a duration


def _wait_for(predicate) -> bool:
    deadline = time.monotonic() + WAIT
    while not predicate() and time.monotonic() < deadline:
        time.sleep(0.005)
    return predicate()


def test_offloaded_groups_run_on_their_own_threads_the_rest_on_the_spinning_one(ros):
    """A subscription in an offloaded group runs on that group's thread, each message where
    it was taken; a timer in no offloaded group runs on the spinning thread; a callback that
    raises on a group thread raises on the spinning thread; the threads end on shutdown."""
    import rclpy
    from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
    from rclpy.context import Context
    from rclpy.node import Node
    from std_msgs.msg import Int32

    from blind_search_ik.ros.executor import GroupExecutor

    ctx = Context()
    rclpy.init(context=ctx, domain_id=ros.domain_id)
    node = Node("group_executor_test", context=ctx)
    group = MutuallyExclusiveCallbackGroup()
    got, ticks = [], []

    def on_msg(msg):
        got.append((msg.data, threading.current_thread().name))
        if msg.data == 99:
            raise RuntimeError("callback failed")

    node.create_subscription(Int32, "group_executor_test", on_msg, 10, callback_group=group)
    pub = node.create_publisher(Int32, "group_executor_test", 10)
    node.create_timer(0.01, lambda: ticks.append(threading.current_thread().name))
    executor = GroupExecutor([group], context=ctx)
    executor.add_node(node)
    errors = []

    def spin():
        while ctx.ok() and not errors:
            try:
                executor.spin_once(timeout_sec=0.05)
            except RuntimeError as exc:
                errors.append(str(exc))

    spinner = threading.Thread(target=spin, name="spinning")
    spinner.start()
    try:
        assert _wait_for(lambda: pub.get_subscription_count() == 1 and len(ticks) >= 3)
        for i in range(5):
            pub.publish(Int32(data=i))
        assert _wait_for(lambda: len(got) == 5)
        assert got == [(i, "ros-group0") for i in range(5)]
        assert set(ticks) == {"spinning"}
        pub.publish(Int32(data=99))
        assert _wait_for(lambda: errors == ["callback failed"])
    finally:
        errors.append("end")
        spinner.join(WAIT)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert not spinner.is_alive()
    assert not any(t.name == "ros-group0" for t in threading.enumerate())


def test_the_watch_takes_only_while_work_runs_longer_than_its_period():
    """Between begin() and end(), once a period has passed, the watch takes (with its lock
    held, so never beside the target thread's own take); end() says "work again" while
    something it took is waiting, and after a done end() the watch takes nothing more."""
    state = {"busy": False, "takes": 0, "outside": 0, "waiting": False}

    def take():
        if not state["busy"]:
            state["outside"] += 1
        state["takes"] += 1
        state["waiting"] = True

    watch = LongSolveWatch(take, period=0.005)
    try:
        state["busy"] = True
        watch.begin()
        assert _wait_for(lambda: state["takes"] >= 2)
        with watch.lock:  # the target thread's own take: the watch cannot take meanwhile
            n = state["takes"]
            time.sleep(0.02)  # four periods, to show that the watch waits for the lock
            assert state["takes"] == n
        assert watch.end(lambda: state["waiting"]) is False  # taken: work again
        for _ in range(1000):  # the target thread's loop: solve what was taken, then end
            with watch.lock:
                state["waiting"] = False
            if watch.end(lambda: state["waiting"]):
                break
        with watch.lock:
            state["busy"] = False
        n = state["takes"]
        time.sleep(0.05)  # ten of the watch's periods, to show that none takes
        assert state["takes"] == n and state["outside"] == 0
    finally:
        watch.stop()


def test_a_group_loop_follows_its_entities_as_they_come_and_go(ros):
    """A group loop keeps its entity lists until woken: a subscription, a service and a
    timer added to its group after it started run on its thread; a destroyed subscription
    stops being waited on while the others go on; messages sent before each change are all
    delivered, in order."""
    import rclpy
    from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
    from rclpy.context import Context
    from rclpy.node import Node
    from std_msgs.msg import Int32
    from std_srvs.srv import Trigger

    from blind_search_ik.ros.executor import GroupExecutor

    ctx = Context()
    rclpy.init(context=ctx, domain_id=ros.domain_id)
    node = Node("group_loop_entities_test", context=ctx)
    group = MutuallyExclusiveCallbackGroup()
    got = {"a": [], "b": [], "ticks": [], "calls": []}

    def on(name):
        return lambda msg: got[name].append((msg.data, threading.current_thread().name))

    node.create_subscription(Int32, "loop_a", on("a"), 10, callback_group=group)
    pub_a = node.create_publisher(Int32, "loop_a", 10)
    pub_b = node.create_publisher(Int32, "loop_b", 10)
    executor = GroupExecutor([group], context=ctx)
    executor.add_node(node)
    loop = executor._loops[0]
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [executor.spin_once(timeout_sec=0.05)
                                               for _ in iter(stop.is_set, True)])
    spinner.start()
    try:
        assert _wait_for(lambda: pub_a.get_subscription_count() == 1)
        pub_a.publish(Int32(data=1))
        assert _wait_for(lambda: len(got["a"]) == 1)
        cycles = loop.cycles
        sub_b = node.create_subscription(Int32, "loop_b", on("b"), 10, callback_group=group)

        def answer(request, response):
            got["calls"].append(threading.current_thread().name)
            response.success = True
            return response

        node.create_service(Trigger, "loop_trigger", answer, callback_group=group)
        node.create_timer(0.01, lambda: got["ticks"].append(threading.current_thread().name),
                          callback_group=group)
        assert _wait_for(lambda: pub_b.get_subscription_count() == 1 and len(got["ticks"]) >= 2)
        assert loop.cycles > cycles
        for i in range(2, 5):
            pub_a.publish(Int32(data=i))
            pub_b.publish(Int32(data=10 * i))
        client = Node("group_loop_client", context=ctx)
        executor.add_node(client)
        trigger = client.create_client(Trigger, "loop_trigger")
        assert trigger.wait_for_service(timeout_sec=WAIT)
        future = trigger.call_async(Trigger.Request())
        assert _wait_for(future.done) and future.result().success
        assert _wait_for(lambda: len(got["a"]) == 4 and len(got["b"]) == 3)
        node.destroy_subscription(sub_b)
        pub_b.publish(Int32(data=99))
        pub_a.publish(Int32(data=5))  # a later message that did arrive
        assert _wait_for(lambda: len(got["a"]) == 5)
    finally:
        stop.set()
        spinner.join(WAIT)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert got["a"] == [(i, "ros-group0") for i in range(1, 6)]
    assert got["b"] == [(10 * i, "ros-group0") for i in range(2, 5)]
    assert got["calls"] == ["ros-group0"]
    assert set(got["ticks"]) == {"ros-group0"}
