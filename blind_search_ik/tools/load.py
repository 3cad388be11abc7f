"""``blind-search-ik load``: stream targets at a node at a high rate and report how it copes.

A client in this process publishes PoseStamped targets at ``--rate`` Hz for
``--duration`` seconds at a node started as a separate process (the
``blind_search_ik_node`` console script with ``robot:=ur5`` and
``velocity_limit_scale:=0.0``, own ROS domain: the load measures the IK, so
every answer goes out as one command instead of capped steps). Every
target lies on a circle, so FK of each setpoint tells which target it
answers. Reported: targets sent, setpoints and flags received, latency from
a target to the setpoint that answers it (percentiles), how many targets
behind the newest the answered one was (newest-wins), the node's RSS over
time (after a warm-up) and its CPU use, and with ``--ik-result`` the
``ik_result`` messages by code (one per target the node took). Nothing here
is asserted: it is a measurement.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time

import numpy as np


def _rss_kib(pid: int) -> int:
    with open(f"/proc/{pid}/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return -1


def _circle(count: int, radius: float):
    """``count`` tool-down poses on the demo's circle in front of the ur5."""
    from ..core.kinematics import make_transform
    from ..core.robots import TOOL_DOWN

    phases = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
    pts = np.array([0.45, 0.1, 0.35]) + radius * np.stack(
        [np.cos(phases), np.sin(phases), np.zeros_like(phases)], 1)
    return [make_transform(TOOL_DOWN, p) for p in pts], pts


