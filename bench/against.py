"""This checkout's solver against another checkout's, in one process: the fixed cost of a call
and `Tracker` along the bench's tracking paths, timed in alternating blocks.

Separate runs on this shared VM swing up to about 2x within minutes; blocks of calls that
alternate between the two packages in one process see the same machine. Run from the
repository root:

    .venv-bench/bin/python bench/against.py --old /path/to/old/checkout   # about 2-3 min

The old checkout's ``blind_search_ik`` is copied into a temporary directory as package
``bsik_old`` (its modules import each other relatively), so numba compiles its kernels
there once (about 90 s) and the old checkout's own cache is left alone. Fixed cost: 100 met
targets per block (``workloads.met_targets``), 12 blocks per package, every answer checked
to take 0 iterations. Tracking: 4 paths x 100 poses (``run.tracking_items``), 6 blocks per
package; the iterations of both are printed (the same search gives the same counts).
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
FIXED = ("erd_ur5", "erd_panda", "erd_xarm7", "erd_pr2_arm", "erd_g1_arm", "ur5", "snake12",
         "snake20")
TRACKED = ("erd_ur5", "erd_panda", "snake12", "snake20")


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--old", required=True, help="the other checkout (its repository root)")
    ap.add_argument("--fixed", default=",".join(FIXED), help="robots for the fixed cost")
    ap.add_argument("--tracking", default=",".join(TRACKED), help="robots for tracking")
    ap.add_argument("--cpu", type=int, default=None, help="core to pin to (-1: none)")
    ap.add_argument("--out", default=os.path.join(HERE, "out"), help="output directory")
    return ap.parse_args(argv)


def alternate(kinds, run_block, blocks):
    """``{name: [block times]}``: ``run_block(name)`` for each name, the order swapped
    every block."""
    per = {k: [] for k in kinds}
    for b in range(blocks):
        for k in (kinds if b % 2 == 0 else kinds[::-1]):
            per[k].append(run_block(k))
    return per


def main(argv=None) -> int:
    args = parse_args(argv)
    sys.path.insert(0, os.path.dirname(HERE))
    sys.path.insert(1, HERE)
    tmp = tempfile.mkdtemp(prefix="bsik_against_")
    shutil.copytree(os.path.join(os.path.abspath(args.old), "blind_search_ik"),
                    os.path.join(tmp, "bsik_old"),
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    sys.path.insert(0, tmp)
    import numpy as np

    import models
    import report
    import run as benchrun
    import workloads as wl
    from pinning import pin_cpu

    from blind_search_ik.core.search.solver import BlindSearchSolver as New
    from blind_search_ik.core.search.tracker import Tracker as NewTracker
    from bsik_old.core.search.solver import BlindSearchSolver as Old
    from bsik_old.core.search.tracker import Tracker as OldTracker
    cpu, info = pin_cpu(args.cpu), report.machine()
    print(f"# new: this checkout ({report.code_version()}); old: {args.old}, copied to {tmp}")
    print(f"# {info['date']} {info['cpu']} ({info['nproc']} cores), pinned to {cpu}, load "
          f"{info['loadavg_start']}", flush=True)
    names = sorted(set(args.fixed.split(",")) | set(args.tracking.split(",")) - {""})
    cases = {c.name: c for c in models.benchmark_robots(os.path.join(args.out, "urdf"),
                                                        names)[0]}
    for name in [n for n in args.fixed.split(",") if n]:
        chain = cases[name].chain
        items = wl.met_targets(chain, np.random.default_rng(5), 100)
        solvers = {"old": Old(chain), "new": New(chain)}

        def block(k):
            s, t0 = solvers[k], time.perf_counter()
            for T, q in items:
                if s.solve(T, q).iterations:
                    raise AssertionError(f"{name} ({k}): a met seed took iterations")
            return (time.perf_counter() - t0) / len(items) * 1e6
        for k in solvers:
            block(k)  # load the kernels
        per = alternate(["old", "new"], block, 12)
        o, n = np.array(per["old"]), np.array(per["new"])
        print(f"fixed cost {name:14s} old {np.median(o):5.1f} new {np.median(n):5.1f} us per "
              f"call (block medians); new / old per block pair: median {np.median(n / o):.2f}, "
              f"{np.min(n / o):.2f}-{np.max(n / o):.2f}", flush=True)
    for name in [n for n in args.tracking.split(",") if n]:
        chain = cases[name].chain
        paths = benchrun.tracking_items(chain, np.random.default_rng(1), 4, 100)
        kinds = {"old": (Old(chain), OldTracker), "new": (New(chain), NewTracker)}
        times, iters = {k: [] for k in kinds}, {k: 0 for k in kinds}

        def block(k):
            solver, make = kinds[k]
            for q0, targets in paths:
                tracker, q = make(solver), q0
                for T in targets:
                    t0 = time.perf_counter()
                    r = tracker.solve(T, q)
                    times[k].append(time.perf_counter() - t0)
                    iters[k] += r.iterations
                    q = r.q
        alternate(["old", "new"], block, 6)
        o, n = np.median(times["old"]) * 1e6, np.median(times["new"]) * 1e6
        print(f"tracking   {name:14s} old {o:6.1f} new {n:6.1f} us per pose (median), new / old "
              f"{n / o:.2f}; iterations old {iters['old']}, new {iters['new']}", flush=True)
    print(f"# load at end {list(os.getloadavg())}")
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
