"""Profile our solver on the tracking workload: the top functions by total time.

Usage (needs only numpy, yourdfpy and lxml, so the main .venv works too)::

    python bench/profile_ours.py --robot ur5 --paths 8 --length 40 --top 10

Only the ``Tracker.solve`` calls are profiled (cProfile switched on around
each), on the same kind of paths as ``bench/run.py``.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

import models  # noqa: E402
import workloads as wl  # noqa: E402
from peers import Ours  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", default="ur5", help="a robot of bench/run.py (default ur5)")
    ap.add_argument("--paths", type=int, default=8)
    ap.add_argument("--length", type=int, default=40)
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    cases, notes = models.benchmark_robots(os.path.join(HERE, "out", "urdf"), [args.robot])
    if not cases:
        print("; ".join(notes), file=sys.stderr)
        return 2
    case = cases[0]
    rng = np.random.default_rng(args.seed)
    paths = [wl.tracking_path(case.chain, rng, args.length) for _ in range(args.paths)]
    peer, prof = Ours(case), cProfile.Profile()
    solves, ok, t0 = 0, 0, time.perf_counter()
    for q0, targets in paths:
        peer.reset()
        seed = q0
        for T in targets:
            prof.enable()
            q, _ = peer.solve(T, seed, "tracking")
            prof.disable()
            ok += wl.judge(case.chain, T, q)[0]
            solves, seed = solves + 1, q
    wall = time.perf_counter() - t0
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(args.top)
    print(f"{case.name}: {solves} tracking solves ({ok} judged ok), {wall:.2f} s wall "
          "including the profiler's overhead")
    print(out.getvalue())
    return 0


if __name__ == "__main__":
    sys.exit(main())
