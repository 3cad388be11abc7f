"""Pinning the benchmark process to one core (see bench/README.md, "Choices")."""

from __future__ import annotations

import os
import time


def idlest_cpu(allowed) -> int:
    """The allowed core with the most idle time over 0.3 s (from /proc/stat)."""
    def idle():
        with open("/proc/stat", encoding="utf-8") as f:
            rows = [ln.split() for ln in f if ln.startswith("cpu") and ln[3].isdigit()]
        return {int(r[0][3:]): int(r[4]) + int(r[5]) for r in rows}
    try:
        a = idle()
        time.sleep(0.3)
        b = idle()
        return max(allowed, key=lambda c: b.get(c, 0) - a.get(c, 0))
    except (OSError, ValueError, IndexError):
        return max(allowed)


def pin_cpu(cpu):
    """Pin this process (and the threads it starts) to one core; return the core or None."""
    if cpu == -1 or not hasattr(os, "sched_setaffinity"):
        return None
    cpu = idlest_cpu(os.sched_getaffinity(0)) if cpu is None else cpu
    os.sched_setaffinity(0, {cpu})
    return cpu
