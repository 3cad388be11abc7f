"""The separate processes of ``bench/node_latency.py``, one role each.

``python bench/latency_roles.py ROLE`` on the domain in ``ROS_DOMAIN_ID``. Each role
prints ``ready`` once its entities exist, then answers one line per command read from
stdin, and ends at EOF (so it never outlives the benchmark) or on SIGINT:

* ``echo``: the floor of a topic round trip: a bare rclpy node (SingleThreadedExecutor)
  that takes PoseStamped on ``/latency_echo/in`` with the node's ``target_pose`` QoS
  (reliable, depth 100) and republishes each message at once on ``/latency_echo/out``.
* ``service_echo``: the floor of a service round trip: ``/latency_echo/compute_ik`` of the
  node's own ComputeIK type, answering at once (the seed back as the solution).
* ``publisher``: ``stream TOPIC RATE COUNT FIRST OUT``: waits for a subscriber, then
  publishes COUNT targets at RATE Hz, the poses ``path_poses(FIRST, COUNT)``, each stamped
  with the wall clock when sent (distinct stamps); saves the stamps [ns] to OUT.
* ``listener``: records ``(stamp, code, receipt)`` [ns] of every ``/ik_result`` (raw CDR)
  and every ``/latency_echo/out`` message (code 1). ``wait TOPIC``, ``count``, ``dump OUT``.
* ``caller``: ``call KIND COUNT RATE OUT`` (RATE 0: back to back), KIND one of
  ``ik_node``, ``ik_echo``, ``params``, ``stopstart``. Each call waits for the previous one,
  on a SingleThreadedExecutor spun with ``spin_once`` until the future is done (not a loop
  of ``spin_until_future_complete``: README, ros2/rclpy#1374).
* ``breakdown FILE``: a py-spy ``--format raw`` profile, summed by category (the table of
  ``bench/results/node_latency_profile.md``).
"""

from __future__ import annotations

import os
import sys
import threading
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

HOME = np.array([0.0, -1.57, 1.57, -1.57, -1.57, 0.0])
AMPLITUDE = 0.2  # [rad] of each joint's sine around HOME
PERIODS = np.array([8009.0, 9001.0, 10007.0, 11003.0, 12007.0, 13001.0])  # [targets]
ECHO_IN, ECHO_OUT, ECHO_SRV = "/latency_echo/in", "/latency_echo/out", "/latency_echo/compute_ik"
NODE = "/blind_search_ik"


def path_joints(first: int, count: int) -> np.ndarray:
    """``(count, 6)`` joints of a smooth walk around HOME (index 0 is HOME itself)."""
    k = np.arange(first, first + count, dtype=float)[:, None]
    return HOME + AMPLITUDE * np.sin(2.0 * np.pi * k / PERIODS)


def path_poses(first: int, count: int):
    """``(poses (count, 4, 4), joints (count, 6), joint names)``: the FK of the walk (ur5).
    Each pose is within 0.2 mm and 0.03 deg of the one before (checked: 0.16 mm, 0.023 deg)."""
    from blind_search_ik import load_robot

    chain = load_robot("ur5")[0]
    q = path_joints(first, count)
    return chain.fk_batch(q), q, list(chain.joint_names)


def _qos():
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def _start(name: str):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    rclpy.init()
    node = rclpy.create_node(name)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    return rclpy, node, executor


def _eof_event() -> threading.Event:
    """Set when stdin ends (the benchmark is gone or done)."""
    ended = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.read(), ended.set()), daemon=True).start()
    return ended


