"""The node's periodic status, with no ROS import: counters and the last window.

The controller adds every finished target to an :class:`OutcomeWindow`; once
per period the node takes the window and :func:`status_report` turns it and
the counters into one level, message and key/value list, the way a
diagnostic_updater task does.
"""

from __future__ import annotations

import numpy as np

OK, WARN, ERROR = 0, 1, 2
COUNTERS = ("received", "solved", "failed", "rejected", "dropped", "stopped", "overruns")


class OutcomeWindow:
    """The finished targets since the last :meth:`take`: their kind and solve time."""

    def __init__(self):
        self._kinds: list = []
        self._times: list = []

    def add(self, kind: str, solve_time: float | None) -> None:
        """Record one finished target.

        Args:
            kind: ``"solved"``, ``"failed"``, ``"rejected"`` or ``"stopped"``.
            solve_time: its total solve time [s], or None if nothing was solved.
        """
        self._kinds.append(kind)
        if solve_time is not None:
            self._times.append(float(solve_time))

    def take(self) -> tuple:
        """``(kinds, solve_times [s])`` since the last call; the window starts anew."""
        out = (self._kinds, self._times)
        self._kinds, self._times = [], []
        return out


def status_report(stats: dict, kinds: list, times: list, period: float,
                  error: str = "") -> tuple:
    """Level, message and values of one periodic status.

    Args:
        stats: the controller's counters since start (:data:`COUNTERS`).
        kinds: the kinds of the targets finished in the window.
        times: their solve times [s].
        period: the window's length [s].
        error: why the node cannot work now (no robot model, stale joint
            states), or ``""``.

    Returns:
        ``(level, message, values)``: level ``OK``, ``WARN`` (a target of the
        window raised the flag) or ``ERROR`` (``error`` is set); values is a
        list of ``(key, text)``.
    """
    bad = [k for k in kinds if k != "solved"]
    if error:
        level, message = ERROR, error
    elif bad:
        level = WARN
        message = f"{len(bad)} of {len(kinds)} targets in the last {period:g} s raised the flag"
    else:
        level = OK
        message = (f"{len(kinds)} targets solved in the last {period:g} s" if kinds
                   else "ready, no targets in the last window")
    values = [(f"targets_{k}" if k != "overruns" else "servo_overruns", str(stats.get(k, 0)))
              for k in COUNTERS]
    values.append(("window_s", f"{period:g}"))
    values.append(("window_targets", str(len(kinds))))
    rate = f"{(len(kinds) - len(bad)) / len(kinds):.4g}" if kinds else "n/a"
    values.append(("window_success_rate", rate))
    for q in (50, 99):
        text = f"{np.percentile(np.array(times) * 1e3, q):.4g}" if times else "n/a"
        values.append((f"window_solve_time_p{q}_ms", text))
    return level, message, values


__all__ = ["OK", "WARN", "ERROR", "COUNTERS", "OutcomeWindow", "status_report"]
