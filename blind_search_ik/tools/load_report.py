"""Figures, pass marks and the printed report of ``blind-search-ik load`` (no ROS import)."""

from __future__ import annotations

import math
import os

import numpy as np

WINDOW = 10.0  # [s] windows in which the node must have answered
P99_LIMIT_MS = 20.0
RSS_LIMIT_PCT = 10.0


def rss_kib(pid: int) -> int:
    """Resident set size [KiB] of a process (-1 if it is gone)."""
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return -1


def _pct(values, qs=(50, 99, 100)) -> dict:
    """Percentiles ``qs`` of ``values`` (NaN when empty), keys ``p50``, ``p99``, ``max``."""
    a = np.asarray(values, dtype=float)
    names = {100: "max"}
    return {names.get(q, f"p{q}"): float(np.percentile(a, q)) if a.size else math.nan
            for q in qs}


def _windows(times_ns, start_ns: int, end_ns: int) -> list:
    """Counts of ``times_ns`` in each whole WINDOW from ``start_ns`` (a last part of at
    least half a window counts too; the answers to the last requests of the span may land
    just after it)."""
    span = (end_ns - start_ns) * 1e-9
    n = int(span // WINDOW) + (1 if span % WINDOW >= WINDOW / 2 else 0)
    t = (np.asarray(times_ns, dtype=np.int64) - start_ns) * 1e-9
    return [int(np.count_nonzero((t >= i * WINDOW) & (t < (i + 1) * WINDOW))) for i in range(n)]


def summarise(raw: dict) -> dict:
    """The figures of one run from :func:`load.run`'s raw measurements."""
    from ..app.outcomes import CODE_NAMES

    info, tmp = raw["info"], raw["tmp"]
    start, end = info["start_ns"], info["end_ns"]
    sent = np.load(os.path.join(tmp, "targets.npy"))
    sent = sent[(sent >= start) & (sent < end)]  # the measured span (not the warm-up)
    res = np.load(os.path.join(tmp, "results.npz"))
    ours = np.isin(res["stamp"], sent)
    lat = (res["receipt"][ours] - res["stamp"][ours]) * 1e-6
    codes = res["code"][ours]
    solved = codes == 1
    by_code = {CODE_NAMES.get(int(c), str(int(c))): int(np.count_nonzero(codes == c))
               for c in np.unique(codes)}
    call_lat, call_done, call_codes, calls_sent, call_solve = [], [], {}, 0, []
    for sent_calls, done in raw["callers"]:
        calls_sent += len(sent_calls)
        calls_sent -= sum(1 for t in sent_calls.values() if not start <= t < end)
        for k, (t, code, solve_time) in done.items():
            if not start <= sent_calls[k] < end:
                continue
            call_lat.append((t - sent_calls[k]) * 1e-6)
            call_solve.append(solve_time * 1e3)
            call_done.append(t)
            name = CODE_NAMES.get(code, str(code))
            call_codes[name] = call_codes.get(name, 0) + 1
    rss = [r for _, r in raw["rss"]]
    params = raw["params"]
    return {
        **info,
        "targets_sent": int(sent.size), "targets_answered": int(np.count_nonzero(ours)),
        "targets_answered_twice": int(np.count_nonzero(ours)) - int(np.unique(
            res["stamp"][ours]).size),
        "target_codes": by_code, "flags_raised": int(res["flags"][1]),
        "flags_false": int(res["flags"][0]),
        "target_latency_ms": _pct(lat), "solved_target_latency_ms": _pct(lat[solved]),
        "calls_sent": calls_sent, "calls_answered": len(call_lat), "call_codes": call_codes,
        "call_latency_ms": _pct(call_lat), "call_solve_time_ms": _pct(call_solve),
        "kills": raw["kills"],
        "parameter_changes": len(params),
        "parameter_changes_accepted": sum(1 for p in params if p[1]),
        "parameter_change_ms": _pct([1e3 * p[2] for p in params]),
        "rss_kib_start": rss[0] if rss else -1, "rss_kib_end": rss[-1] if rss else -1,
        "rss_kib_min_max": (min(rss), max(rss)) if rss else None,
        "target_answers_per_window": _windows(res["receipt"][ours], start, end),
        "call_answers_per_window": _windows(call_done, start, end),
    }


def pass_marks(f: dict) -> list:
    """The pass marks that failed (empty: all passed), each with what was measured."""
    failed = []
    if not f.get("node_alive_at_end") or f.get("node_exit_code") != 0 or f.get(
            "node_stderr_tracebacks"):
        failed.append(f"crash: node alive at the end {f.get('node_alive_at_end')}, exit code "
                      f"{f.get('node_exit_code')}, tracebacks {f.get('node_stderr_tracebacks')}")
    r0, r1 = f["rss_kib_start"], f["rss_kib_end"]
    growth = 100.0 * (r1 - r0) / r0 if r0 > 0 else math.inf
    f["rss_change_pct"] = growth
    if not abs(growth) <= RSS_LIMIT_PCT:
        failed.append(f"RSS {r0} -> {r1} KiB ({growth:+.1f} %, limit {RSS_LIMIT_PCT:g} %)")
    for key in ("target_latency_ms", "call_latency_ms"):
        p99 = f[key]["p99"]
        if not p99 < P99_LIMIT_MS:
            failed.append(f"{key} p99 {p99:.1f} ms (limit {P99_LIMIT_MS:g} ms)")
    for key in ("target_answers_per_window", "call_answers_per_window"):
        if not f[key] or min(f[key]) == 0:
            failed.append(f"{key} has an empty {WINDOW:g} s window: {f[key]}")
    if f["parameter_changes_accepted"] != f["parameter_changes"] or not f["parameter_changes"]:
        failed.append(f"parameter changes accepted {f['parameter_changes_accepted']} of "
                      f"{f['parameter_changes']}")
    codes = f.get("role_exit_codes") or {}
    ended = [codes.get("targets"), codes.get("results")] + [
        c for c in codes.get("calls", []) if c != -9]  # -9: a caller this run killed
    if any(c not in (0, None) for c in ended):
        failed.append(f"a load role did not end cleanly on SIGINT: exit codes {codes}")
    if any(k is None for k in f["kills"]):
        failed.append(f"a caller could not be killed while a call was in flight: {f['kills']}")
    return failed


def format_report(f: dict, failed: list) -> str:
    """The printed report: where and when, what was measured, the pass marks."""
    lines = [f"{k}: {v}" for k, v in f.items() if k not in ("start_ns", "end_ns")]
    lines.append("pass marks: " + ("all passed" if not failed else "FAILED"))
    lines += [f"  FAILED: {why}" for why in failed]
    return "\n".join(lines)


__all__ = ["WINDOW", "rss_kib", "summarise", "pass_marks", "format_report"]
