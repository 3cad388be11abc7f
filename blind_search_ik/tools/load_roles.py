"""The client processes of ``blind-search-ik load``, one role each (so none slows another).

``python -m blind_search_ik.tools.load_roles ROLE OUT [options]``, on the
domain in ``ROS_DOMAIN_ID``:

* ``targets``: publishes tool-down PoseStamped targets on a circle at
  ``--rate`` Hz, each stamped with the wall clock when it is sent (distinct
  stamps), until SIGINT or SIGTERM; saves the send times [ns] to ``OUT``.
* ``results``: listens to ``ik_result`` (raw: only the stamp and the code are
  read from the CDR bytes) and ``ik_error``; saves ``(target stamp, receipt
  time) [ns]`` and the code of every result, and the flag counts, to ``OUT``.
* ``calls``: calls ``compute_ik`` at ``--rate`` Hz with targets on the same
  circle (97 points; each call seeded with the last answer, as a client
  tracking the circle would) and prints ``S k t_ns`` when call ``k`` is sent
  and ``D k t_ns code solve_time`` when it is answered (line-buffered: the
  parent reads them, and can SIGKILL this process while a call is in flight).

* ``node multi|single --ros-args ...``: the node itself on rclpy's
  MultiThreadedExecutor or SingleThreadedExecutor (``load --node-executor``).

Every time is the wall clock (``time.time_ns``) of one machine, as the stamps are.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import struct
import sys
import time

import numpy as np

CENTRE, RADIUS = (0.45, 0.1, 0.35), 0.1  # [m], in front of the ur5 (the demo's circle)


def circle_poses(count: int, radius: float = RADIUS, phase: float = 0.0):
    """``count`` tool-down ``(4, 4)`` poses on the circle (the first at ``phase`` [rad])."""
    from ..core.kinematics import make_transform
    from ..core.robots import TOOL_DOWN

    phases = phase + np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
    pts = np.array(CENTRE) + radius * np.stack(
        [np.cos(phases), np.sin(phases), np.zeros_like(phases)], 1)
    return [make_transform(TOOL_DOWN, p) for p in pts]


def result_fields(data: bytes) -> tuple:
    """``(stamp [ns], error_code)`` of a serialized IkResult (CDR, little or big endian).

    The layout: 4 bytes of encapsulation, then ``header.stamp`` (int32 sec,
    uint32 nanosec), ``header.frame_id`` (uint32 length with the NUL, the
    bytes), padding to 4, ``error_code`` (int32).
    """
    end = "<" if data[1] == 1 else ">"
    sec, nsec, n = struct.unpack_from(end + "iII", data, 4)
    offset = 16 + n
    offset += (-(offset - 4)) % 4
    (code,) = struct.unpack_from(end + "i", data, offset)
    return sec * 1_000_000_000 + nsec, code


def _context():
    import rclpy

    rclpy.init(args=None)  # SIGINT and SIGTERM shut the default context down
    return rclpy


@contextlib.contextmanager
def _until_shutdown(rclpy):
    """The role's loop: SIGINT ends the run, and so does an error raised because the
    context went down under it (SIGTERM); any other error is raised."""
    try:
        yield
    except KeyboardInterrupt:
        pass
    except Exception:  # noqa: BLE001 - re-raised unless the context is down
        if rclpy.ok():
            raise


def run_targets(out: str, rate: float) -> None:
    """Publish targets at ``rate`` Hz until the context is shut down; save the send times."""
    from geometry_msgs.msg import PoseStamped

    from ..ros.conversions import pose_stamped

    rclpy = _context()
    node = rclpy.create_node("load_targets")
    pub = node.create_publisher(PoseStamped, "target_pose", 10)
    msgs = [pose_stamped(T) for T in circle_poses(4000)]
    sent, period, k = [], 1e9 / rate, 0
    try:
        with _until_shutdown(rclpy):
            while pub.get_subscription_count() == 0 and rclpy.ok():
                time.sleep(0.05)
            start = time.time_ns()
            while rclpy.ok():
                due = start + k * period
                now = time.time_ns()
                if now < due:
                    time.sleep(min(0.0005, (due - now) * 1e-9))
                    continue
                msg = msgs[k % len(msgs)]
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(now, 1_000_000_000)
                pub.publish(msg)
                sent.append(now)
                k += 1
    finally:
        np.save(out, np.asarray(sent, dtype=np.int64))
        node.destroy_node()
        rclpy.try_shutdown()


def run_results(out: str) -> None:
    """Record every ik_result (stamp, receipt, code) and the flags until shut down; print
    ``first`` on stdout when the first ik_result arrives."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile
    from std_msgs.msg import Bool

    from ..ros.service import load_interfaces

    rclpy = _context()
    result_type, why = load_interfaces()
    if result_type is None:
        sys.exit(f"load results: the interface package does not import ({why})")
    node = rclpy.create_node("load_results")
    got, flags = [], [0, 0]

    def on_result(data):
        got.append((*result_fields(data), time.time_ns()))
        if len(got) == 1:  # the tool waits for this line: targets -> node -> answers is live
            print("first", flush=True)

    node.create_subscription(result_type, "ik_result", on_result, QoSProfile(depth=1000),
                             raw=True)
    node.create_subscription(Bool, "ik_error", lambda m: flags.__setitem__(
        int(m.data), flags[int(m.data)] + 1), QoSProfile(depth=1000))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        with _until_shutdown(rclpy):
            while rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
    finally:
        table = np.asarray(got, dtype=np.int64).reshape(-1, 3)  # stamp, code, receipt
        np.savez(out, stamp=table[:, 0], code=table[:, 1], receipt=table[:, 2],
                 flags=np.asarray(flags))
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


