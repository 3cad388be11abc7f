"""``blind-search-ik load``: mixed load across processes at a node, with pass marks.

The node (``blind_search_ik_node``, ``robot:=ur5``, direct mode,
``command_out_type:=none``: pure IK, answers on ``ik_result`` and the flag only, so the
load measures the IK) runs as a separate process on a domain of its own. Around it,
each in a process of its own (:mod:`.load_roles`): a publisher of targets at
``--rate`` Hz, a listener of ``ik_result`` and ``ik_error``, and a
``compute_ik`` caller at ``--call-rate`` Hz; this process changes a harmless
search parameter (``cmax``, 150 <-> 151) with ``set_parameters`` every
``--param-period`` s, reads the node's RSS every second, and ``--kills`` times
SIGKILLs the caller while one of its calls is in flight and starts a new one.

Latency of a target: from its own header stamp (the wall clock when it was
sent) to the receipt of its ``ik_result`` (same clock). Of a call: from
sending it to its answer. Pass marks (the exit status is 1 if one
fails): the node never dies and ends cleanly on SIGTERM, its RSS at the end is
within 10 % of the start, p99 of targets and of calls below 20 ms, every 10 s
window has target answers and call answers, and every parameter change is
accepted.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import signal
import subprocess
import sys
import tempfile
import threading
import time

from .load_report import (WINDOW, format_report, pass_marks, rss_kib, summarise)

PARAM, PARAM_VALUES = "cmax", (150, 151)


def _env(domain: int) -> dict:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    env.setdefault("ROS_LOG_DIR", os.path.join(tempfile.gettempdir(), "blind_search_ik_logs"))
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    return env


def _start_node(env: dict, log, executor: str = "node"):
    """The node process; its stderr goes to the file ``log`` (a pipe read only at the end
    would fill and block the node's logging)."""
    from .demo import HOME

    exe = os.path.join(os.path.dirname(sys.executable), "blind_search_ik_node")
    cmd = [exe] if executor == "node" else [  # for comparison: one of rclpy's executors
        sys.executable, "-m", "blind_search_ik.tools.load_roles", "node", executor]
    # Pure IK: answers on ik_result and ik_error, no commands.
    cmd += ["--ros-args", "-p", "robot:=ur5", "-p", "mode:=direct", "-p",
            "command_out_type:=none", "-p", f"initial_positions:={list(HOME)}"]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=log, text=True)


def _role(env: dict, tmp: str, *args, stdout=subprocess.DEVNULL):
    """A load role (:mod:`.load_roles`) in a process of its own. Its stderr goes to a file in
    ``tmp``, never to this process's: a role left running can't hold the pipe of whoever runs
    this tool open."""
    with open(os.path.join(tmp, f"{args[0]}_{time.monotonic_ns()}_stderr.log"), "w",
              encoding="utf-8") as log:
        return subprocess.Popen([sys.executable, "-m", "blind_search_ik.tools.load_roles",
                                 *args], env=env, stdout=stdout, stderr=log, text=True,
                                bufsize=1)


def _first_answer(listener, limit: float) -> bool:
    """Wait up to ``limit`` [s] for the listener role's ``first`` line (its first ik_result):
    a sign that the targets reach the node and its answers come back, whatever discovery
    takes under the machine's load; False if it ended or the time ran out."""
    got = threading.Event()

    def read():
        for line in listener.stdout:
            if line.strip() == "first":
                got.set()
        # the role's other output, if any, is read to its end, so it never blocks on a pipe

    threading.Thread(target=read, daemon=True).start()
    return got.wait(limit)


def _end(proc, sig=signal.SIGINT, limit: float = 30.0) -> int:
    """Send ``sig``, wait up to ``limit`` [s] for the process to end, then SIGKILL it; its
    exit code (never raises: every process ends, whatever the load)."""
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(limit)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


