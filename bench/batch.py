"""Throughput of ``solve_batch`` against a loop of ``solve`` and a TRAC-IK loop.

Usage (the bench venv, see README.md)::

    .venv-bench/bin/python bench/batch.py [--robots erd_ur5,erd_panda] [--near 200] [--far 40]

Two workloads per robot: ``near`` (targets within about 0.05 rad of their
seeds per joint, the reachability-map / dense-path case) and ``far`` (FK of
uniform random joints, seeded at mid-limits). Prints solves per second of
wall time and the process CPU time, for a ``solve`` loop, ``solve_batch`` on
1 and 2 threads (checked equal to the loop, row by row) and a TRAC-IK loop.
Absolute numbers on a shared machine are noisy; compare within one run.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.dirname(HERE), HERE]

import models  # noqa: E402
import peers as peerlib  # noqa: E402
import workloads as wl  # noqa: E402
from blind_search_ik import BlindSearchSolver, SearchConfig  # noqa: E402


def timed(fn):
    t, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - t, time.process_time() - c


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", default="erd_ur5,erd_panda,ur5,panda")
    ap.add_argument("--near", type=int, default=200, help="near targets per robot")
    ap.add_argument("--far", type=int, default=40, help="far targets per robot")
    ap.add_argument("--threads", default="1,2", help="thread counts of solve_batch")
    args = ap.parse_args(argv)
    cases, notes = models.benchmark_robots(tempfile.mkdtemp(), args.robots.split(","))
    for note in notes:
        print("note:", note)
    print(f"load average {os.getloadavg()}, cores {os.cpu_count()}")
    print("| robot | workload | k | solve loop /s | " + " | ".join(
        f"batch {t} thr /s (CPU s)" for t in args.threads.split(",")) + " | TRAC-IK loop /s |")
    print("|---" * (5 + len(args.threads.split(","))) + "|")
    for case in cases:
        chain, rng = case.chain, np.random.default_rng(3)
        solver = BlindSearchSolver(chain, SearchConfig(timeout=3600.0))
        try:
            peerlib.TracIK.timeout = SearchConfig().timeout
            tracik = peerlib.TracIK(case)
        except Exception as exc:  # pytracik missing or cannot model the robot
            tracik, _ = None, print(f"note: TRAC-IK unavailable on {case.name}: {exc}")
        lo, hi = wl.finite_limits(chain)
        qs = rng.uniform(lo, hi, (args.near, chain.n))
        near = (chain.fk_batch(qs), chain.clamp(qs + rng.normal(size=qs.shape) * 0.05))
        far_T = np.array(wl.far_targets(chain, rng, args.far))
        far = (far_T, np.broadcast_to(chain.mid, (len(far_T), chain.n)))
        for label, (T, S) in (("near", near), ("far", far)):
            loop, t_loop, _ = timed(lambda: [solver.solve(T[i], S[i]) for i in range(len(T))])
            cells = [f"{len(T) / t_loop:.0f}"]
            for th in (int(x) for x in args.threads.split(",")):
                b, t_b, c_b = timed(lambda: solver.solve_batch(T, S, threads=th))
                assert np.array_equal(b.q, np.array([r.q for r in loop])), "batch != loop"
                cells.append(f"{len(T) / t_b:.0f} ({c_b:.2f})")
            if tracik is not None:
                _, t_t, _ = timed(lambda: [tracik.solve(T[i], S[i], "far") for i in range(len(T))])
                cells.append(f"{len(T) / t_t:.0f}")
            else:
                cells.append("-")
            print(f"| {case.name} | {label} | {len(T)} | " + " | ".join(cells) + " |",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