def _spin_until_eof(rclpy, node, executor) -> None:
    print("ready", flush=True)
    ended = _eof_event()
    try:
        while rclpy.ok() and not ended.is_set():
            executor.spin_once(timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


def run_echo() -> None:
    from geometry_msgs.msg import PoseStamped

    rclpy, node, executor = _start("latency_echo")
    out = node.create_publisher(PoseStamped, ECHO_OUT, _qos())
    node.create_subscription(PoseStamped, ECHO_IN, out.publish, _qos())
    _spin_until_eof(rclpy, node, executor)


def run_service_echo() -> None:
    from blind_search_ik.ros.service import load_interfaces

    rclpy, node, executor = _start("latency_service_echo")
    _, srv = load_interfaces()

    def answer(request, response):
        response.error_code = 1
        response.solution.name, response.solution.position = request.seed.name, request.seed.position
        return response

    node.create_service(srv, ECHO_SRV, answer)
    _spin_until_eof(rclpy, node, executor)


def _commands(handlers: dict) -> None:
    """Answer stdin commands (``name args...``) with ``handlers[name](*args)`` until EOF."""
    print("ready", flush=True)
    for line in sys.stdin:
        parts = line.split()
        if parts:
            print(handlers[parts[0]](*parts[1:]), flush=True)


def run_publisher() -> None:
    from geometry_msgs.msg import PoseStamped

    from blind_search_ik.core.kinematics import matrix_to_quat_xyzw

    rclpy, node, _ = _start("latency_publisher")
    pubs = {t: node.create_publisher(PoseStamped, t, _qos()) for t in (ECHO_IN, "/target_pose")}

    def stream(topic, rate, count, first, out):
        pub, count, period = pubs[topic], int(count), 1e9 / float(rate)
        poses = path_poses(int(first), count)[0]
        values = [(*(float(v) for v in T[:3, 3]), *(float(v) for v in matrix_to_quat_xyzw(T[:3, :3])))
                  for T in poses]
        end = time.monotonic() + 30.0
        while pub.get_subscription_count() == 0 and time.monotonic() < end:
            time.sleep(0.02)
        msg = PoseStamped()
        p, o = msg.pose.position, msg.pose.orientation
        sent = np.zeros(count, dtype=np.int64)
        start, last = time.time_ns(), 0
        for k in range(count):
            due = start + int(k * period)
            while (now := time.time_ns()) < due:
                time.sleep(min(0.0005, (due - now) * 1e-9))
            now = max(now, last + 1)  # distinct stamps
            p.x, p.y, p.z, o.x, o.y, o.z, o.w = values[k]
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(now, 1_000_000_000)
            pub.publish(msg)
            sent[k] = last = now
        np.save(out, sent)
        return f"done {count} {(time.time_ns() - start) * 1e-9:.3f}"

    try:
        _commands({"stream": stream})
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def run_listener() -> None:
    from blind_search_ik.ros.service import load_interfaces
    from blind_search_ik.tools.load_roles import result_fields
    from blind_search_ik.ros.spinning import SpinThread, close
    from geometry_msgs.msg import PoseStamped

    rclpy, node, executor = _start("latency_listener")
    result_type, _ = load_interfaces()
    got, lock = [], threading.Lock()

    def on_result(data):
        got.append((*result_fields(data), time.time_ns()))

    def on_echo(data):  # PoseStamped CDR: 4 bytes of encapsulation, then int32 sec, uint32 nsec
        sec, nsec = np.frombuffer(data, "<i4" if data[1] == 1 else ">i4", 2, 4)
        got.append((int(sec) * 1_000_000_000 + int(np.uint32(nsec)), 1, time.time_ns()))

    from rclpy.qos import QoSProfile, ReliabilityPolicy
    deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    subs = {"/ik_result": node.create_subscription(result_type, "/ik_result", on_result, deep,
                                                   raw=True),
            ECHO_OUT: node.create_subscription(PoseStamped, ECHO_OUT, on_echo, deep, raw=True)}
    spinner = SpinThread(executor, 0.1).start()

    def wait(topic):
        end = time.monotonic() + 60.0
        while subs[topic].get_publisher_count() == 0 and time.monotonic() < end:
            time.sleep(0.02)
        return "ok" if subs[topic].get_publisher_count() else "timeout"

    def dump(out):
        with lock:
            table = np.asarray(got[:len(got)], dtype=np.int64).reshape(-1, 3)
            del got[:len(table)]
        np.save(out, table)
        return f"ok {len(table)}"

    try:
        _commands({"wait": wait, "count": lambda: str(len(got)), "dump": dump})
    finally:
        close([node], spinner=spinner)


def run_caller() -> None:
    from rcl_interfaces.srv import GetParameters
    from std_srvs.srv import Trigger

    from blind_search_ik.core.kinematics import matrix_to_quat_xyzw
    from blind_search_ik.ros.service import load_interfaces

    rclpy, node, executor = _start("latency_caller")
    _, srv = load_interfaces()
    clients = {"ik_node": node.create_client(srv, f"{NODE}/compute_ik"),
               "ik_echo": node.create_client(srv, ECHO_SRV),
               "params": node.create_client(GetParameters, f"{NODE}/get_parameters"),
               "stop": node.create_client(Trigger, f"{NODE}/stop"),
               "start": node.create_client(Trigger, f"{NODE}/start")}

    def once(kind, request):
        client = clients[kind]
        end = time.monotonic() + 30.0
        while not client.service_is_ready() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        t0 = time.perf_counter()
        future = client.call_async(request)
        while not future.done() and time.perf_counter() - t0 < 10.0:
            executor.spin_once(timeout_sec=0.5)
        return time.perf_counter() - t0, (future.result() if future.done() else None)

    def call(kind, count, rate, out):
        count, rate = int(count), float(rate)
        poses, q, names = path_poses(0, count + 1)
        rows, seed, start = [], q[0], time.perf_counter()
        for k in range(count):
            if rate > 0:
                while (wait := start + k / rate - time.perf_counter()) > 0:
                    time.sleep(min(wait, 0.002))
            if kind.startswith("ik"):
                req = srv.Request()
                p, o, T = req.target.pose.position, req.target.pose.orientation, poses[k + 1]
                p.x, p.y, p.z = (float(v) for v in T[:3, 3])
                o.x, o.y, o.z, o.w = (float(v) for v in matrix_to_quat_xyzw(T[:3, :3]))
                req.seed.name, req.seed.position = names, [float(v) for v in seed]
                dt, resp = once(kind, req)
                ok = resp is not None and resp.error_code == 1
                if ok and len(resp.solution.position) == len(names):
                    seed = np.array(resp.solution.position)  # a tracking client
                rows.append((dt, resp.error_code if resp else 0, resp.solve_time if resp else -1))
            elif kind == "params":
                dt, resp = once(kind, GetParameters.Request(names=["timeout"]))
                rows.append((dt, int(resp is not None and len(resp.values) == 1), 0.0))
            else:  # a stop, then the start that releases its latch
                dt, resp = once("stop", Trigger.Request())
                dt2, resp2 = once("start", Trigger.Request())
                rows.append((dt, int(bool(resp and resp.success and resp2 and resp2.success)),
                             dt2))
        np.save(out, np.asarray(rows, dtype=float).reshape(-1, 3))
        return f"done {len(rows)}"

    try:
        _commands({"call": call})
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


RULES = (  # (category, substrings): the first frame from the leaf up that matches one decides
    ("idle: waiting in the wait set (rcl_wait)", ("executors.py:697)",)),
    ("idle: solve worker waiting for work", ("thread.py:81)",)),
    ("publish: serialize + DDS write (rclpy Publisher.publish)", ("rclpy/publisher.py",)),
    ("solve (core.search, compiled kernels)", ("core/search", "numba")),
    ("trajectory command: build and check (app/profile, commands)", ("app/profile.py",
                                                                      "app/commands.py",
                                                                      "ros/commands.py",
                                                                      "_emit_setpoint")),
    ("IkResult fill (service.fill, message setters)", ("service.py", "sensor_msgs/msg",
                                                        "std_msgs/msg", "_ik_result")),
    ("outcome (outcomes, outputs, status, result sinks)", ("outcomes.py", "outputs.py",
                                                           "status.py", "jobs.py")),
    ("target conversion and frame (conversions, targets)", ("conversions.py", "targets.py")),
    ("submit (controller: lock, refusal, supersede)", ("controller.py",)),
    ("work (work.py, minus solve and outcome)", ("work.py", "motion.py")),
    ("take (take_message, deserialize)", ("_take_queued", "_take_subscription",
                                          "geometry_msgs/msg")),
    ("hand-off to the worker (futures, queue, threading)", ("concurrent/futures",
                                                            "threading.py")),
    ("target callback, other lines (node_inputs)", ("node_inputs.py",)),
    ("timers, diagnostics, parameters", ("diagnostics", "timer.py", "parameter")),
    ("executor: wait set build, dispatch, groups", ("rclpy/", "ros/executor.py")),
)


def breakdown(path: str) -> str:
    """py-spy raw lines (``thread;frame;frame;... count``) summed by thread and category."""
    per = {}
    for line in open(path, encoding="utf-8"):
        stack, _, n = line.rstrip().rpartition(" ")
        if not stack:
            continue
        frames = stack.split(";")
        cat = next((c for f in reversed(frames[1:]) for c, keys in RULES
                    if any(k in f for k in keys)), "other")
        thread = frames[0].split(": ", 1)[-1]
        per.setdefault(thread, {}).setdefault(cat, 0)
        per[thread][cat] += int(n)
    total = sum(sum(d.values()) for d in per.values())
    lines = [f"{total} samples"]
    for thread, cats in sorted(per.items(), key=lambda kv: -sum(kv[1].values())):
        lines.append(f"{thread}: {100 * sum(cats.values()) / total:.1f} % of the samples")
        for cat, n in sorted(cats.items(), key=lambda kv: -kv[1]):
            lines.append(f"    {100 * n / total:5.1f} %  {cat}")
    return "\n".join(lines)


if __name__ == "__main__":
    role = sys.argv[1]
    if role == "breakdown":
        print(breakdown(sys.argv[2]))
    else:
        {"echo": run_echo, "service_echo": run_service_echo, "publisher": run_publisher,
         "listener": run_listener, "caller": run_caller}[role]()