def run_calls(rate: float, first: int) -> None:
    """Call compute_ik at ``rate`` Hz (call numbers from ``first``) until shut down."""
    from rclpy.executors import SingleThreadedExecutor

    from ..ros.conversions import pose_stamped
    from ..ros.service import load_interfaces

    rclpy = _context()
    _, srv_type = load_interfaces()
    if isinstance(srv_type, str):
        sys.exit(f"load calls: the interface package does not import ({srv_type})")
    node = rclpy.create_node(f"load_calls_{os.getpid()}")
    client = node.create_client(srv_type, "blind_search_ik/compute_ik")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    poses = circle_poses(97, phase=0.01)
    k, period, seed = first, 1e9 / rate, None
    try:
        with _until_shutdown(rclpy):
            while not client.service_is_ready() and rclpy.ok():
                executor.spin_once(timeout_sec=0.05)
            start = time.time_ns()
            while rclpy.ok():
                due = start + (k - first) * period
                now = time.time_ns()
                if now < due:
                    time.sleep(min(0.002, (due - now) * 1e-9))
                    continue
                request = srv_type.Request()
                request.target = pose_stamped(poses[k % len(poses)])
                if seed is not None:  # a client tracking the circle: seeded with its last answer
                    request.seed = seed
                future = client.call_async(request)
                print(f"S {k} {time.time_ns()}", flush=True)
                while not future.done() and rclpy.ok():
                    executor.spin_once(timeout_sec=0.1)
                if future.done():
                    answer = future.result()
                    print(f"D {k} {time.time_ns()} {answer.error_code} {answer.solve_time}",
                          flush=True)
                    seed = answer.solution if answer.error_code == 1 else None
                k += 1
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


def run_node(executor: str, ros_args: list) -> None:
    """The node on rclpy's ``multi`` (4 threads) or ``single`` executor instead of its own
    (for comparison only), with ``ros_args`` (``--ros-args ...``)."""
    import rclpy
    from rclpy import executors

    from ..ros.node import BlindSearchIkNode

    rclpy.init(args=["load_roles", *ros_args])
    node = BlindSearchIkNode()
    ex = (executors.MultiThreadedExecutor(num_threads=4) if executor == "multi"
          else executors.SingleThreadedExecutor())
    ex.add_node(node)
    try:
        ex.spin()
    except (KeyboardInterrupt, executors.ExternalShutdownException):
        pass
    finally:
        pool = getattr(ex, "_executor", None)
        if pool is not None:
            pool.shutdown(wait=True)
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


def main(argv=None) -> int:
    """Entry point: ``python -m blind_search_ik.tools.load_roles ROLE ...`` (``node multi|single
    --ros-args ...``: the node on one of rclpy's executors)."""
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["node"]:
        run_node(argv[1], argv[2:])
        return 0
    p = argparse.ArgumentParser(prog="load_roles")
    p.add_argument("role", choices=("targets", "results", "calls"))
    p.add_argument("out", nargs="?", default="", help="output file (targets, results)")
    p.add_argument("--rate", type=float, default=1000.0, help="messages or calls per second")
    p.add_argument("--first", type=int, default=0, help="calls: number of the first call")
    args = p.parse_args(argv)
    if args.role == "targets":
        run_targets(args.out, args.rate)
    elif args.role == "results":
        run_results(args.out)
    else:
        run_calls(args.rate, args.first)
    return 0


if __name__ == "__main__":
    sys.exit(main())
