"""Stateless tracking: ``solver.solve(T, q_previous)`` (no Tracker) against TRAC-IK.

The same 1 mm / 0.5 deg paths as ``run.py``'s tracking workload, each pose
seeded with the peer's own previous answer; the peers alternate path by
path. Prints, per robot, the median and p95 wall time per solve pooled over
the paths, the worst single-path ratio of medians, and our median
iterations per pose.

    .venv-bench/bin/python bench/stateless.py --robots erd_ur5,erd_panda --paths 4
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
sys.path.insert(0, HERE)

import numpy as np  # noqa: E402

import models  # noqa: E402
import peers as pe  # noqa: E402
import workloads as wl  # noqa: E402
from blind_search_ik import SearchConfig  # noqa: E402


class Stateless(pe.Ours):
    """``Ours`` without the Tracker: ``solve(T, seed)`` on every pose."""

    name = "ours_stateless"

    def solve(self, T, seed, mode):
        r = self.solver.solve(T, seed)
        return r.q, r.iterations


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="erd_ur5,erd_panda")
    ap.add_argument("--paths", type=int, default=4)
    ap.add_argument("--length", type=int, default=100)
    args = ap.parse_args()
    cases, _ = models.benchmark_robots(tempfile.mkdtemp(), args.robots.split(","))
    pe.TracIK.timeout = SearchConfig().timeout  # the same budget as ours, as run.py does
    print(f"load average {os.getloadavg()}, cores {os.cpu_count()}")
    print("| robot | ours median / p95 µs | TRAC-IK median / p95 µs | pooled ratio | worst path "
          "ratio | ours median iterations | ours largest jump rad | TRAC-IK solved |")
    print("|---|---|---|---|---|---|---|---|")
    for k, case in enumerate(c for c in cases if c.name in args.robots.split(",")):
        rng = np.random.default_rng([7, k])
        ours, trac = Stateless(case), pe.TracIK(case)
        times, ratios, iters, jump, trac_ok = {"o": [], "t": []}, [], [], 0.0, 0
        for _ in range(args.paths):
            q0, Ts = wl.tracking_path(case.chain, rng, args.length)
            medians = []
            for key, peer in (("o", ours), ("t", trac)):
                recs, j = wl.follow_path(peer, q0, Ts)
                ts = [r[0] for r in recs]
                times[key] += ts
                medians.append(np.median(ts))
                if key == "o":
                    iters += [r[4] for r in recs]
                    jump = max(jump, j)
                    assert all(r[1] for r in recs), "a stateless tracking solve failed"
                else:
                    trac_ok += sum(bool(r[1]) for r in recs)
            ratios.append(medians[0] / medians[1])
        o, t = (np.array(times[x]) * 1e6 for x in ("o", "t"))
        print(f"| {case.name} | {np.median(o):.0f} / {np.percentile(o, 95):.0f} | "
              f"{np.median(t):.0f} / {np.percentile(t, 95):.0f} | "
              f"{np.median(o) / np.median(t):.2f}x | {max(ratios):.2f}x | "
              f"{np.median(iters):.0f} | {jump:.4f} | {trac_ok}/{len(t)} |")
        time.sleep(0)
    print(f"load average {os.getloadavg()}")


if __name__ == "__main__":
    main()
