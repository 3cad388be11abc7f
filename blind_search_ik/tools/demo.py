"""``blind-search-ik demo``: the node on the bundled ur5, a mock controller and a client, in
one process.

The node is started with ``robot: ur5`` (it has no default robot) and drives a mock
joint_trajectory_controller (``ros.mock_controller``: Jazzy's acceptance rules, executed
as JTC samples them) with ``command_out_type: trajectory``; the controller's
``joint_states`` are the node's measured joints (``use_joint_states: auto``), as on a
real arm. ``--controller multi_array`` uses a forward_position_controller instead. The
client streams a circle of targets with the tool pointing down (reachable for ur5) and
one target out of reach, one target at a time: it sends a target, waits for its error
flag, checks where the controller brought the arm with forward kinematics, and prints
the joints as they arrive; the reason of a raised flag comes from the node's log on
``/rosout``. At the end it prints a summary (targets sent and solved, worst errors, the
controller's rejections, percentiles of the time from a target to its flag). Exit
status 0 when every reachable target was reached within tolerance, the unreachable one
was flagged with no motion, and the controller rejected nothing; 1 otherwise.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time

import numpy as np

from ..core import kinematics as kin
from ..core.pose_error import orientation_error
from ..core.robots import ROBOTS, TOOL_DOWN, load_robot

ROBOT = "ur5"  # passed to the node explicitly: it has no default robot

# ur5 "home": elbow up, tool pointing down (a good start, away from the
# stretched-out singular mid-limit pose).
HOME = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]


def trajectory(points: int, radius: float, center=(0.45, 0.1, 0.35)) -> list:
    """Targets ``(T (4, 4), reachable)``: a horizontal circle, tool down, then one far point."""
    out = []
    for i in range(points + 1):  # back to the start
        a = 2 * np.pi * i / points
        xyz = np.asarray(center) + radius * np.array([np.cos(a), np.sin(a), 0.0])
        out.append((kin.make_transform(TOOL_DOWN, xyz), True))
    out.append((kin.make_transform(TOOL_DOWN, [1.6, 0.0, 0.3]), False))
    return out


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="blind-search-ik demo", description="Start the IK node on "
                                "the bundled ur5 and a client that streams targets to it.")
    p.add_argument("--mode", choices=("direct", "servo"), default="direct",
                   help="node mode (servo streams velocity-limited steps)")
    p.add_argument("--controller", choices=("trajectory", "multi_array"), default="trajectory",
                   help="the mock controller: joint_trajectory_controller (trajectory) or "
                   "forward_position_controller (multi_array)")
    p.add_argument("--points", type=int, default=16, help="targets on the circle")
    p.add_argument("--radius", type=float, default=0.1, help="circle radius [m]")
    p.add_argument("--rate", type=float, default=10.0,
                   help="most targets per second sent [Hz]")
    p.add_argument("--timeout", type=float, default=15.0,
                   help="wait at most this long for one target's flag [s]")
    p.add_argument("--domain-id", type=int, help="ROS domain id (default: ROS_DOMAIN_ID)")
    p.add_argument("--quiet", action="store_true", help="print only one line per target")
    return p


class _Client:
    """Publishes targets, records setpoints, flags and the node's warnings (thread-safe)."""

    def __init__(self, node, namespace: str, quiet: bool, states_topic: str = "joint_states"):
        from geometry_msgs.msg import PoseStamped
        from rcl_interfaces.msg import Log
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Bool

        self.node, self.quiet, self.lock = node, quiet, threading.Condition()
        self.setpoints, self.flags, self.warnings = [], [], []
        self.logger = f"{namespace.strip('/').replace('/', '.')}.blind_search_ik"
        self.pub = node.create_publisher(PoseStamped, f"{namespace}/target_pose", 10)
        self.subs = [
            node.create_subscription(JointState, f"{namespace}/{states_topic}", self._on_sp, 100),
            node.create_subscription(Bool, f"{namespace}/ik_error", self._on_flag, 10)]
        self.log_sub = node.create_subscription(Log, "/rosout", self._on_log, 100)

    def connected(self) -> bool:
        """True once the node gets the targets and the client gets all of the node's outputs."""
        return bool(self.pub.get_subscription_count()) and all(
            s.get_publisher_count() for s in self.subs + [self.log_sub])

    def _on_sp(self, msg):
        with self.lock:
            q = np.array(msg.position)
            if self.setpoints and np.array_equal(q, self.setpoints[-1]):
                return  # the controller holds: nothing new to print
            self.setpoints.append(q)
            if not self.quiet:
                print(f"    setpoint {len(self.setpoints):4d}: "
                      f"{np.array2string(self.setpoints[-1], precision=4)}", flush=True)
            self.lock.notify_all()

    def _on_flag(self, msg):
        with self.lock:
            self.flags.append(bool(msg.data))
            self.lock.notify_all()

    def _on_log(self, msg):
        """The node's warnings (a raised flag's reason is logged as one)."""
        if msg.name == self.logger and msg.level >= 30:  # WARN
            with self.lock:
                self.warnings.append(msg.msg)
                self.lock.notify_all()

    def wait(self, predicate, timeout: float) -> bool:
        with self.lock:
            return self.lock.wait_for(predicate, timeout)