class Caller:
    """The compute_ik caller process, its lines read on a thread (sent and answered calls)."""

    def __init__(self, env: dict, tmp: str, rate: float, first: int = 0):
        self.sent, self.done, self.in_flight = {}, {}, None
        self.proc = _role(env, tmp, "calls", "--rate", str(rate), "--first", str(first),
                          stdout=subprocess.PIPE)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            parts = line.split()
            if len(parts) >= 3 and parts[0] == "S":
                self.sent[int(parts[1])] = int(parts[2])
                self.in_flight = int(parts[1])
            elif len(parts) == 5 and parts[0] == "D":
                self.done[int(parts[1])] = (int(parts[2]), int(parts[3]), float(parts[4]))
                self.in_flight = None

    def kill_mid_call(self, limit: float = 10.0):
        """SIGKILL while a call is in flight; returns ``(call number, time [ns])`` or None."""
        end = time.monotonic() + limit
        while time.monotonic() < end:
            k = self.in_flight
            if k is not None and k not in self.done:
                self.proc.send_signal(signal.SIGKILL)
                t = time.time_ns()
                self.proc.wait()
                self._reader.join(2.0)
                return (k, t) if k not in self.done else None
            time.sleep(0.0002)
        return None

    def stop(self) -> int:
        code = _end(self.proc)
        self._reader.join(2.0)
        return code


def _parameter_changer(domain: int, node_name: str = "/blind_search_ik"):
    """``(change(value) -> (accepted, seconds), close())`` on a client node of this process."""
    import rclpy
    from rcl_interfaces.srv import SetParameters
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from ..ros.spinning import close as close_ros

    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node("blind_search_ik_load", context=ctx)
    client = node.create_client(SetParameters, f"{node_name}/set_parameters")
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)

    def change(value, limit: float = 10.0):
        t0 = time.perf_counter()
        param = Parameter(PARAM, value=value).to_parameter_msg()
        request = SetParameters.Request(parameters=[param])
        future = client.call_async(request)
        while not future.done() and time.perf_counter() - t0 < limit:
            ex.spin_once(timeout_sec=0.05)
        ok = future.done() and all(r.successful for r in future.result().results)
        return ok, time.perf_counter() - t0

    def wait_ready(limit: float = 20.0) -> bool:
        end = time.perf_counter() + limit
        while not client.service_is_ready() and time.perf_counter() < end:
            ex.spin_once(timeout_sec=0.1)
        return client.service_is_ready()

    return change, wait_ready, lambda: close_ros([node], ctx, executor=ex)


def run(args) -> dict:
    """Run the mixed load and return the raw measurements (see :func:`load_report.summarise`)."""
    env, tmp = _env(args.domain), tempfile.mkdtemp(prefix="bsik_load_")
    info = {"host": f"{platform.node()} {platform.machine()}, {os.cpu_count()} cores, "
                    f"Python {platform.python_version()}",
            "started_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
            "loadavg_start": os.getloadavg(), "duration_s": args.duration,
            "rate_hz": args.rate, "call_rate_hz": args.call_rate,
            "node_executor": args.node_executor}
    node_log = open(os.path.join(tmp, "node_stderr.log"), "w+", encoding="utf-8")
    node = _start_node(env, node_log, args.node_executor)
    change, wait_ready, close_ros = _parameter_changer(args.domain)
    listener = _role(env, tmp, "results", os.path.join(tmp, "results.npz"),
                     stdout=subprocess.PIPE)
    callers, kills, params, rss = [], [], [], []
    publisher = None
    try:
        if not wait_ready():
            raise RuntimeError("the node's parameter service did not appear within 20 s")
        publisher = _role(env, tmp, "targets", os.path.join(tmp, "targets.npy"), "--rate",
                          str(args.rate))
        callers.append(Caller(env, tmp, args.call_rate))
        if not _first_answer(listener, args.ready_timeout):
            raise RuntimeError(f"no ik_result reached the listener within {args.ready_timeout:g}"
                               f" s of the first target (discovery, or the node is not up)")
        time.sleep(args.warmup)  # the first solves (numba), under the same load
        rss.append((0.0, rss_kib(node.pid)))
        start = time.monotonic()
        info["start_ns"] = time.time_ns()
        kill_at = [start + args.duration * (i + 1) / (args.kills + 1) for i in range(args.kills)]
        next_param, next_rss, i = start + args.param_period, start + 1.0, 0
        while (now := time.monotonic()) < start + args.duration and node.poll() is None:
            if kill_at and now >= kill_at[0]:
                kill_at.pop(0)
                kills.append(callers[-1].kill_mid_call())
                first = max(callers[-1].sent, default=-1) + 1
                callers.append(Caller(env, tmp, args.call_rate, first=first))
            if now >= next_param:
                i += 1
                params.append((time.time_ns(), *change(PARAM_VALUES[i % 2])))
                next_param += args.param_period
            if now >= next_rss:
                rss.append((now - start, rss_kib(node.pid)))
                next_rss += 1.0
            time.sleep(0.01)
        info["end_ns"] = time.time_ns()
        info["node_alive_at_end"] = node.poll() is None
        rss.append((time.monotonic() - start, rss_kib(node.pid)))
    finally:
        _end_all(info, node, node_log, publisher, callers, listener, close_ros)
    return {"info": info, "tmp": tmp, "callers": [(c.sent, c.done) for c in callers],
            "kills": kills, "params": params, "rss": rss}


