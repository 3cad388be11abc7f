"""Goals beyond a pose: success and time against the best a user can do without them.

Usage (the bench venv, see README.md)::

    .venv-bench/bin/python bench/goals.py [--robots erd_ur5,erd_panda,ur5] [--targets 12]

Per robot, three workloads of targets, each FK of joints ``q`` (so that every goal
below has a solution by construction): ``track`` (uniform ``q``, seeded at ``q`` plus
0.02 rad noise: tracking from a close seed), ``far`` (uniform ``q``, seeded at
mid-limits) and ``edge`` (the 20 % of a larger sample farthest from the first joint,
seeded at mid-limits). Rows:

* free axis (tool z free): ours ``free_axis``; our pose goal at the same target (the
  pass mark's reference); ours and TRAC-IK given the target turned by one arbitrary
  angle about z (what a user without a free axis does);
* axis bounds (rotation about z free): ours ``axis_bounds``, the same comparison;
* look-at (tip at the target position, z through a point 0.3 m ahead) and plane (tip
  on the target's horizontal plane): ours only, no peer has them;
* combined (tip pose and the middle link on a plane through its place at ``q``):
  ours only;
* user term: tip on a plane plus a compiled (numba.njit) posture pull vs the built-in
  posture (the same search, checked).

Times are of ``solver.solve`` alone (goals built beforehand); each solve of a group of
rows is timed 3 times, interleaved with the others of its group, and the least kept
(the load of a shared machine comes and goes). Success is checked here, by FK,
against the goal's tolerances (2e-5 m, 1e-4 rad). Pass marks (exit 1 if missed):
free axis and axis bounds at least as fast (mean time per solve) as our pose goal at
the same targets from the same seeds; the compiled user term at most 10 % slower
than the built-in one.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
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
from blind_search_ik.core.goals import build_term  # noqa: E402
from blind_search_ik.core.kinematics import rot_z  # noqa: E402

P_TOL, O_TOL = SearchConfig().etol, SearchConfig().orientation_tolerance
USER_SLACK = 1.10


def targets(chain, rng, count):
    """``{workload: (q (k, n), seeds (k, n))}``."""
    lo, hi = wl.finite_limits(chain)
    far = rng.uniform(lo, hi, (count, chain.n))
    track = rng.uniform(lo, hi, (count, chain.n))
    pool = rng.uniform(lo, hi, (5 * count, chain.n))
    dist = np.linalg.norm(chain.fk_batch(pool)[:, :3, 3] - chain.first_joint_origin(), axis=1)
    mid = np.repeat(chain.mid[None], count, 0)
    return {"track": (track, chain.clamp(track + rng.normal(0.0, 0.02, track.shape))),
            "far": (far, mid), "edge": (pool[np.argsort(dist)[-count:]], mid)}


def turned(T, angle):
    out = T.copy()
    out[:3, :3] = T[:3, :3] @ rot_z(angle)
    return out


def axis_ok(chain, q, T):
    T_q = chain.fk(q)
    return (np.linalg.norm(T_q[:3, 3] - T[:3, 3]) <= P_TOL and
            np.arccos(np.clip(T_q[:3, 2] @ T[:3, 2], -1, 1)) <= O_TOL + 1e-9)


def run(fn, items):
    """``(successes, mean ms, median ms)`` of ``fn(item) -> bool`` over ``items``."""
    return runs({"": fn}, items)[""]


def runs(fns, items, repeat=1, checks=None):
    """``{name: (successes, mean ms, median ms)}`` of each ``fn(item) -> bool`` (or, with
    ``checks[name]``, of ``checks[name](item, fn(item))``, outside the time); each item
    timed ``repeat`` times, the functions interleaved, the least time kept."""
    checks = checks or {}
    ok, times = {k: 0 for k in fns}, {k: [] for k in fns}
    for item in items:
        least = {k: np.inf for k in fns}
        for r in range(repeat):
            for k, fn in fns.items():
                t = time.perf_counter()
                out = fn(item)
                least[k] = min(least[k], time.perf_counter() - t)
                if r == 0:
                    ok[k] += bool(checks[k](item, out) if k in checks else out)
        for k in fns:
            times[k].append(least[k])
    return {k: (ok[k], 1e3 * float(np.mean(times[k])), 1e3 * float(np.median(times[k])))
            for k in fns}


def row(robot, workload, what, k, result, marks=""):
    ok, mean, median = result
    print(f"| {robot} | {workload} | {what} | {ok}/{k} | {mean:.2f} | {median:.2f} | {marks} |",
          flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", default="erd_ur5,erd_panda,ur5")
    ap.add_argument("--targets", type=int, default=12, help="targets per workload")
    args = ap.parse_args(argv)
    cases, notes = models.benchmark_robots(tempfile.mkdtemp(), args.robots.split(","))
    commit = subprocess.run(["git", "-C", HERE, "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    print(f"# bench/goals.py, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, code {commit}"
          f", {platform.processor() or platform.machine()}, {os.cpu_count()} cores, load "
          f"{os.getloadavg()[0]:.2f}, {args.targets} targets per workload")
    for note in notes:
        print("note:", note)
    print("| robot | targets | what | success | mean ms | median ms | pass mark |")
    print("|---|---|---|---|---|---|---|")
    failed = []
    for case in cases:
        failed += bench_robot(case, args.targets)
    print("PASS" if not failed else "FAIL: " + "; ".join(failed))
    return 1 if failed else 0


def bench_robot(case, count):
    chain, rng = case.chain, np.random.default_rng(3)
    solver = BlindSearchSolver(chain, SearchConfig())
    try:
        tracik = peerlib.TracIK(case)
    except Exception as exc:  # pytracik missing or cannot model the robot
        tracik = None
        print(f"note: TRAC-IK unavailable on {case.name}: {exc}")
    failed = []
    # no time budget where two searches are compared step for step
    untimed = BlindSearchSolver(chain, SearchConfig(timeout=3600.0))
    mid_link = chain.link_names[len(chain.link_names) // 2 - 1]
    warm = chain.fk(chain.mid)  # compile the goal paths before timing
    for goal in (build_term("free_axis", target=warm, axis=[0, 0, 1]),
                 build_term("axis_bounds", target=warm, rotation_bounds=[0, 0, np.inf]),
                 build_term("pose", target=warm)):
        solver.solve(goal, chain.mid + 0.1)
    for workload, (qs, seeds) in targets(chain, rng, count).items():
        Ts = [chain.fk(q) for q in qs]
        angles = rng.uniform(-np.pi, np.pi, len(Ts))
        items = [dict(T=T, seed=seed, turned=turned(T, a), pose=build_term("pose", target=T),
                      free_axis=build_term("free_axis", target=T, axis=[0, 0, 1]),
                      axis_bounds=build_term("axis_bounds", target=T,
                                             rotation_bounds=[0, 0, np.inf]))
                 for T, seed, a in zip(Ts, seeds, angles)]
        fns = {"pose": lambda it: solver.solve(it["pose"], it["seed"]).success,
               "turned": lambda it: solver.solve(it["turned"], it["seed"]).success}
        checks = {}
        for what in ("free_axis", "axis_bounds"):
            fns[what] = lambda it, what=what: solver.solve(it[what], it["seed"])
            checks[what] = lambda it, r: r.success and axis_ok(chain, r.q, it["T"])
        res = runs(fns, items, repeat=3, checks=checks)
        row(case.name, workload, "ours, pose goal at the target", count, res["pose"])
        row(case.name, workload, "ours, pose turned by an arbitrary angle", count, res["turned"])
        if tracik is not None:
            def trac(it):
                q = tracik.solve(it["turned"], it["seed"], "far")[0]
                return q is not None and axis_ok(chain, q, it["T"])
            row(case.name, workload, "TRAC-IK, pose turned by an arbitrary angle", count,
                run(trac, items))
        for what in ("free_axis", "axis_bounds"):
            good = res[what][1] <= res["pose"][1]
            failed += [] if good else [f"{case.name} {workload} {what} slower than the pose goal"]
            row(case.name, workload, f"ours, {what} (z free)", count, res[what],
                f"mean <= pose goal: {'yes' if good else 'NO'}")
        seeded = lambda goals: list(zip(goals, seeds))  # noqa: E731
        solve = lambda gs: solver.solve(*gs).success  # noqa: E731
        look = [[build_term("position", point=T[:3, 3]),
                 build_term("look_at", point=T[:3, 3] + 0.3 * T[:3, 2], axis=[0, 0, 1])]
                for T in Ts]
        row(case.name, workload, "ours, look_at + position", count, run(solve, seeded(look)))
        plane = [[build_term("plane", point=T[:3, 3], normal=[0, 0, 1])] for T in Ts]
        row(case.name, workload, "ours, tip on a plane", count, run(solve, seeded(plane)))
        combined = []
        for T, q in zip(Ts, qs):
            p = chain.fk_links(q[None])[0, chain.link_names.index(mid_link), :3, 3]
            combined.append([build_term("pose", target=T),
                             build_term("plane", point=p, normal=[0, 1, 1], link=mid_link,
                                        name="elbow")])
        row(case.name, workload, f"ours, tip pose + {mid_link} on a plane", count,
            run(solve, seeded(combined)))
        failed += user_rows(case.name, workload, untimed, plane, seeds, count)
    return failed


def user_rows(robot, workload, solver, plane, seeds, count):
    from numba import njit
    mid = solver.q_preferred.copy()

    @njit
    def posture(T_links, q):
        s = 0.0
        for j in range(q.shape[0]):
            s += (q[j] - mid[j]) ** 2
        return s

    built = [g + [build_term("posture", weight=0.01)] for g in plane]
    user = [g + [build_term("user", weight=0.01, compiled=posture, links=())] for g in plane]
    solver.solve(user[0], seeds[0])  # compile it
    # the same search (checked: same iterations and joints); each timed 3 times,
    # alternating, keeping the least (the load of a shared machine comes and goes)
    tb, tu, ok_b, ok_u = [], [], 0, 0
    for gb, gu, seed in zip(built, user, seeds):
        runs_b, runs_u = [], []
        for _ in range(3):
            for goal, runs in ((gb, runs_b), (gu, runs_u)):
                t = time.perf_counter()
                r = solver.solve(goal, seed)
                runs.append((time.perf_counter() - t, r))
        rb, ru = runs_b[0][1], runs_u[0][1]
        assert rb.iterations == ru.iterations and np.array_equal(rb.q, ru.q), "not the same search"
        tb.append(min(t for t, _ in runs_b))
        tu.append(min(t for t, _ in runs_u))
        ok_b, ok_u = ok_b + rb.success, ok_u + ru.success
    b = (ok_b, 1e3 * np.mean(tb), 1e3 * np.median(tb))
    u = (ok_u, 1e3 * np.mean(tu), 1e3 * np.median(tu))
    good = u[1] <= USER_SLACK * b[1]
    row(robot, workload, "ours, tip on a plane + built-in posture (least of 3)", count, b)
    row(robot, workload, "ours, tip on a plane + compiled user posture (least of 3)", count, u,
        f"mean <= {USER_SLACK:.2f} x built-in: {'yes' if good else 'NO'}")
    return [] if good else [f"{robot} {workload} compiled user term slower than built-in"]


if __name__ == "__main__":
    sys.exit(main())