def _percentiles(times) -> str:
    if not times:
        return "none"
    p = np.percentile(np.array(times) * 1e3, [50, 90, 100])
    return f"p50 {p[0]:.1f} ms, p90 {p[1]:.1f} ms, max {p[2]:.1f} ms"


def main(argv=None) -> int:
    """Entry point of ``blind-search-ik demo``; returns the exit status."""
    args = _parser().parse_args(argv)
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from ..ros.conversions import pose_stamped
    from ..ros.mock_controller import DEFAULT_NAMES, MockControllerNode
    from ..ros.node import BlindSearchIkNode
    from ..ros.spinning import SpinThread, close

    chain, _ = load_robot(ROBOT)
    spec = ROBOTS[ROBOT]
    namespace = f"/blind_search_ik_demo_{os.getpid()}"
    rclpy.init(domain_id=args.domain_id)
    controller = MockControllerNode(args.controller, chain.joint_names, HOME, update_rate=250.0,
                                    namespace=namespace)
    suffix = "joint_trajectory" if args.controller == "trajectory" else "commands"
    ik = BlindSearchIkNode(namespace=namespace, parameter_overrides=[
        Parameter("robot", value=ROBOT), Parameter("mode", value=args.mode),
        Parameter("command_out_type", value=args.controller),
        Parameter("command_out_topic", value=f"{DEFAULT_NAMES[args.controller]}/{suffix}"),
        Parameter("initial_positions", value=HOME)])
    client_node = rclpy.create_node(f"blind_search_ik_demo_client_{os.getpid()}")
    client = _Client(client_node, namespace, args.quiet)
    executor = SingleThreadedExecutor()  # one target at a time: the client only waits
    for node in (controller, ik, client_node):
        executor.add_node(node)
    spinner = SpinThread(executor).start()
    etol, otol = ik.ik.config.etol, ik.ik.config.orientation_tolerance
    problems, worst_p, worst_o, solved, times = [], 0.0, 0.0, 0, []
    targets = trajectory(args.points, args.radius)
    try:
        deadline = time.monotonic() + 15.0
        while not (client.connected() and ik.ik.measured is not None):  # joint_states too
            if time.monotonic() > deadline:
                print("demo: the client and the node did not connect", file=sys.stderr)
                return 1
            time.sleep(0.02)
        print(f"demo: {len(targets)} targets for {ROBOT} ({spec.base_link} -> "
              f"{spec.tip_link}), mode {args.mode}", flush=True)
        for i, (T, reachable) in enumerate(targets):
            started = time.monotonic()
            n_sp, n_flags, n_warn = len(client.setpoints), len(client.flags), len(client.warnings)
            msg = pose_stamped(T, spec.base_link, client_node.get_clock().now().to_msg())
            client.pub.publish(msg)
            got = client.wait(lambda: len(client.flags) > n_flags, args.timeout)
            flag = client.flags[n_flags] if len(client.flags) > n_flags else None
            label = f"target {i + 1:2d}/{len(targets)} xyz {np.round(T[:3, 3], 3)}"
            if not got:
                problems.append(f"{label}: no error flag within {args.timeout} s")
                print(f"{label} -> no answer", flush=True)
                continue
            times.append(time.monotonic() - started)
            if flag:  # the reason is in the node's log (the flag can overtake it)
                client.wait(lambda: len(client.warnings) > n_warn, args.timeout)
                with client.lock:
                    reason = client.warnings[-1].split(": ", 1)[-1] if len(
                        client.warnings) > n_warn else "?"
                print(f"{label} -> error flag: {reason}", flush=True)
                if reachable:
                    problems.append(f"{label}: reachable but flagged ({reason})")
                elif len(client.setpoints) > n_sp:
                    problems.append(f"{label}: flagged but the arm moved")
                continue
            if not reachable:
                problems.append(f"{label}: out of reach but not flagged")
                continue

            def tip_error():
                T_tip = chain.fk(client.setpoints[-1])
                return (float(np.linalg.norm(T_tip[:3, 3] - T[:3, 3])),
                        float(orientation_error(T_tip[None], T)[0]))

            def arrived():  # the flag can overtake the last setpoint (another topic)
                if len(client.setpoints) <= n_sp:
                    return False
                p, o = tip_error()
                return p <= etol * (1 + 1e-6) and o <= otol * (1 + 1e-6)

            def at_rest():  # the controller has played the motion out, and the client saw it
                now = controller.get_clock().now().nanoseconds * 1e-9
                q, v, _ = controller.model.state(now)
                return arrived() and not np.any(v) and np.array_equal(client.setpoints[-1], q)

            client.wait(at_rest, args.timeout)
            if len(client.setpoints) <= n_sp:
                problems.append(f"{label}: solved but the arm did not move")
                continue
            with client.lock:
                p_err, o_err = tip_error()
                count = len(client.setpoints) - n_sp
            worst_p, worst_o, solved = max(worst_p, p_err), max(worst_o, o_err), solved + 1
            if p_err > etol * (1 + 1e-6) or o_err > otol * (1 + 1e-6):
                problems.append(f"{label}: the arm misses by {p_err:.3g} m, {o_err:.3g} rad")
            print(f"{label} -> solved, {count} joint_states on the way, error {p_err:.2e} m "
                  f"{o_err:.2e} rad, flag after {times[-1] * 1e3:.1f} ms", flush=True)
            time.sleep(max(0.0, 1.0 / args.rate - (time.monotonic() - started)))
    finally:
        # Stop and join the spin thread before the nodes and the context go (see ros.spinning).
        close([ik, controller, client_node], spinner=spinner)
    if controller.rejections:
        problems.append(f"the controller rejected {len(controller.rejections)} messages, first: "
                        f"{controller.rejections[0]}")
    reachable = sum(r for _, r in targets)
    print(f"\nsummary: {len(targets)} targets sent, {solved} solved of {reachable} reachable, "
          f"{len(targets) - reachable} out of reach")
    print(f"  worst errors (forward kinematics of where the controller stopped): {worst_p:.3g} "
          f"m, {worst_o:.3g} rad (tolerances {etol:g} m, {otol:g} rad)")
    print(f"  controller ({args.controller}): {len(controller.accepted)} messages accepted, "
          f"{len(controller.rejections)} rejected")
    print(f"  time from a target to its flag: {_percentiles(times)}")
    for p in problems:
        print(f"  PROBLEM: {p}")
    print("demo: OK" if not problems else "demo: FAILED")
    return 0 if not problems else 1


if __name__ == "__main__":
    sys.exit(main())
