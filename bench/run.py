"""Benchmark blind_search_ik against TRAC-IK, ikpy and pinocchio on identical targets.

Usage (from the repository root, with the bench venv of bench/README.md)::

    .venv-bench/bin/python bench/run.py --quick     # about 1-2 minutes
    .venv-bench/bin/python bench/run.py             # about 5-10 minutes

Every peer gets the same targets and the same seeds (tracking: its own previous
answer; far targets: the mid-limit configuration), and every answer is judged
by our chain's FK. Each peer's FK is first checked against ours to 1e-9; a
mismatch excludes that peer on that robot, is printed loudly and makes the run
exit with status 3. Output: bench/out/results.md, results.json and times.png.

The process is pinned to one core by default (``--cpu``; the idlest at start):
TRAC-IK runs two threads per solve and joins both, and on a shared 2-core
machine a thread that lands on a core held by another process waits a
scheduler tick (about 4 ms), which swamped its 30-100 us solves. Pinned, every
peer gets the same single core. ``--cpu -1`` leaves the affinity alone.
TRAC-IK gets the same time budget as ours (2 s) unless ``--tracik-timeout``
says otherwise: its wall-clock timeout (own default 5 ms) made its success
rate depend on the machine's load.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

# One BLAS thread: with the process pinned to one core (see --cpu), extra BLAS
# threads would only compete with the solve. Export them to override.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))  # the repository root: blind_search_ik

import models  # noqa: E402
from blind_search_ik import SearchConfig  # noqa: E402
import peers as peerlib  # noqa: E402
from pinning import pin_cpu  # noqa: E402
import plot  # noqa: E402
import report  # noqa: E402
import workloads as wl  # noqa: E402

FK_TOL = 1e-9
QUICK = dict(tracking_paths=4, path_length=25, far_targets=20, overhead_targets=20,
             others_paths=2, others_far=10, scaling_n="3,6,9,12,16,20",
             scaling_paths=1, scaling_length=25, cell_budget=4.0, main_budget=8.0,
             scaling_budget=2.0)
DEFAULT = dict(tracking_paths=8, path_length=100, far_targets=1000, overhead_targets=200,
               others_paths=4, others_far=100,
               scaling_n=",".join(str(n) for n in range(3, 21)), scaling_paths=2,
               scaling_length=40, cell_budget=25.0, main_budget=60.0, scaling_budget=8.0)
WORKLOADS = ("tracking", "stateless", "far", "overhead", "scaling")
PATH_WORKLOADS = ("tracking", "stateless")
MAIN_PEERS = ("ours", "tracik")  # the others solve --others-paths / --others-far items only


class FKMismatch(RuntimeError):
    """A peer's FK disagrees with our chain's."""


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="small counts (about 1-2 minutes)")
    for key, val in DEFAULT.items():
        ap.add_argument("--" + key.replace("_", "-"), type=type(val), default=None,
                        help=f"default {val}; --quick {QUICK[key]}")
    ap.add_argument("--tracik-timeout", type=float, default=SearchConfig().timeout,
                    help="TRAC-IK time budget per solve [s]; default: the same as ours "
                         "(SearchConfig().timeout); TRAC-IK's own default is 0.005")
    ap.add_argument("--workloads", default=",".join(WORKLOADS), help="comma-separated subset")
    ap.add_argument("--robots", default="", help="comma-separated subset of robots")
    ap.add_argument("--cpu", type=int, default=None,
                    help="pin the process to this core (default: the idlest at start; -1: no pin)")
    ap.add_argument("--peers", default=",".join(peerlib.PEERS), help="comma-separated peers")
    ap.add_argument("--seed", type=int, default=1, help="seed of the target generator")
    ap.add_argument("--out", default=os.path.join(HERE, "out"), help="output directory")
    ap.add_argument("--no-plot", action="store_true", help="skip times.png")
    args = ap.parse_args(argv)
    for key, val in (QUICK if args.quick else DEFAULT).items():
        if getattr(args, key) is None:
            setattr(args, key, val)
    return args


def check_fk(peer, rng) -> float:
    """Largest FK difference (peer vs ours) over the mid posture and 20 random ones."""
    lo, hi = wl.finite_limits(peer.chain)
    qs = np.vstack([peer.chain.mid[None], rng.uniform(lo, hi, (20, peer.chain.n))])
    err = max(float(np.max(np.abs(peer.fk(q) - peer.chain.fk(q)))) for q in qs)
    if not err <= FK_TOL:
        raise FKMismatch(f"{peer.name} FK differs from ours by {err:.3g} on {peer.case.name}")
    return err


def build_peers(case, available, state, rng):
    """Instantiate, FK-check (with ``rng``) and warm up every available peer on ``case``."""
    built = {}
    for name, (cls, _) in available.items():
        try:
            peer = cls(case)
            state["fk_check"].setdefault(case.name, {})[name] = check_fk(peer, rng)
        except FKMismatch as exc:
            state["fk_mismatch"] = True
            print(f"\n!!!!! FK MISMATCH: {exc}; {name} is excluded on {case.name} !!!!!\n",
                  file=sys.stderr)
            state["notes"].append(f"FK MISMATCH: {exc}; excluded")
            continue
        except Exception as exc:  # a peer that cannot model this robot
            state["notes"].append(f"{name} cannot run {case.name}: {type(exc).__name__}: {exc}")
            continue
        for T in wl.far_targets(case.chain, np.random.default_rng(999), 1):  # untimed warm-up
            wl.solve_far(peer, T, case.chain.mid)
        wl.follow_path(peer, *wl.tracking_path(case.chain, np.random.default_rng(998), 3))
        built[name] = peer
    return built


def interleave(built, items, run_item, budget, others=None, main_budget=None):
    """Run every item on every peer, peers in rotating order, each within ``budget`` s
    (the peers of :data:`MAIN_PEERS` within ``main_budget`` s when given).

    Args:
        run_item: ``(peer, item, deadline) -> (records, jump)``; a path stops
            at ``deadline`` (``time.perf_counter()``), so one slow peer's path
            cannot overrun the budget by a whole path.
        others: the peers outside :data:`MAIN_PEERS` run only the first
            ``others`` items (None: all), to keep a full run short.

    Returns:
        ``{peer: (records per item, largest joint jump, stopped early)}``.
    """
    recs = {n: [] for n in built}
    jump, spent, cut = dict.fromkeys(built, 0.0), dict.fromkeys(built, 0.0), set()
    names = list(built)
    limit = {n: main_budget if main_budget and n in MAIN_PEERS else budget for n in built}
    for k, item in enumerate(items):
        for name in names[k % len(names):] + names[: k % len(names)]:
            if others is not None and name not in MAIN_PEERS and k >= others:
                continue
            if spent[name] > limit[name]:
                cut.add(name)
                continue
            t0 = time.perf_counter()
            r, j = run_item(built[name], item, t0 + limit[name] - spent[name])
            spent[name] += time.perf_counter() - t0
            recs[name].append(r)
            jump[name] = max(jump[name], j)
    return {n: (recs[n], jump[n], n in cut) for n in built}


def cells_of(case, workload, results, total):
    out = []
    paths = workload in PATH_WORKLOADS
    for name, (per_item, jump, cut) in results.items():
        recs = [r for item in per_item for r in item]
        cell = {"robot": case.name, "dof": case.chain.n, "workload": workload, "peer": name,
                "continuous": int(wl.continuous_mask(case.chain).sum()),
                **wl.summarize(recs, jump if paths else None),
                "times_us": [round(r[0] * 1e6, 1) for r in recs]}
        if paths:  # one median per path: the bar holds on every path
            cell["path_median_us"] = [float(np.median([r[0] for r in item])) * 1e6
                                      for item in per_item if item]
        if cut:
            cell["note"] = f"cell budget spent: {len(recs)} of {total} solves"
        elif len(recs) < total:
            cell["note"] = f"first {len(recs)} of {total} solves (--others-*)"
        out.append(cell)
        print(f"  {workload:8s} {case.name:10s} {name:10s} n={cell['n']:4d} "
              f"ok={cell.get('success_pct', 0):5.1f}% median={cell.get('median_us', 0):9.0f} µs "
              f"p95={cell.get('p95_us', 0):9.0f} µs", file=sys.stderr, flush=True)
    return out


def tracking_items(chain, rng, paths, length):
    items = [wl.tracking_path(chain, rng, length) for _ in range(paths)]
    for q0, targets in items:
        wl.check_steps(targets, chain.fk(q0))
    return items


def run_case(case, available, state, args, k, workloads, scaling=False):
    """Build the peers on ``case`` and run the chosen workloads, interleaved.

    Tracking and stateless follow the same paths (ours: ``Tracker`` and
    ``solve(T, q_previous)``; every other peer is stateless in both).
    """
    rng = np.random.default_rng([args.seed, k])  # the targets: the same whatever the peers
    built = build_peers(case, available, state, np.random.default_rng([args.seed, k, 1]))
    cells = []
    paths, length = ((args.scaling_paths, args.scaling_length) if scaling
                     else (args.tracking_paths, args.path_length))
    items = tracking_items(case.chain, rng, paths, length)
    others = None if scaling else args.others_paths
    for mode in ("tracking", "stateless"):
        if mode in workloads:
            res = interleave(built, items,
                             lambda p, it, dl, m=mode: wl.follow_path(p, *it, m, dl),
                             args.scaling_budget if scaling else args.cell_budget, others,
                             None if scaling else args.main_budget)
            cells += cells_of(case, mode, res, paths * length)
    if "far" in workloads:
        items = wl.far_targets(case.chain, rng, args.far_targets)
        mid = case.chain.mid
        res = interleave(built, items, lambda p, T, _: ([wl.solve_far(p, T, mid)], 0.0),
                         args.cell_budget, args.others_far, args.main_budget)
        cells += cells_of(case, "far", res, len(items))
    if "overhead" in workloads:  # the fixed cost of a call: a target the seed already meets
        items = wl.met_targets(case.chain, rng, args.overhead_targets)
        res = interleave(built, items,
                         lambda p, it, _: ([wl.solve_far(p, *it, "overhead")], 0.0),
                         args.cell_budget, args.others_far, args.main_budget)
        cells += cells_of(case, "overhead", res, len(items))
    return cells


def main(argv=None) -> int:
    args = parse_args(argv)
    t_start = time.perf_counter()
    chosen = [w for w in args.workloads.split(",") if w]
    peerlib.TracIK.timeout = args.tracik_timeout
    available, missing = peerlib.load_peers([p for p in args.peers.split(",") if p])
    state = {"notes": [f"peer {n} unavailable: {why}" for n, why in missing.items()],
             "fk_check": {}, "fk_mismatch": False}
    counts = {k: getattr(args, k) for k in DEFAULT}
    counts.update(workloads=args.workloads, tracik_timeout_s=args.tracik_timeout,
                  seed=args.seed, mode="quick" if args.quick else "default",
                  pinned_cpu=pin_cpu(args.cpu), blas_threads=os.environ["OPENBLAS_NUM_THREADS"])
    info = {"machine": report.machine(), "counts": counts,
            "peers": {n: v for n, (_, v) in available.items()} | dict.fromkeys(missing,
                                                                              "UNAVAILABLE")}
    print(report.header(info, counts, info["peers"], state["notes"]), file=sys.stderr)
    urdf_dir = os.path.join(args.out, "urdf")
    cases, notes = models.benchmark_robots(urdf_dir, [r for r in args.robots.split(",") if r])
    state["notes"] += notes
    cells, scal = [], []
    main_wl = [w for w in chosen if w in WORKLOADS[:4]]
    for case in cases if main_wl else []:  # k: the robot's place in the full list, so
        k = models.CASE_ORDER.index(case.name)  # --robots X gives X the same targets
        cells += run_case(case, available, state, args, k, main_wl)
    for n in (int(x) for x in args.scaling_n.split(",") if x and "scaling" in chosen):
        case = models.snake_case(n, urdf_dir)
        scal += [{**c, "n_joints": n} for c in run_case(case, available, state, args, 100 + n,
                                                        ("tracking",), scaling=True)]
    info["machine"]["loadavg_end"] = list(os.getloadavg())
    counts["wall_time_s"] = round(time.perf_counter() - t_start, 1)
    info.update(notes=state["notes"], fk_check=state["fk_check"])
    rat = report.ratios(cells)
    md = report.write(args.out, info, cells, scal, rat)
    if not args.no_plot:
        try:
            print("plot:", plot.plot(args.out, cells, scal), file=sys.stderr)
        except ImportError as exc:
            print(f"plot skipped: {exc}", file=sys.stderr)
    print(md)
    if state["fk_mismatch"]:
        print("!!!!! FK MISMATCH: see the NOTE lines; those peers were excluded !!!!!",
              file=sys.stderr)
        return 3
    return 0


if __name__ == "__main__":
    sys.exit(main())
