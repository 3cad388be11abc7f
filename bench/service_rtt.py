"""Round trip of the ``compute_ik`` service across processes, beside the bare solve time.

Usage (the project's .venv is enough; no peers needed)::

    .venv/bin/python bench/service_rtt.py                  # ur5 and panda, about a minute
    .venv/bin/python bench/service_rtt.py --robots panda --paths 4 --far 50

For each robot it starts ``blind_search_ik_node`` (the console script, this tree's
code, on a multi-threaded executor as shipped) in its own process on a private ROS
domain, and calls its service from this process:

* ``tracking``: joint-space random walks (each target at most 1 mm and 0.5 deg from
  the previous one, ``workloads.tracking_path``), each request seeded by name with the
  previous answer, as a tracking client would;
* ``far``: FK of uniform random joints, empty seed (the node's joints: mid-limits);
* ``refused``: an invalid quaternion, answered with no solve (the service path alone);
* ``get_parameters``: the node's own parameter service (rclpy's floor for a round trip).

Round trip = ``call_async`` to the future done, on this process's executor. The
node's ``solve_time`` (the solver's own wall time) is subtracted per call to give
the overhead; ``bare solve`` re-runs the same solve in this process with no ROS.

Where the overhead goes: the CPU time per call of this client process
(``time.process_time``, all its threads) and of the node process (``/proc/PID/stat``
over each batch, solves included), and the cost of the node's own service code
(request -> snapshot -> answer -> response, without the solve) timed in process.
Whatever is left is waiting: DDS delivery and the scheduler (on a loaded machine,
mostly the scheduler).
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, REPO)
sys.path.insert(0, HERE)

import workloads as wl  # noqa: E402

NODE = os.path.join(os.path.dirname(sys.executable), "blind_search_ik_node")
SERVER_ST = """
import rclpy
from rclpy.executors import SingleThreadedExecutor
from blind_search_ik.ros.node import BlindSearchIkNode
rclpy.init()
node = BlindSearchIkNode()
ex = SingleThreadedExecutor()
ex.add_node(node)
try:
    ex.spin()
except KeyboardInterrupt:
    pass
"""


def pct(values, p):
    return float(np.percentile(np.asarray(values) * 1e3, p)) if len(values) else float("nan")


def start_node(robot, domain, executor):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONPATH=os.pathsep.join([REPO] + [p for p in [os.environ.get("PYTHONPATH")]
                                                   if p]))
    cmd = [NODE] if executor == "multi" else [sys.executable, "-c", SERVER_ST]
    return subprocess.Popen(cmd + ["--ros-args", "-p", f"robot:={robot}", "--log-level",
                                   "warn"], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)


class Client:
    def __init__(self, domain):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.parameter_client import AsyncParameterClient

        from blind_search_ik.ros.service import load_interfaces

        self.rclpy = rclpy
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(f"rtt_client_{os.getpid()}", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        _, self.srv = load_interfaces()
        if isinstance(self.srv, str):
            raise SystemExit(f"blind_search_ik_interfaces does not import: {self.srv}")
        self.client = self.node.create_client(self.srv, "/compute_ik")
        self.params = AsyncParameterClient(self.node, "/blind_search_ik")

    def wait(self, timeout=30.0):
        return (self.client.wait_for_service(timeout_sec=timeout)
                and self.params.wait_for_services(timeout_sec=timeout))

    def _call(self, make_future):
        # spin_once until done, not spin_until_future_complete: in rclpy 7.1.6 the latter
        # adds a done callback on every spin, and repeated calls then feed a storm of
        # wake-up tasks into the next call (ros2/rclpy#1374): ~300 spins and 10-20 ms of
        # CPU per call on this machine.
        c0, t0 = time.process_time(), time.perf_counter()
        future = make_future()
        deadline = t0 + 30.0
        while not future.done() and time.perf_counter() < deadline:
            self.executor.spin_once(timeout_sec=1.0)
        dt, self.last_cpu = time.perf_counter() - t0, time.process_time() - c0
        if not future.done():
            raise RuntimeError("no answer within 30 s")
        return dt, future.result()

    def ask(self, T, seed_names=(), seed=(), quat=None):
        from blind_search_ik.core.kinematics import matrix_to_quat_xyzw

        req = self.srv.Request()
        p, o = req.target.pose.position, req.target.pose.orientation
        p.x, p.y, p.z = (float(v) for v in T[:3, 3])
        o.x, o.y, o.z, o.w = (float(v) for v in (matrix_to_quat_xyzw(T[:3, :3])
                                                 if quat is None else quat))
        req.seed.name = list(seed_names)
        req.seed.position = [float(v) for v in seed]
        return self._call(lambda: self.client.call_async(req))

    def get_parameters(self):
        return self._call(lambda: self.params.get_parameters(["timeout"]))

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.context)


def proc_cpu(pid) -> float:
    """CPU time [s] (user + system, all threads) of a process so far."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def glue_cost(robot, requests, repeat=3):
    """Seconds per request of the node's service code minus the solve, in process."""
    from blind_search_ik import SearchConfig
    from blind_search_ik.app.controller import IkController
    from blind_search_ik.app.query import QueryAnswerer
    from blind_search_ik.app.robot_setup import load_robot_setup
    from blind_search_ik.app.settings import NodeSettings
    from blind_search_ik.ros.service import fill, load_interfaces, query_of

    _, srv = load_interfaces()
    ctl = IkController(load_robot_setup(robot=robot), NodeSettings(), SearchConfig(),
                       lambda *a: None, lambda *a: None, lambda *a: None)
    answerer, out = QueryAnswerer(), []
    for _ in range(repeat):
        for req in requests:
            resp = srv.Response()  # rclpy makes it before the callback
            t0 = time.perf_counter()
            fill(resp, answerer.answer(ctl.snapshot(), query_of(req), ctl.is_current))
            out.append(time.perf_counter() - t0 - resp.solve_time)
    return out


