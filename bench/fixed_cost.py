"""The fixed cost of ``solve``: a target that the seed already meets, timed around the call.

Run from the repository root (it measures the working tree's package):

    .venv-bench/bin/python bench/fixed_cost.py            # 22 robots, about 5 s
    .venv-bench/bin/python bench/fixed_cost.py --tree /path/to/other/checkout

Per robot: ``--targets`` pairs ``(T, q)`` with ``T = fk(q)`` (``workloads.met_targets``,
the bench's overhead targets), each solved ``--reps`` times with ``time.perf_counter``
around ``solver.solve(T, q)`` alone; every answer is checked to take 0 iterations. It
prints the median, p10 and p90 per call [us], and the machine, load, core and commit.
``--tree`` measures another checkout's package instead: for an old-against-new
comparison, alternate the two several times (this shared VM's speed swings up to about 2x
within minutes, so one pair of runs says little). The process is pinned to one core as
``bench/run.py`` pins it.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robots", default="", help="comma-separated subset of the bench robots")
    ap.add_argument("--targets", type=int, default=200, help="met targets per robot")
    ap.add_argument("--reps", type=int, default=5, help="solves of each target")
    ap.add_argument("--seed", type=int, default=5, help="seed of the target generator")
    ap.add_argument("--cpu", type=int, default=None, help="core to pin to (-1: none)")
    ap.add_argument("--tree", default=None, help="measure the package of this checkout")
    ap.add_argument("--out", default=os.path.join(HERE, "out"), help="output directory")
    return ap.parse_args(argv)


def timed(solver, T, q, name):
    """One timed ``solver.solve(T, q)`` [s]; raises unless the met seed took 0 iterations."""
    t0 = time.perf_counter()
    r = solver.solve(T, q)
    dt = time.perf_counter() - t0
    if r.iterations != 0 or not r.success:
        raise AssertionError(f"{name}: a met seed took {r.iterations} iterations ({r.reason})")
    return dt


def main(argv=None) -> int:
    args = parse_args(argv)
    root = os.path.abspath(args.tree or os.path.dirname(HERE))
    sys.path.insert(0, root)
    sys.path.insert(1, HERE)
    import numpy as np

    import models
    import report
    import workloads as wl
    from pinning import pin_cpu

    from blind_search_ik.core.search.solver import BlindSearchSolver
    import blind_search_ik
    if not os.path.abspath(blind_search_ik.__file__).startswith(root + os.sep):
        raise SystemExit(f"blind_search_ik came from {blind_search_ik.__file__}, not {root}")
    cpu = pin_cpu(args.cpu)
    info = report.machine()
    cases, notes = models.benchmark_robots(os.path.join(args.out, "urdf"),
                                           [r for r in args.robots.split(",") if r])
    print(f"# fixed cost of solve (met seed), package {root}, code "
          f"{report.code_version() if args.tree is None else 'see --tree'}", flush=True)
    print(f"# {info['date']} {info['cpu']} ({info['nproc']} cores), pinned to {cpu}, load "
          f"{info['loadavg_start']}; {args.targets} targets x {args.reps} solves per robot",
          flush=True)
    for note in notes:
        print(f"# note: {note}")
    medians = []
    for case in cases:
        solver = BlindSearchSolver(case.chain)
        items = wl.met_targets(case.chain, np.random.default_rng(args.seed), args.targets)
        for T, q in items[:20]:  # load the cached kernels before timing
            solver.solve(T, q)
        us = 1e6 * np.array([timed(solver, T, q, case.name) for _ in range(args.reps)
                             for T, q in items])
        medians.append(float(np.median(us)))
        print(f"{case.name:18s} n={case.chain.n:2d}  median {np.median(us):5.1f} us  "
              f"p10 {np.percentile(us, 10):5.1f}  p90 {np.percentile(us, 90):5.1f}", flush=True)
    print(f"# medians {min(medians):.1f}-{max(medians):.1f} us over {len(medians)} robots; "
          f"load at end {list(os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
