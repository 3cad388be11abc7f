"""How the controller finishes a target, with no ROS import: its counters and window, the
flag through the ``emit_outcome`` sink, then its outcome (code, joints, errors) through
the ``emit_result`` sink, once per target.

:class:`TargetOutcomes` is the part of
:class:`~blind_search_ik.app.controller.IkController` that does it (which sets ``setup``,
``settings``, ``stats``, ``window``, ``_solvers``, ``_fk_cache``, ``_emit_outcome``,
``_emit_result`` and ``results_wanted``, and has ``current_q``).
"""

from __future__ import annotations

import numpy as np

from . import outcomes as oc
from .jobs import Job
from .motion import outcome_values
from .outcomes import kind_code


class TargetOutcomes:
    """Finishing targets: the flag, then the outcome (see the module)."""

    def _end(self, job, kind: str, reason: str, solves: list, code: int | None = None,
             q=None) -> None:
        """Finish a target: count it, add it to the window, emit its flag, then its outcome.

        Args:
            job: the target (``info`` for the flag's values, ``tag`` for its outcome).
            kind: ``"solved"``, ``"failed"``, ``"rejected"`` or ``"stopped"``.
            reason: why (the solver's reason, or why it was refused or stopped).
            solves: the SearchResults spent on it.
            code: its outcome code; None: :func:`outcomes.kind_code` of kind and reason.
            q: the joints its outcome reports; None: the last solve's, else the current.
        """
        self.stats[kind] += 1
        self.window.add(kind, sum(r.solve_time for r in solves) if solves else None)
        ok, rejected = kind == "solved", kind == "rejected"
        values = outcome_values(ok, rejected, reason, dict(job.info, mode=self.settings.mode),
                                solves, self.stats)
        values["outcome"] = kind
        code = kind_code(kind, reason) if code is None else code
        values["code"] = code
        self._emit_outcome(ok, rejected, reason, values)
        self._result(job, code, reason, solves, q)

    def _preempt(self, job: Job, why: str, q=None, solves=()) -> None:
        """A superseded target: its outcome (PREEMPTED) only, no flag."""
        self._result(job, oc.PREEMPTED, why, list(solves), q)

    def _tip_pose(self, chain, q) -> np.ndarray:
        """``T_base_tip (4, 4)`` of ``q (n,)``: by the direct solver's kernels when it is of
        this chain (compiled: a few us, against about 30 us for ``chain.fk``)."""
        solver = getattr(self._solvers[0], "solver", None) if self._solvers else None
        if solver is not None and solver.chain is chain:
            return solver.backend.fk_batch(q[None])[0]
        return chain.fk(q)

    def _result(self, job: Job, code: int, message: str, solves: list, q=None) -> None:
        """Emit a target's outcome: the joints are ``q``, else the last solve's, else the
        current ones, with their errors against the target (NaN for a rejected one)."""
        if self._emit_result is None or not self.results_wanted():
            return
        if job.setup is None:
            self._emit_result(job.tag, oc.no_robot_outcome(code, message))
            return
        chain = job.setup.chain
        if q is None:
            q = solves[-1].q if solves else (self.current_q() if job.setup is self.setup
                                              else chain.mid)
        T_tip = None
        if job.T is not None:  # a burst reports the same joints many times: FK them once
            cached = self._fk_cache
            if cached is not None and cached[0] is chain and np.array_equal(cached[1], q):
                T_tip = cached[2]
            else:
                T_tip = self._tip_pose(chain, chain.clamp(np.asarray(q, dtype=float)))
                self._fk_cache = (chain, np.array(q, dtype=float), T_tip)
        self._emit_result(job.tag, oc.make_outcome(chain, code, message, q, job.T, solves,
                                                   T_tip, job.goal is not None, job.point))


__all__ = ["TargetOutcomes"]