def run_robot(robot, args, domain):
    from blind_search_ik import SearchConfig, load_robot
    from blind_search_ik.app.targets import pose_matrix
    from blind_search_ik.core.kinematics import matrix_to_quat_xyzw
    from blind_search_ik.core.search import BlindSearchSolver

    chain = load_robot(robot)[0]
    names = list(chain.joint_names)
    bare = BlindSearchSolver(chain, SearchConfig())
    rng = np.random.default_rng(args.seed)
    node = start_node(robot, domain, args.executor)
    client = Client(domain)
    rows = {}
    try:
        if not client.wait():
            raise SystemExit(f"no compute_ik from the node within 30 s: {node.poll()}")
        for _ in range(args.warmup):  # numba kernels load in the node on the first solve
            client.ask(chain.fk(chain.mid + 0.1))
            client.get_parameters()

        def record(kind, rtt, resp, T=None, seed=None):
            r = rows.setdefault(kind, dict(rtt=[], solve=[], bare=[], ok=0, n=0, cpu=[],
                                           node_cpu=0.0, requests=[]))
            r["rtt"].append(rtt)
            r["cpu"].append(client.last_cpu)
            r["n"] += 1
            if resp is not None and hasattr(resp, "solve_time"):
                r["solve"].append(resp.solve_time)
                r["ok"] += int(resp.error_code == 1)
                if T is not None:
                    Ts = pose_matrix(T[:3, 3], matrix_to_quat_xyzw(T[:3, :3]))
                    t0 = time.perf_counter()
                    bare.solve(Ts, seed)
                    r["bare"].append(time.perf_counter() - t0)

        def batch(kind, calls):
            """Run ``calls`` (each returns (rtt, resp, T, seed)); node CPU over the batch."""
            c0 = proc_cpu(node.pid)
            done = [call() for call in calls]
            node_cpu = proc_cpu(node.pid) - c0
            for rtt, resp, T, seed in done:
                record(kind, rtt, resp, T, seed)
            rows[kind]["node_cpu"] = node_cpu

        paths = [wl.tracking_path(chain, rng, args.length) for _ in range(args.paths)]
        state = {}

        def tracking_call(q0, T, first):
            def call():
                seed = q0 if first else state["seed"]
                rtt, resp = client.ask(T, names, seed)
                state["seed"] = np.array(resp.solution.position)
                return rtt, resp, T, seed
            return call

        batch("tracking", [tracking_call(q0, T, i == 0) for q0, targets in paths
                           for i, T in enumerate(targets)])
        refused = [paths[0][1][0]] * (args.paths * args.length)
        batch("refused", [lambda T=T: (*client.ask(T, quat=(0.0, 0.0, 0.0, 2.0)), None, None)
                          for T in refused])
        batch("get_parameters", [lambda: (*client.get_parameters(), None, None)
                                 for _ in refused])
        far = wl.far_targets(chain, rng, args.far)
        batch("far", [lambda T=T: (*client.ask(T), T, chain.mid) for T in far])
        # the node's service code without the solve, in process, on the same requests
        from blind_search_ik.core.kinematics import matrix_to_quat_xyzw as quat_of

        def request(T, quat=None, seed=()):
            req = client.srv.Request()
            p, o = req.target.pose.position, req.target.pose.orientation
            p.x, p.y, p.z = (float(v) for v in T[:3, 3])
            o.x, o.y, o.z, o.w = (float(v) for v in (quat_of(T[:3, :3]) if quat is None
                                                     else quat))
            if len(seed):
                req.seed.name, req.seed.position = names, [float(v) for v in seed]
            return req

        rows["tracking"]["glue"] = glue_cost(robot, [request(T, seed=q0) for q0, targets
                                                     in paths[:2] for T in targets[:20]])
        rows["refused"]["glue"] = glue_cost(robot, [request(T, (0.0, 0.0, 0.0, 2.0))
                                                    for T in refused[:40]])
        rows["far"]["glue"] = glue_cost(robot, [request(T) for T in far[:20]], repeat=1)
    finally:
        client.close()
        node.send_signal(2)
        try:
            node.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            node.kill()
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=["ur5", "panda"])
    ap.add_argument("--paths", type=int, default=8, help="tracking paths per robot")
    ap.add_argument("--length", type=int, default=50, help="targets per tracking path")
    ap.add_argument("--far", type=int, default=200, help="far targets per robot")
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--domain", type=int, default=77, help="ROS domain id of the run")
    ap.add_argument("--executor", choices=("multi", "single"), default="multi",
                    help="the node's executor: multi (as shipped) or single (for comparison)")
    args = ap.parse_args(argv)
    print(f"# compute_ik round trip; {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cpus, Python {platform.python_version()}, node executor "
          f"{args.executor}")
    print(f"# load average before: {os.getloadavg()}")
    print("| robot | workload | calls | solved | round trip p50 / p99 [ms] | node solve_time "
          "p50 / p99 [ms] | overhead p50 / p99 [ms] | bare solve p50 / p99 [ms] |")
    print("|---|---|---|---|---|---|---|---|")
    costs = []
    for robot in args.robots:
        rows = run_robot(robot, args, args.domain)
        for kind in ("tracking", "far", "refused", "get_parameters"):
            r = rows.get(kind)
            if r is None:
                continue
            over = [a - b for a, b in zip(r["rtt"], r["solve"])] if r["solve"] else r["rtt"]
            solve = (f"{pct(r['solve'], 50):.3f} / {pct(r['solve'], 99):.3f}" if r["solve"]
                     else "-")
            bare = (f"{pct(r['bare'], 50):.3f} / {pct(r['bare'], 99):.3f}" if r["bare"]
                    else "-")
            solved = f"{r['ok']}" if kind in ("tracking", "far") else "-"
            print(f"| {robot} | {kind} | {r['n']} | {solved} | {pct(r['rtt'], 50):.3f} / "
                  f"{pct(r['rtt'], 99):.3f} | {solve} | {pct(over, 50):.3f} / "
                  f"{pct(over, 99):.3f} | {bare} |", flush=True)
            node_cpu = r["node_cpu"] / r["n"]
            glue = f"{pct(r['glue'], 50):.3f}" if "glue" in r else "-"
            solve = f"{pct(r['solve'], 50):.3f}" if r["solve"] else "-"
            costs.append(f"| {robot} | {kind} | {pct(over, 50):.3f} | {pct(r['cpu'], 50):.3f} "
                         f"| {node_cpu * 1e3:.3f} | {solve} | {glue} |")
    print(f"\n# where the overhead goes (client CPU: p50 per call; node CPU: the batch's mean "
          f"per call, solves included); load average after: {os.getloadavg()}")
    print("| robot | workload | overhead p50 [ms] | client CPU [ms] | node CPU [ms] | of which "
          "solve (wall) p50 [ms] | node's service code w/o solve p50 [ms] |")
    print("|---|---|---|---|---|---|---|")
    print("\n".join(costs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
