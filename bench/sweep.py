"""Far targets and tracking on EVERY serial chain of 6+ joints in example-robot-data.

Usage (the bench venv of bench/README.md)::

    .venv-bench/bin/python bench/sweep.py                  # ours and TRAC-IK, a few minutes
    .venv-bench/bin/python bench/sweep.py --quick          # fewer targets per chain
    .venv-bench/bin/python bench/sweep.py --peers ours --far-targets 200

The chains are found from the URDF trees (``bench/arms.py``: every unbranched run
of moving joints, root or branch point to leaf or branch point), not picked by
hand, so the solver is checked on robots nobody tuned it for: arms, humanoid
legs, arms with a finger joint at the end. Chains with the same kinematics (the
same joints' limits and the same FK on three postures: a file's ``_box`` or
``_gripper`` variant) are run once. Every answer is judged as in ``bench/run.py``
(2e-5 m, 1e-4 rad, inside the limits, continuous joints within pi of the seed).
Output: a markdown table per chain on stdout and ``bench/out/sweep.md`` / ``.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
sys.path.insert(0, HERE)

import arms  # noqa: E402
import models  # noqa: E402
import peers as peerlib  # noqa: E402
from pinning import pin_cpu  # noqa: E402
import report  # noqa: E402
import run as bench  # noqa: E402

COUNTS = dict(tracking_paths=2, path_length=50, far_targets=100)
QUICK = dict(tracking_paths=1, path_length=20, far_targets=10)


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help=f"counts {QUICK}")
    for key, val in COUNTS.items():
        ap.add_argument("--" + key.replace("_", "-"), type=int, default=None,
                        help=f"default {val}; --quick {QUICK[key]}")
    ap.add_argument("--min-joints", type=int, default=6, help="shortest chain (default 6)")
    ap.add_argument("--peers", default="ours,tracik", help="comma-separated peers")
    ap.add_argument("--cell-budget", type=float, default=15.0, help="s per peer and workload")
    ap.add_argument("--cpu", type=int, default=None, help="as in run.py (-1: no pin)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=os.path.join(HERE, "out"))
    args = ap.parse_args(argv)
    for key, val in (QUICK if args.quick else COUNTS).items():
        if getattr(args, key) is None:
            setattr(args, key, val)
    # run.run_case reads these too; every peer solves every item here.
    args.others_paths = args.others_far = None
    args.overhead_targets = 0
    args.main_budget = None  # every peer gets --cell-budget
    args.tracik_timeout = bench.SearchConfig().timeout
    return args


def signature(chain) -> tuple:
    """Limits and FK on three postures, rounded: equal for the same kinematics."""
    lo, hi = np.nan_to_num(chain.lower, posinf=9, neginf=-9), np.nan_to_num(chain.upper, posinf=9,
                                                                           neginf=-9)
    qs = [np.clip(chain.mid + d, lo, hi) for d in (0.0, 0.3, -0.5)]
    fk = np.concatenate([chain.fk(q).ravel() for q in qs])
    return (chain.n, *np.round(np.concatenate([lo, hi, fk]), 6))


def load_cases(erd):
    """``(cases, notes)``: one RobotCase per distinct chain; notes for the rest."""
    chains, notes = arms.all_chains(erd)
    cases, seen = [], {}
    for c in chains:
        try:
            case = models.make_case(c.name, f"example-robot-data: {c.urdf_rel}",
                                    os.path.join(erd, c.urdf_rel), c.base, c.tip)
        except (OSError, ValueError) as exc:
            notes.append(f"{c.name} ({c.base} -> {c.tip}) not loaded: {exc}")
            continue
        sig = signature(case.chain)
        if sig in seen:
            notes.append(f"{c.name}: same kinematics as {seen[sig]}, not run again")
            continue
        seen[sig] = c.name
        cases.append(case)
    return cases, notes


def row(case, cells, rat):
    by = {(c["workload"], c["peer"]): c for c in cells}

    def ok(wl, peer):
        return report._fmt(by.get((wl, peer), {}).get("success_pct"), 1)

    def x(wl):
        return report._fmt((rat.get(wl, {}).get(case.name) or {}).get("wall"), 2)

    o = by.get(("far", "ours"), {})
    return (f"| {case.name} | {case.base} -> {case.tip} | {case.chain.n} "
            f"| {int((~np.isfinite(case.chain.upper)).sum())} "
            f"| {ok('far', 'ours')} / {ok('far', 'tracik')} | {x('far')} "
            f"| {report._fmt(o.get('median_iterations'))} "
            f"| {ok('tracking', 'ours')} / {ok('tracking', 'tracik')} | {x('tracking')} "
            f"| {ok('stateless', 'ours')} | {x('stateless')} "
            f"| {report._fmt(by.get(('tracking', 'ours'), {}).get('max_joint_jump'), 4)} |")


HEAD = ("| chain | base -> tip | dof | continuous | far ok % ours / tracik | far x "
        "| far iters | tracking ok % ours / tracik | tracking x | stateless ok % | stateless x "
        "| max jump rad |")


def main(argv=None) -> int:
    args = parse_args(argv)
    t0 = time.perf_counter()
    available, missing = peerlib.load_peers([p for p in args.peers.split(",") if p])
    peerlib.TracIK.timeout = args.tracik_timeout
    state = {"notes": [f"peer {n} unavailable: {why}" for n, why in missing.items()],
             "fk_check": {}, "fk_mismatch": False}
    info = {"machine": report.machine(), "counts": {**{k: getattr(args, k) for k in COUNTS},
                                                   "pinned_cpu": pin_cpu(args.cpu)}}
    try:
        erd = models.erd_robot_dir()
    except LookupError as exc:
        raise SystemExit(f"sweep needs example-robot-data: {exc}")
    cases, notes = load_cases(erd)
    print(report.header(info, info["counts"], {n: v for n, (_, v) in available.items()}, notes),
          file=sys.stderr)
    rows, all_cells = [HEAD, "|" + "---|" * 12], []
    for k, case in enumerate(cases):
        cells = bench.run_case(case, available, state, args, 500 + k,
                               ("tracking", "stateless", "far"))
        for c in cells:
            c.pop("times_us", None)
        all_cells += cells
        rows.append(row(case, cells, report.ratios(cells)))
        print(rows[-1], file=sys.stderr, flush=True)
    info["machine"]["loadavg_end"] = list(os.getloadavg())
    info["counts"].update(chains=len(cases), wall_time_s=round(time.perf_counter() - t0, 1))
    notes += state["notes"]
    md = "\n\n".join(["# Sweep: every serial chain of 6+ joints in example-robot-data",
                      report.header(info, info["counts"], {n: v for n, (_, v) in
                                                            available.items()}, notes),
                      "x: ours / TRAC-IK, medians of wall time in the same run.",
                      "\n".join(rows)]) + "\n"
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "sweep.md"), "w", encoding="utf-8") as f:
        f.write(md)
    with open(os.path.join(args.out, "sweep.json"), "w", encoding="utf-8") as f:
        json.dump({**info, "notes": notes, "cells": all_cells}, f, indent=1)
    print(md)
    return 3 if state["fk_mismatch"] else 0


if __name__ == "__main__":
    sys.exit(main())