def _end_all(info, node, node_log, publisher, callers, listener, close_ros) -> None:
    """End every process of the run, each within a bound: the publisher and the callers, then
    (the last answers on their way) the listener, then the node with SIGTERM; their exit codes
    and the node's tracebacks go into ``info``."""
    codes = {"targets": None if publisher is None else _end(publisher)}
    codes["calls"] = [caller.stop() for caller in callers]
    time.sleep(1.0)  # the last answers on their way
    codes["results"] = _end(listener)
    close_ros()
    info["node_exit_code"] = _end(node, signal.SIGTERM, 10.0)
    node_log.seek(0)
    info["node_stderr_tracebacks"] = node_log.read().count("Traceback")
    node_log.close()
    info["role_exit_codes"] = codes
    info["loadavg_end"] = os.getloadavg()


def main(argv=None) -> int:
    """Entry point of ``blind-search-ik load``; exit status 1 when a pass mark fails."""
    parser = argparse.ArgumentParser(prog="blind-search-ik load",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--rate", type=float, default=1000.0, help="targets per second [Hz]")
    parser.add_argument("--call-rate", type=float, default=100.0,
                        help="compute_ik calls per second [Hz]")
    parser.add_argument("--param-period", type=float, default=1.0,
                        help="seconds between parameter changes [s]")
    parser.add_argument("--duration", type=float, default=60.0, help="length of the run [s]")
    parser.add_argument("--kills", type=int, default=1,
                        help="how many times the caller is SIGKILLed mid-call and restarted "
                        "(evenly spread over the run)")
    parser.add_argument("--ready-timeout", type=float, default=120.0,
                        help="longest wait for the first answer to reach the listener before "
                             "the warm-up [s]")
    parser.add_argument("--warmup", type=float, default=10.0,
                        help="seconds of load before the measurement starts, once the first "
                        "answer has come back [s] (the first solves; not counted)")
    parser.add_argument("--domain", type=int, default=(os.getpid() % 100) + 100,
                        help="ROS domain id for this run")
    parser.add_argument("--node-executor", choices=("node", "multi", "single"), default="node",
                        help="node: blind_search_ik_node as shipped (its GroupExecutor); for "
                        "comparison, the node on rclpy's MultiThreadedExecutor (4 threads) or "
                        "SingleThreadedExecutor (solves then hold up everything else)")
    args = parser.parse_args(argv)
    raw = run(args)
    with open(os.path.join(raw["tmp"], "raw.json"), "w", encoding="utf-8") as f:
        json.dump({k: v for k, v in raw.items() if k != "callers"} | {"callers": [
            (list(s.items()), list(d.items())) for s, d in raw["callers"]]}, f)
    figures = summarise(raw)
    figures["raw_data"] = raw["tmp"]
    failed = pass_marks(figures)
    print(format_report(figures, failed))
    return 1 if failed else 0


__all__ = ["main", "run", "WINDOW"]
