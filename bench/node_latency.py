"""The node's latency against a bare rclpy floor, in one run.

Usage (the project's .venv is enough)::

    .venv/bin/python bench/node_latency.py              # about 3 minutes
    .venv/bin/python bench/node_latency.py --busy       # the same beside two busy loops
    .venv/bin/python bench/node_latency.py --count 500 --rates 250 1000   # a quick look

Every party is a process of its own on a private ROS domain, loopback only
(``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``): this tree's node (``python -c "...node import run; run()"``, not
the installed console script), a bare rclpy topic echo and a bare service echo (the floors,
``latency_roles.py``), a publisher of targets, a listener of answers and a service caller.

1. Floor: PoseStamped to the echo (the node's ``target_pose`` QoS: reliable, depth 100) and
   back, at each ``--rates`` for ``--count`` messages: send stamp -> echo received.
2. The node (ur5, direct, ``command_out_type:=none``) at the same rates, targets on a
   tracking path (FK of a smooth joint walk from the node's initial joints: each within
   0.2 mm of the last, all solvable) with distinct stamps: answered / solved / PREEMPTED
   shares of the targets sent, success latency (a target's stamp -> its own ik_result,
   matched by stamp), its overhead over the floor of the same rate.
3. The node with ``command_out_type:=trajectory`` (``use_joint_states:=false``) at 250 Hz.
4. ``compute_ik``: ``--calls`` back to back, and at 100 Hz beside a 250 Hz target stream,
   each against the service echo under the same conditions.
5. ``get_parameters`` and ``~/stop`` + ``~/start`` pairs while a 1 kHz stream runs (last:
   stop latches).

Pass marks (exit status 1 if one fails): at 250 Hz no target superseded, success p50
within floor p50 + 0.5 ms and p99 within floor p99 + 2 ms; at 1 kHz answered share >= the
echo's delivered share, >= 90 % of the answers solved, p99 within 2x the floor's p99;
compute_ik back to back p50 <= 1.5x the service echo's.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import queue
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
ROLES = os.path.join(HERE, "latency_roles.py")
sys.path.insert(0, HERE)
from latency_roles import ECHO_IN, HOME  # noqa: E402

NODE_CODE = "from blind_search_ik.ros.node import run; run()"
SUCCESS, PREEMPTED = 1, -7


class Role:
    """A role process of ``latency_roles.py``: one command line in, one reply line out."""

    def __init__(self, env, role):
        self.name = role
        self.proc = subprocess.Popen([sys.executable, ROLES, role], env=env, text=True,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=1)
        self.lines = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.put(line.strip())
        self.lines.put(None)

    def send(self, line):
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def reply(self, timeout=60.0):
        try:
            line = self.lines.get(timeout=timeout)
        except queue.Empty:
            raise RuntimeError(f"{self.name}: no reply within {timeout:.0f} s") from None
        if line is None:
            raise RuntimeError(f"{self.name} ended (exit code {self.proc.wait()})")
        return line

    def ask(self, line, timeout=60.0):
        self.send(line)
        return self.reply(timeout)


def stop_process(proc, sig=signal.SIGINT, wait=10.0):
    if proc is None or proc.poll() is not None:
        return None if proc is None else proc.returncode
    if proc.stdin:
        try:
            proc.stdin.close()  # a role ends at EOF
        except OSError:
            pass
    else:
        proc.send_signal(sig)
    try:
        return proc.wait(wait)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.wait()


def proc_cpu(pid) -> float:
    """CPU time [s] (user + system, all threads) of a process so far (0 if it is gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def pct(values, p):
    return float(np.percentile(values, p)) if len(values) else math.nan


def trio(v):
    return f"{pct(v, 50):.2f} / {pct(v, 99):.2f} / {pct(v, 100):.2f}" if len(v) else "-"


class Bench:
    def __init__(self, args, env, tmp):
        self.args, self.env, self.tmp, self.node, self.files = args, env, tmp, None, 0
        self.roles = {r: Role(env, r) for r in ("echo", "service_echo", "listener",
                                                "publisher", "caller")}
        self.next = {ECHO_IN: 0, "/target_pose": 0}  # path index per topic: one smooth walk

    def ready(self):
        for role in self.roles.values():
            if (line := role.reply(120.0)) != "ready":
                raise RuntimeError(f"{role.name}: {line}")

    def start_node(self, out_type):
        cmd = [sys.executable, "-c", NODE_CODE, "--ros-args", "-p", "robot:=ur5", "-p",
               "mode:=direct", "-p", f"command_out_type:={out_type}", "-p",
               f"initial_positions:={[float(v) for v in HOME]}"]
        if out_type != "none":
            cmd += ["-p", "use_joint_states:=false"]
        self.node_log = os.path.join(self.tmp, f"node_{out_type}.log")
        self.node = subprocess.Popen(cmd, env=self.env, stdout=subprocess.DEVNULL,
                                     stderr=open(self.node_log, "w"))
        self.next["/target_pose"] = 0  # the new node starts at HOME: so does the walk

    def log(self):
        with open(self.node_log) as f:
            return f.read()

    def stop_node(self):
        code, self.node = stop_process(self.node), None
        return code, self.log().count("Traceback")

    def _file(self, stem):
        self.files += 1
        return os.path.join(self.tmp, f"{stem}_{self.files}.npy")

    def row(self, topic, rate, count, calls=None, profile=None):
        """Stream ``count`` targets at ``rate`` to ``topic``; beside it ``calls``
        ``(kind, count, rate)``; the answers matched to the stamps sent."""
        listener, pub = self.roles["listener"], self.roles["publisher"]
        listener.ask(f"dump {self._file('drop')}")
        sent_file, first = self._file("sent"), self.next[topic]
        self.next[topic] += count
        spy = self._profile(profile, count / rate)
        pid = self.node.pid if self.node is not None else 0
        cpu0, t0 = proc_cpu(pid), time.monotonic()
        pub.send(f"stream {topic} {rate} {count} {first} {sent_file}")
        calls_out = self._calls_send(*calls) if calls else None
        pub.reply(count / rate * 3 + 60)
        calls_rows = self._calls_reply(calls_out, calls) if calls else None
        sent = np.load(sent_file)
        last, stable = -1, time.monotonic()
        end = time.monotonic() + 10.0
        while time.monotonic() < end:  # the last answers on their way (bounded)
            n = int(listener.ask("count"))
            if n >= len(sent) or time.monotonic() - stable > 1.0:
                break
            if n != last:
                last, stable = n, time.monotonic()
            time.sleep(0.02)
        cpu, wall = proc_cpu(pid) - cpu0, time.monotonic() - t0
        table_file = self._file("got")
        listener.ask(f"dump {table_file}")
        if spy is not None:
            spy.wait(60)
        got = np.load(table_file)
        pos = np.minimum(np.searchsorted(sent, got[:, 0]), len(sent) - 1)
        mine = got[sent[pos] == got[:, 0]] if len(sent) else got[:0]
        lat, code = (mine[:, 2] - mine[:, 0]) * 1e-6, mine[:, 1]
        return dict(rate=rate, sent=len(sent), answered=len(mine),
                    solved=int(np.sum(code == SUCCESS)), preempted=int(np.sum(code == PREEMPTED)),
                    lat=lat[code == SUCCESS], cpu=cpu, wall=wall, calls=calls_rows)

    def _calls_send(self, kind, count, rate):
        out = self._file(f"calls_{kind}")
        self.roles["caller"].send(f"call {kind} {count} {rate} {out}")
        return out

    def _calls_reply(self, out, calls):
        kind, count, rate = calls
        self.roles["caller"].reply(count * 10.0 / max(rate, 1.0) + 120)
        return np.load(out)

    def calls(self, kind, count, rate=0.0):
        return self._calls_reply(self._calls_send(kind, count, rate), (kind, count, rate))

    def _profile(self, profile, seconds):
        if profile is None or not self.args.profile:
            return None
        spy = shutil.which("py-spy") or os.path.join(os.path.dirname(sys.executable), "py-spy")
        out = os.path.join(self.args.profile, f"{profile}.raw")
        return subprocess.Popen([spy, "record", "--pid", str(self.node.pid), "--format", "raw",
                                 "-o", out, "-d", str(int(math.ceil(seconds)) + 1),
                                 *self.args.profile_opts.split()],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def warm(self, topic, result_topic):
        for _ in range(600):  # the node's start-up (solver warm-up), bounded
            if self.node.poll() is not None:
                raise RuntimeError(f"the node ended: {self.log()[-2000:]}")
            if topic == ECHO_IN or "ready" in self.log():
                break
            time.sleep(0.1)
        if self.roles["listener"].ask(f"wait {result_topic}") != "ok":
            raise RuntimeError(f"no publisher of {result_topic} within 60 s")
        for _ in range(30):  # discovery and the first solves; 1 s each, bounded
            r = self.row(topic, 50, 50)
            if r["answered"] >= 45:
                return
        raise RuntimeError(f"{topic}: no answers after 30 warm-up rounds")


def stream_line(label, r, floor=None):
    share = lambda n: f"{100.0 * n / r['sent']:.1f}" if r["sent"] else "-"  # noqa: E731
    over = "-"
    if floor is not None and len(r["lat"]) and len(floor["lat"]):
        over = (f"{pct(r['lat'], 50) - pct(floor['lat'], 50):+.2f} / "
                f"{pct(r['lat'], 99) - pct(floor['lat'], 99):+.2f}")
    cpu = (f"{100 * r['cpu'] / r['wall']:.0f} % / {1e6 * r['cpu'] / r['sent']:.0f}"
           if floor is not None else "-")
    return (f"| {label} | {r['rate']:g} | {r['sent']} | {share(r['answered'])} | "
            f"{share(r['solved'])} | {share(r['preempted'])} | {trio(r['lat'])} | {over} | "
            f"{cpu} |")


def call_line(label, c, floor=None):
    ok = c[:, 1] == 1
    rtt, ratio = c[:, 0] * 1e3, "-"
    if floor is not None:
        ratio = f"{pct(rtt, 50) / pct(floor[:, 0] * 1e3, 50):.2f}"
    solve = f"{pct(c[ok, 2] * 1e3, 50):.3f}" if floor is not None and ok.any() else "-"
    return (f"| {label} | {len(c)} | {int(ok.sum())} | {trio(rtt)} | {solve} | {ratio} |")


def run(args, out) -> list:
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONPATH=os.pathsep.join([REPO] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
    tmp = tempfile.mkdtemp(prefix="bsik_latency_")
    env.setdefault("HOME", tmp)
    env.setdefault("ROS_LOG_DIR", os.path.join(tmp, "log"))
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    busy = []
    if args.busy:
        py = shutil.which("python3") or sys.executable
        busy = [subprocess.Popen([py, "-c", "while True: pass"]) for _ in range(2)]
    b = Bench(args, env, tmp)
    marks, n, rates = [], args.count, args.rates
    try:
        b.start_node("none")
        b.ready()
        b.warm(ECHO_IN, "/latency_echo/out")
        b.warm("/target_pose", "/ik_result")
        floors, nodes = {}, {}
        for rate in rates:  # floor and node interleaved, rate by rate
            floors[rate] = b.row(ECHO_IN, rate, n)
            nodes[rate] = b.row("/target_pose", rate, n, profile=f"none_{rate:g}hz")
        b.calls("ik_echo", 50)  # the service clients' discovery, not measured
        b.calls("ik_node", 50)
        c_echo, c_node = b.calls("ik_echo", args.calls), b.calls("ik_node", args.calls)
        k = int(n / 250 * 100)  # calls at 100 Hz for as long as the 250 Hz stream runs
        e_beside = b.row(ECHO_IN, 250, n, calls=("ik_echo", k, 100.0))
        n_beside = b.row("/target_pose", 250, n, calls=("ik_node", k, 100.0))
        m = args.service_count
        p_row = b.row("/target_pose", 1000, m, calls=("params", m // 10, 100.0))
        s_row = b.row("/target_pose", 1000, m, calls=("stopstart", m // 50, 20.0))
        code_none = b.stop_node()
        b.start_node("trajectory")
        b.warm("/target_pose", "/ik_result")
        f_traj = b.row(ECHO_IN, 250, n)
        traj = b.row("/target_pose", 250, n, profile="trajectory_250hz")
        code_traj = b.stop_node()
    finally:
        for role in b.roles.values():
            stop_process(role.proc)
        if b.node is not None:
            b.stop_node()
        for proc in busy:
            proc.kill()
            proc.wait()

    out("\n## Topic round trip: target stamp -> answer received (ms; node: SUCCESS only)\n")
    out("| row | rate [Hz] | sent | answered % | solved % | PREEMPTED % | latency p50 / p99 / "
        "max [ms] | over floor p50 / p99 [ms] | node CPU: % of a core / us per target |")
    out("|---|---|---|---|---|---|---|---|---|")
    for rate in rates:
        out(stream_line("floor: rclpy echo", floors[rate]))
        out(stream_line("node, none", nodes[rate], floors[rate]))
    out(stream_line("floor: rclpy echo (again)", f_traj))
    out(stream_line("node, trajectory", traj, f_traj))
    out(stream_line("floor, beside echo calls", e_beside))
    out(stream_line("node, beside compute_ik", n_beside, e_beside))
    out(stream_line("node, beside get_parameters", p_row, floors.get(1000.0)))
    out(stream_line("node, beside stop/start", s_row, floors.get(1000.0)))
    out("\n## Services: call -> answer, each call after the previous one (ms)\n")
    out("| row | calls | answered (node: SUCCESS) | round trip p50 / p99 / max [ms] | "
        "node solve_time p50 [ms] | p50 / floor p50 |")
    out("|---|---|---|---|---|---|")
    out(call_line("floor: service echo, back to back", c_echo))
    out(call_line("compute_ik, back to back", c_node, c_echo))
    out(call_line("floor: service echo, 100 Hz beside 250 Hz echo stream", e_beside["calls"]))
    out(call_line("compute_ik, 100 Hz beside 250 Hz target stream", n_beside["calls"],
                  e_beside["calls"]))
    out(call_line("get_parameters, 100 Hz beside 1 kHz target stream", p_row["calls"]))
    st = s_row["calls"]
    out(call_line("~/stop, 20 Hz beside 1 kHz target stream (then ~/start)", st))
    out(call_line("~/start, right after each ~/stop", np.stack([st[:, 2], st[:, 1], st[:, 2]], 1)))
    out(f"\nnode exit codes / tracebacks: none {code_none}, trajectory {code_traj}")

    def mark(name, ok, detail):
        marks.append((name, ok))
        out(f"{'PASS' if ok else 'FAIL'}  {name}: {detail}")

    out("\n## Pass marks\n")
    r, f = nodes.get(250.0), floors.get(250.0)
    if r is not None:
        mark("250 Hz: no target superseded", r["preempted"] == 0, f"{r['preempted']} PREEMPTED")
        mark("250 Hz: success p50 <= floor p50 + 0.5 ms", pct(r["lat"], 50) <= pct(f["lat"], 50)
             + 0.5, f"{pct(r['lat'], 50):.2f} vs {pct(f['lat'], 50):.2f} + 0.5 ms")
        mark("250 Hz: success p99 <= floor p99 + 2 ms", pct(r["lat"], 99) <= pct(f["lat"], 99)
             + 2.0, f"{pct(r['lat'], 99):.2f} vs {pct(f['lat'], 99):.2f} + 2 ms")
    r, f = nodes.get(1000.0), floors.get(1000.0)
    if r is not None:
        mark("1 kHz: answered share >= echo's delivered share", r["answered"] / r["sent"] >=
             f["answered"] / f["sent"], f"{r['answered']}/{r['sent']} vs {f['answered']}/"
             f"{f['sent']}")
        mark("1 kHz: >= 90 % of the answers solved", r["solved"] >= 0.9 * r["answered"],
             f"{r['solved']} of {r['answered']} ({100 * r['solved'] / max(r['answered'], 1):.1f}"
             f" %)")
        mark("1 kHz: success p99 <= 2x floor p99", pct(r["lat"], 99) <= 2 * pct(f["lat"], 99),
             f"{pct(r['lat'], 99):.2f} vs 2 x {pct(f['lat'], 99):.2f} ms")
    a, e = pct(c_node[:, 0], 50), pct(c_echo[:, 0], 50)
    mark("compute_ik back to back: p50 <= 1.5x the service echo", a <= 1.5 * e,
         f"{a * 1e3:.2f} vs 1.5 x {e * 1e3:.2f} ms")
    return marks


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--rates", type=float, nargs="+", default=[100.0, 250.0, 500.0, 1000.0],
                    help="target rates of the floor and node rows [Hz]")
    ap.add_argument("--count", type=int, default=2000, help="targets per row")
    ap.add_argument("--calls", type=int, default=1000, help="back-to-back calls per service row")
    ap.add_argument("--service-count", type=int, default=5000,
                    help="targets of each 1 kHz stream beside get_parameters (100 Hz) and "
                    "stop/start pairs (20 Hz)")
    ap.add_argument("--busy", action="store_true",
                    help="two 'python3 -c \"while True: pass\"' loops for the whole run")
    ap.add_argument("--domain", type=int, default=77, help="ROS domain id of the run")
    ap.add_argument("--profile", metavar="DIR", default="",
                    help="py-spy record the node (raw format) in each node row (none_<rate>hz) and "
                    "the trajectory row, into DIR (the latencies are then not clean)")
    ap.add_argument("--profile-opts", default="--threads --native --rate 200",
                    help="py-spy record options with --profile")
    args = ap.parse_args(argv)
    args.rates = [float(r) for r in args.rates]
    if args.profile:
        os.makedirs(args.profile, exist_ok=True)
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    out = lambda s: print(s, flush=True)  # noqa: E731
    commit = subprocess.run(["git", "-C", REPO, "describe", "--always", "--dirty"],
                            capture_output=True, text=True).stdout.strip()
    t0 = time.time()
    out(f"# node_latency: the node (this tree, {commit}) against bare rclpy echoes"
        f"{' (--busy: two busy loops)' if args.busy else ''}")
    out(f"host {platform.node()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
        f"RMW {os.environ.get('RMW_IMPLEMENTATION', 'default')}; start "
        f"{time.strftime('%Y-%m-%d %H:%M:%S', time.gmtime(t0))} UTC, load average "
        f"{' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    out(f"counts: {args.count} targets per row at {', '.join(f'{r:g}' for r in args.rates)} Hz; "
        f"{args.calls} back-to-back calls per service; 1 kHz streams of {args.service_count} "
        f"beside get_parameters and stop/start; ROS domain {args.domain}")
    try:
        marks = run(args, out)
    except KeyboardInterrupt:
        out("interrupted: every process of the run was ended")
        return 130
    out(f"\nend {time.strftime('%Y-%m-%d %H:%M:%S', time.gmtime())} UTC ({time.time() - t0:.0f}"
        f" s), load average {' '.join(f'{v:.2f}' for v in os.getloadavg())}; "
        f"{sum(ok for _, ok in marks)} of {len(marks)} marks passed")
    return 0 if all(ok for _, ok in marks) else 1


if __name__ == "__main__":
    sys.exit(main())