def _start_node(domain: int):
    exe = os.path.join(os.path.dirname(sys.executable), "blind_search_ik_node")
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    env.setdefault("ROS_LOG_DIR", "/tmp/blind_search_ik_logs")
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    from .demo import HOME

    # Caps off: each answer is one command, so FK of a setpoint tells its target. Never on
    # hardware: with the caps off a far solution is one unbounded jump.
    cmd = [exe, "--ros-args", "-p", "robot:=ur5", "-p", "mode:=direct", "-p",
           "velocity_limit_scale:=0.0", "-p", f"initial_positions:={list(HOME)}"]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _cpu_s(pid: int) -> float:
    """CPU time [s] (user + system, all threads) of a process so far."""
    with open(f"/proc/{pid}/stat", encoding="ascii") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def run(rate: float, duration: float, domain: int, radius: float,
        ik_result: bool = False) -> dict:
    """Run the load and return the measured figures (with ``ik_result``, also subscribe
    to the node's ik_result and count its messages by code)."""
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool

    from ..ros import conversions as conv
    from ..ros.spinning import close
    from ..core.robots import load_robot

    chain, _ = load_robot("ur5")
    poses, pts = _circle(4000, radius)
    proc = _start_node(domain)
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node("blind_search_ik_load", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    sent_at, sent_ns, answers, flags, rss = [], [], [], [0, 0], []
    clock = node.get_clock()

    def on_setpoint(msg):  # as little work as possible: the client must keep up
        answers.append((time.perf_counter(), msg.header.stamp.sec * 10 ** 9
                        + msg.header.stamp.nanosec, tuple(msg.position), len(sent_at)))

    def on_flag(msg):
        flags[int(msg.data)] += 1

    pub = node.create_publisher(PoseStamped, "target_pose", 10)
    node.create_subscription(JointState, "joint_setpoints", on_setpoint, 100)
    node.create_subscription(Bool, "ik_error", on_flag, 100)
    results = None
    if ik_result:
        from ..app.outcomes import CODE_NAMES
        from ..ros.service import load_interfaces

        result_type, why = load_interfaces()
        if result_type is None:
            raise RuntimeError(f"--ik-result: the interface package does not import ({why})")
        results = {}

        def on_result(msg):
            name = CODE_NAMES.get(msg.error_code, str(msg.error_code))
            results[name] = results.get(name, 0) + 1

        node.create_subscription(result_type, "ik_result", on_result, 1000)
    try:
        deadline = time.perf_counter() + 20.0  # discovery: wait for the node to answer
        while not answers and time.perf_counter() < deadline:
            pub.publish(conv.pose_stamped(poses[0], "", node.get_clock().now().to_msg()))
            ex.spin_once(timeout_sec=0.1)
        if not answers:
            raise RuntimeError("the node did not answer within 20 s")
        answers.clear()
        if results is not None:
            ex.spin_once(timeout_sec=0.5)
            results.clear()
        cpu0, start = _cpu_s(proc.pid), time.perf_counter()
        period, k, next_rss = 1.0 / rate, 0, start
        while (now := time.perf_counter()) < start + duration:
            while start + k * period <= now:
                stamp = clock.now()
                pub.publish(conv.pose_stamped(poses[k % len(poses)], "", stamp.to_msg()))
                sent_at.append(time.perf_counter())
                sent_ns.append(stamp.nanoseconds)
                k += 1
            if now >= next_rss:
                rss.append((now - start, _rss_kib(proc.pid)))
                next_rss += 1.0
            ex.spin_once(timeout_sec=0.0005)
        node_cpu = 100.0 * (_cpu_s(proc.pid) - cpu0) / (time.perf_counter() - start)
        end = time.perf_counter() + 2.0
        while time.perf_counter() < end:
            ex.spin_once(timeout_sec=0.01)
    finally:
        close([node], ctx, executor=ex)
        proc.terminate()
        proc.wait(timeout=10)
    figures = _figures(chain, pts, sent_at, sent_ns, answers, flags, rss, duration, rate)
    figures["node_cpu_pct_of_one_core"] = node_cpu
    if results is not None:
        figures["ik_results"] = dict(results, total=sum(results.values()))
    return figures


def _figures(chain, pts, sent_at, sent_ns, answers, flags, rss, duration, rate) -> dict:
    """Latency from the node's own setpoint stamp (when it published; no delay of this
    client's in it) and, for comparison, from this client's receipt of the setpoint."""
    lat, lat_recv, behind, behind_recv = [], [], [], []
    sent_ns = np.asarray(sent_ns)
    for t_recv, sp_ns, q, n_recv in answers:
        n_pub = int(np.searchsorted(sent_ns, sp_ns, side="right"))  # sent before it was published
        p = chain.fk(np.array(q))[:3, 3]
        candidates = np.arange(max(0, n_pub - 3000), n_pub)
        if not len(candidates):
            continue
        idx = candidates[np.argmin(np.linalg.norm(pts[candidates % len(pts)] - p, axis=1))]
        lat.append((sp_ns - sent_ns[idx]) * 1e-9)
        lat_recv.append(t_recv - sent_at[idx])
        behind.append(n_pub - 1 - idx)
        behind_recv.append(n_recv - 1 - idx)
    warm = [r for t, r in rss if t >= min(10.0, duration / 3)]
    pct = (lambda a, q: float(np.percentile(a, q)) if len(a) else float("nan"))
    return {
        "rate_hz": rate, "duration_s": duration, "targets_sent": len(sent_at),
        "setpoints": len(answers), "flags_false": flags[0], "flags_true": flags[1],
        "latency_ms": {q: 1e3 * pct(lat, q) for q in (50, 90, 99, 100)},
        "latency_at_client_ms": {q: 1e3 * pct(lat_recv, q) for q in (50, 90, 99, 100)},
        "targets_behind_newest": {q: pct(behind, q) for q in (50, 99, 100)},
        "targets_behind_newest_at_client": {q: pct(behind_recv, q) for q in (50, 99, 100)},
        "rss_kib_after_warmup": (min(warm), max(warm)) if warm else None,
        "rss_growth_pct": 100.0 * (max(warm) - min(warm)) / min(warm) if warm else None,
        "machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cores, "
                   f"Python {platform.python_version()}",
    }


def main(argv=None) -> int:
    """Entry point of ``blind-search-ik load``."""
    parser = argparse.ArgumentParser(prog="blind-search-ik load",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--rate", type=float, default=1000.0, help="targets per second [Hz]")
    parser.add_argument("--duration", type=float, default=60.0, help="length of the run [s]")
    parser.add_argument("--radius", type=float, default=0.1, help="circle radius [m]")
    parser.add_argument("--domain", type=int, default=(os.getpid() % 100) + 100,
                        help="ROS domain id for this run")
    parser.add_argument("--ik-result", action="store_true",
                        help="also subscribe to ik_result and count its messages by code "
                        "(the node builds them only while someone listens)")
    args = parser.parse_args(argv)
    figures = run(args.rate, args.duration, args.domain, args.radius, args.ik_result)
    for key, value in figures.items():
        print(f"{key}: {value}")
    return 0
