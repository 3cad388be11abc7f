"""Machine description, markdown tables, JSON and the PNG plot of a benchmark run."""

from __future__ import annotations

import datetime
import json
import math
import os
import platform
import subprocess
import sys

import numpy as np

PEER_ORDER = ("ours", "ours_numpy", "tracik", "ikpy", "pinocchio")
COLORS = {"ours": "tab:blue", "ours_numpy": "tab:cyan", "tracik": "tab:orange",
          "ikpy": "tab:green", "pinocchio": "tab:red"}


def machine() -> dict:
    """Platform, CPU model, core count, Python and numpy versions, load average."""
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            cpu = next((ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")),
                       cpu)
    except OSError:
        pass
    return {"platform": platform.platform(), "cpu": cpu, "nproc": os.cpu_count(),
            "python": sys.version.split()[0], "numpy": np.__version__,
            "date": datetime.datetime.now().isoformat(timespec="seconds"),
            "loadavg_start": list(os.getloadavg()), "code": code_version()}


def code_version() -> str:
    """``HEAD`` of the repository, and the core files that differ from it (measured as is)."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    try:
        head = subprocess.run(["git", "-C", root, "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", root, "status", "--porcelain", "blind_search_ik"],
                               capture_output=True, text=True, timeout=10).stdout.split("\n")
    except (OSError, subprocess.SubprocessError):
        return "unknown (no git)"
    changed = [ln[3:] for ln in dirty if ln.strip()]
    return f"{head or 'unknown'}" + (f" + uncommitted {', '.join(changed)}" if changed else "")


def _fmt(v, digits=0):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.{digits}f}"


def main_table(cells) -> str:
    """One row per workload, robot and peer."""
    head = ("| workload | robot | dof | peer | solves | success % | median µs | p95 µs "
            "| median CPU µs | slowest path median µs | max jump rad | iters median / mean "
            "| note |")
    rows = [head, "|" + "---|" * 13]
    for c in cells:
        worst = max(c["path_median_us"]) if c.get("path_median_us") else None
        rows.append(
            f"| {c['workload']} | {c['robot']} | {c['dof']} | {c['peer']} | {c.get('n', 0)} "
            f"| {_fmt(c.get('success_pct'), 1)} | {_fmt(c.get('median_us'))} "
            f"| {_fmt(c.get('p95_us'))} | {_fmt(c.get('median_cpu_us'))} | {_fmt(worst)} "
            f"| {_fmt(c.get('max_joint_jump'), 4)} "
            f"| {_fmt(c.get('median_iterations'))} / {_fmt(c.get('mean_iterations'), 2)} "
            f"| {c.get('note', '')} |")
    return "\n".join(rows)


def _ratio(a, b, key):
    return a[key] / b[key] if a.get(key) and b.get(key) else None


def ratios(cells) -> dict:
    """Ours / TRAC-IK per workload and robot, with geometric means.

    The ratios are of the medians (wall, CPU) and p95s over all solves, and,
    for path workloads, of each path's median: ``worst_path`` is the largest
    of those (the stateless bar holds on every path).

    Returns:
        ``{workload: {robot or "geomean": {"wall", "cpu", "p95", "worst_path"}}}``.
    """
    out = {}
    for wl in dict.fromkeys(c["workload"] for c in cells):
        by = {(c["robot"], c["peer"]): c for c in cells if c["workload"] == wl}
        per = {}
        for robot in dict.fromkeys(c["robot"] for c in cells if c["workload"] == wl):
            a, b = by.get((robot, "ours"), {}), by.get((robot, "tracik"), {})
            if not (a.get("median_us") and b.get("median_us")):
                continue
            per[robot] = {"wall": _ratio(a, b, "median_us"), "cpu": _ratio(a, b, "median_cpu_us"),
                          "p95": _ratio(a, b, "p95_us"), "worst_path": None}
            pa, pb = a.get("path_median_us") or [], b.get("path_median_us") or []
            if pa and pb:
                per[robot]["worst_path"] = max(x / y for x, y in zip(pa, pb))
        if per:
            per["geomean"] = {k: _geomean([r[k] for r in per.values()])
                              for k in ("wall", "cpu", "p95", "worst_path")}
            per["geomean"]["worst_path"] = max((r["worst_path"] for r in per.values()
                                                if r["worst_path"]), default=None)
        out[wl] = per
    return out


def _geomean(values):
    values = [v for v in values if v]
    return float(np.exp(np.mean(np.log(values)))) if values else None


def ratio_table(rat) -> str:
    rows = ["| workload | robot | ours / tracik: median wall | median CPU | p95 wall "
            "| slowest path (path medians) |", "|---|---|---|---|---|---|"]
    for wl, per in rat.items():
        rows += [f"| {wl} | {robot if robot != 'geomean' else 'geomean (worst path: max)'} "
                 f"| {_fmt(r['wall'], 2)}x | {_fmt(r['cpu'], 2)}x | {_fmt(r['p95'], 2)}x "
                 f"| {_fmt(r['worst_path'], 2)}{'x' if r['worst_path'] else ''} |"
                 for robot, r in per.items()]
    return "\n".join(rows)


def bars_table(cells, rat) -> str:
    """One row per robot against the speed bars: ratios to TRAC-IK, success, jumps, iterations."""
    by = {(c["workload"], c["robot"], c["peer"]): c for c in cells}
    robots = list(dict.fromkeys(c["robot"] for c in cells))
    rows = ["| robot (dof, continuous) | tracking x | stateless x (slowest path) "
            "| stateless iters median | far x | far ok % ours / tracik | overhead µs ours / tracik "
            "| max jump rad tracking / stateless |", "|" + "---|" * 8]

    def r(wl, robot, key="wall"):
        return _fmt((rat.get(wl, {}).get(robot) or {}).get(key), 2)

    for robot in robots:
        o = {wl: by.get((wl, robot, "ours"), {}) for wl in ("tracking", "stateless", "far",
                                                             "overhead")}
        t = {wl: by.get((wl, robot, "tracik"), {}) for wl in ("far", "overhead")}
        any_c = next(c for c in cells if c["robot"] == robot)
        rows.append(
            f"| {robot} ({any_c['dof']}, {any_c.get('continuous', 0)}) | {r('tracking', robot)} "
            f"| {r('stateless', robot)} ({r('stateless', robot, 'worst_path')}) "
            f"| {_fmt(o['stateless'].get('median_iterations'))} | {r('far', robot)} "
            f"| {_fmt(o['far'].get('success_pct'), 1)} / {_fmt(t['far'].get('success_pct'), 1)} "
            f"| {_fmt(o['overhead'].get('median_us'))} / {_fmt(t['overhead'].get('median_us'))} "
            f"| {_fmt(o['tracking'].get('max_joint_jump'), 4)} / "
            f"{_fmt(o['stateless'].get('max_joint_jump'), 4)} |")
    return "\n".join(rows)


def scaling_table(scal) -> str:
    """One row per chain length: ours per pose and per iteration, peers per pose."""
    peers = [p for p in PEER_ORDER if any(s["peer"] == p for s in scal)]
    head = "| n | ours µs/iter | ours iters | " + " | ".join(f"{p} µs/pose (ok %)" for p in peers)
    rows = [head + " |", "|" + "---|" * (3 + len(peers))]
    for n in sorted({s["n_joints"] for s in scal}):
        by = {s["peer"]: s for s in scal if s["n_joints"] == n}
        o = by.get("ours", {})
        cols = [f"{_fmt(by[p].get('median_us'))} ({_fmt(by[p].get('success_pct'))})"
                if p in by and by[p].get("n") else "-" for p in peers]
        rows.append(f"| {n} | {_fmt(o.get('median_us_per_iteration'), 1)} "
                    f"| {_fmt(o.get('median_iterations'))} | " + " | ".join(cols) + " |")
    return "\n".join(rows)


def header(info, counts, peers, notes) -> str:
    m = info["machine"]
    load = " ".join(f"{x:.2f}" for x in m["loadavg_start"]) + " at start"
    if m.get("loadavg_end"):
        load += ", " + " ".join(f"{x:.2f}" for x in m["loadavg_end"]) + " at end"
    lines = [f"Machine: {m['platform']}; CPU {m['cpu']}; nproc {m['nproc']}; "
             f"Python {m['python']}; numpy {m['numpy']}; {m['date']}; load average {load} "
             "(shared 2-core machine: absolute times are noisy, same-run ratios count).",
             f"Code measured: {m['code']}",
             "Counts: " + ", ".join(f"{k}={v}" for k, v in counts.items()),
             "Peers: " + ", ".join(f"{k} {v}" for k, v in peers.items())]
    lines += [f"NOTE: {n}" for n in notes]
    return "\n\n".join(lines)


def write(out_dir, info, cells, scal, rat) -> str:
    """Write results.md and results.json; return the markdown."""
    md = "\n\n".join([
        "# blind_search_ik benchmark", header(info, info["counts"], info["peers"], info["notes"]),
        "## Tracking and far targets",
        "Times are per solve over all solves (failures included): wall time, and the "
        "process CPU time (all threads; less disturbed by other load). Success is judged by "
        "one FK check (ours) for every peer: 2e-5 m, 1e-4 rad, inside the limits. "
        "Max jump: largest joint change between consecutive successful tracking answers.",
        main_table(cells), "## Ratio to TRAC-IK", ratio_table(rat),
        "## Per robot, against the speed bars",
        "x: ours / TRAC-IK, medians of wall time in the same run; slowest path: the largest "
        "ratio of per-path medians. Continuous joints count as solved only within pi of the "
        "seed. Overhead: a target the seed already meets (the fixed cost of a call).",
        bars_table(cells, rat),
        "## Scaling (snake chains, tracking workload)", scaling_table(scal)]) + "\n"
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "results.md"), "w", encoding="utf-8") as f:
        f.write(md)
    with open(os.path.join(out_dir, "results.json"), "w", encoding="utf-8") as f:
        json.dump({**info, "cells": cells, "scaling": scal, "ratios": rat}, f, indent=1)
    return md
