"""Start-up of ``blind_search_ik_node``: process start to its first answer, with and without
the warmed numba cache.

Usage (the project's .venv, after ``scripts/setup.sh``; no peers needed)::

    .venv/bin/python bench/startup.py                      # 3 runs warm, 3 cold, ur5
    .venv/bin/python bench/startup.py --runs 5 --robot panda
    .venv/bin/python bench/startup.py --modes warm --debug-cache   # what numba compiles

Each run starts the INSTALLED console script (``.venv/bin/blind_search_ik_node``,
the installed package and its numba cache next to it) with ``robot:=<robot>`` on a
private ROS domain. This process subscribes to ``ik_error``, ``ik_result`` and
``joint_setpoints`` before the node starts; once the node's ``target_pose``
subscription is seen it publishes one reachable target (FK of mid-limits + 0.3 rad
per joint), and times, from just before ``Popen``:

* ``ready``: the node's log line "solver warmed up for robot ... ready" (imports, robot,
  and the solver's kernels compiled or loaded by its warm-up);
* ``matched``: ready, and the node's ``target_pose`` subscription seen (DDS discovery);
  the target is sent then;
* ``first answer``: the first ``ik_result``, ``ik_error`` or setpoint after the target
  was sent (each is also timed on its own); ``target_to_answer`` is the first answer
  after ready, which a warm-up that covers every kernel keeps short in both modes.

Modes: ``warm`` uses the cache that set-up compiled (``NUMBA_CACHE_DIR`` unset);
``cold`` gives the node a fresh, empty ``NUMBA_CACHE_DIR``, so numba compiles every
kernel as on an install that was never warmed. ``--debug-cache`` runs the node
with ``NUMBA_DEBUG_CACHE=1`` and counts the kernels numba compiled ("data saved")
or loaded, before and after the target was sent: after set-up, a warm node must
compile nothing for its first answer.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
READY = "solver warmed up for robot"  # the node's log line once it is ready
NODE = os.path.join(os.path.dirname(sys.executable), "blind_search_ik_node")


class Probe:
    """The client side: subscriptions to the answers and a publisher of targets."""

    def __init__(self, domain: int):
        import rclpy
        from geometry_msgs.msg import PoseStamped
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Bool

        from blind_search_ik.ros.service import load_interfaces

        self.rclpy, self.PoseStamped = rclpy, PoseStamped
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(f"startup_probe_{os.getpid()}", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.times = {}
        result_type, _ = load_interfaces()
        if isinstance(result_type, str) or result_type is None:
            raise SystemExit(f"blind_search_ik_interfaces does not import: {result_type}")
        for topic, kind in (("ik_error", Bool), ("ik_result", result_type),
                            ("joint_setpoints", JointState)):
            self.node.create_subscription(kind, "/" + topic,
                                          lambda _m, t=topic: self._seen(t), 10)
        self.pub = self.node.create_publisher(PoseStamped, "/target_pose", 10)

    def _seen(self, topic):
        self.times.setdefault(topic, time.perf_counter())

    def send(self, T):
        from blind_search_ik.core.kinematics import matrix_to_quat_xyzw

        msg = self.PoseStamped()
        msg.header.frame_id = ""
        p, o = msg.pose.position, msg.pose.orientation
        p.x, p.y, p.z = (float(v) for v in T[:3, 3])
        o.x, o.y, o.z, o.w = (float(v) for v in matrix_to_quat_xyzw(T[:3, :3]))
        self.pub.publish(msg)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.context)


def target_for(robot: str) -> np.ndarray:
    """A reachable target: FK of mid-limits + 0.3 rad (clipped to the limits)."""
    from blind_search_ik.core.robots import load_robot

    chain, _ = load_robot(robot)
    return chain.fk(np.clip(chain.mid + 0.3, chain.lower, chain.upper))


def read_lines(stream, sink):
    for line in stream:
        sink.append((time.perf_counter(), line))


def one_run(robot, mode, domain, debug_cache, timeout=400.0, resend=150.0):
    """Start the node, send one target, return the times [s] from process start.

    The target is sent again (counted in ``resent``) only if no answer came
    ``resend`` s after it: a cold node compiles for tens of seconds on a loaded
    machine, and a newer target would supersede the first.
    """
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONUNBUFFERED="1")
    env.pop("NUMBA_CACHE_DIR", None)
    env.pop("PYTHONPATH", None)  # the installed package, not a working tree
    cache = tempfile.mkdtemp(prefix="bsik_numba_cold_") if mode == "cold" else None
    if cache:
        env["NUMBA_CACHE_DIR"] = cache
    if debug_cache:
        env["NUMBA_DEBUG_CACHE"] = "1"
    T = target_for(robot)
    probe, lines = Probe(domain), []
    out = {"mode": mode, "resent": 0}
    try:
        t0 = time.perf_counter()
        proc = subprocess.Popen([NODE, "--ros-args", "-p", f"robot:={robot}", "--log-level",
                                 "info"], env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)
        threading.Thread(target=read_lines, args=(proc.stdout, lines), daemon=True).start()
        sent = None
        while time.perf_counter() - t0 < timeout and proc.poll() is None:
            probe.executor.spin_once(timeout_sec=0.005)
            now = time.perf_counter()
            ready = next((t for t, ln in list(lines) if READY in ln), None)
            if ready is not None and "ready" not in out:
                out["ready"] = ready - t0
            if sent is None and ready is not None and probe.pub.get_subscription_count() > 0 \
                    and probe.node.count_publishers("/ik_result") > 0:  # ready, discovered
                out["matched"], sent = now - t0, now
                probe.times.clear()  # anything before the target is not its answer
                probe.send(T)
            elif sent is not None and probe.times:
                break
            elif sent is not None and now - sent > resend:  # lost in discovery: once more
                out["resent"] += 1
                sent = now
                probe.send(T)
        for topic, t in probe.times.items():
            out[topic] = t - t0
        out["first_answer"] = min(probe.times.values()) - t0 if probe.times else None
        out["sent"] = (sent - t0) if sent is not None else None
        if out["first_answer"] is not None:
            out["target_to_answer"] = out["first_answer"] - out["sent"]
        out["node_cpu"] = node_cpu(proc.pid)
        proc.terminate()
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    finally:
        probe.close()
        if cache:
            shutil.rmtree(cache, ignore_errors=True)
    if debug_cache:
        out["cache_lines"] = [(t - t0, ln.rstrip()) for t, ln in lines if "[cache]" in ln]
    return out


def node_cpu(pid) -> float | None:
    """User + system CPU time [s] of a live process, from /proc."""
    try:
        with open(f"/proc/{pid}/stat", encoding="utf-8") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


def cache_summary(run) -> str:
    """Kernels numba compiled ("data saved") and loaded, before and after the target."""
    sent = run.get("sent") or 0.0
    counts = {}
    for t, line in run["cache_lines"]:
        kind = "compiled" if "data saved" in line else "loaded" if "data loaded" in line else None
        if kind:
            key = f"{kind} {'after' if t >= sent else 'before'} the target"
            counts[key] = counts.get(key, 0) + 1
    after = [ln for t, ln in run["cache_lines"]  # cold compiles everything: not listed
             if t >= sent and "data saved" in ln and run["mode"] == "warm"]
    text = ", ".join(f"{k}: {v}" for k, v in sorted(counts.items())) or "no [cache] lines"
    return text + "".join(f"\n      {ln}" for ln in after)


def stats(values) -> str:
    v = [x for x in values if x is not None]
    if not v:
        return "-"
    return f"median {np.median(v):.2f} s (range {min(v):.2f}-{max(v):.2f}, {len(v)} runs)"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", default="ur5", help="bundled robot (default ur5)")
    ap.add_argument("--runs", type=int, default=3, help="runs per mode (default 3)")
    ap.add_argument("--modes", default="warm,cold", help="warm, cold or both (default)")
    ap.add_argument("--debug-cache", action="store_true",
                    help="NUMBA_DEBUG_CACHE=1: count kernels compiled before/after the target")
    ap.add_argument("--domain", type=int, default=40 + os.getpid() % 50,
                    help="first ROS domain id (one per run)")
    args = ap.parse_args(argv)
    if not os.path.exists(NODE):
        raise SystemExit(f"{NODE} not found: run with the project's .venv after scripts/setup.sh")
    os.environ.setdefault("HOME", tempfile.gettempdir())
    print(f"machine: {platform.platform()}, {os.cpu_count()} cores, python "
          f"{platform.python_version()}; load average {os.getloadavg()} at start")
    print(f"node: {NODE} robot:={args.robot}; {args.runs} runs per mode; times from just "
          "before Popen")
    results, k = {}, 0
    for run in range(args.runs):
        for mode in [m for m in args.modes.split(",") if m]:  # alternate: load hits both
            r = one_run(args.robot, mode, args.domain + k % 50, args.debug_cache)
            k += 1
            results.setdefault(mode, []).append(r)
            fmt = {key: (f"{v:.2f}" if isinstance(v, float) else v) for key, v in r.items()
                   if key not in ("cache_lines",)}
            print(f"  run {run + 1} {mode}: {fmt}", flush=True)
            if args.debug_cache:
                print("    numba cache: " + cache_summary(r))
    print(f"load average {os.getloadavg()} at end")
    for mode, rs in results.items():
        print(f"{mode}: ready {stats([r.get('ready') for r in rs])}; first answer "
              f"{stats([r['first_answer'] for r in rs])}; target_pose "
              f"matched {stats([r.get('matched') for r in rs])}; ready target sent to the answer "
              f"{stats([r.get('target_to_answer') for r in rs])}; node CPU to the answer "
              f"{stats([r['node_cpu'] for r in rs])}; resent {sum(r['resent'] for r in rs)}")
    missing = [r for rs in results.values() for r in rs if r["first_answer"] is None]
    return 1 if missing else 0


if __name__ == "__main__":
    sys.exit(main())
