"""IK questions (the ``compute_ik`` service) answered without moving anything; no ROS import.

A question is a target pose in a frame, or a goal's terms (:class:`.goals.TermRequest`),
an optional seed by joint name and an optional time budget. :class:`QueryAnswerer`
answers it with its own solver (never the controller's), from a
:class:`~.controller.Snapshot` of the node's state taken under the controller's lock, and
checks the answer like a setpoint (:func:`motion.setpoint_problem`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.config import SearchConfig
from ..core.search import BlindSearchSolver
from . import outcomes as oc
from .collision_setup import answer_refusal, failure_refusal, with_clearance
from .goals import request_goal
from .motion import setpoint_problem
from .targets import UnknownFrame, frame_transform, pose_matrix, pose_problem


@dataclass(frozen=True)
class IkQuery:
    """One question, in plain values.

    Attributes:
        position: ``(3,)`` target position [m] in ``frame_id``.
        quat_xyzw: ``(4,)`` target orientation (ROS order).
        frame_id: the target's frame (see :func:`targets.frame_transform`).
        seed_names: joint names of the seed; empty (with ``seed_positions``
            empty): the node's current joints.
        seed_positions: positions of the seed [rad or m], one per name.
        timeout: time budget [s]; 0: the node's own ``timeout``.
        terms: :class:`~.goals.TermRequest` s; empty: the pose above is the goal, else
            the pose is not used.
        avoid_collisions: with the node's collision checking on, the answer keeps
            ``collision_margin`` (else GOAL_IN_COLLISION); False: collision-blind. Without
            checking on, it changes nothing.
    """

    position: tuple
    quat_xyzw: tuple
    frame_id: str = ""
    seed_names: tuple = ()
    seed_positions: tuple = ()
    timeout: float = 0.0
    terms: tuple = ()
    avoid_collisions: bool = True


def seed_joints(chain, names, positions, current):
    """The seed of a question, matched by name.

    Args:
        chain: the chain.
        names: joint names of the seed (any order; names the chain does not
            use are ignored).
        positions: one value per name [rad or m].
        current: ``(n,)`` the node's current joints, used when both are empty.

    Returns:
        ``(q (n,) or None, problem, clamped)``: the seed within the limits;
        ``problem`` says why there is none (lengths differ, duplicate names,
        missing chain joints, NaN or inf); ``clamped`` lists the joints that
        were outside their limits and were clamped.
    """
    names, positions = list(names), [float(v) for v in positions]
    if not names and not positions:
        return np.array(current, dtype=float), "", []
    if len(names) != len(positions):
        return None, (f"the seed has {len(names)} names but {len(positions)} positions; the "
                      "lengths must match"), []
    if len(set(names)) != len(names):
        return None, f"duplicate joint names in the seed: {names}", []
    given = dict(zip(names, positions))
    missing = [n for n in chain.joint_names if n not in given]
    if missing:
        return None, (f"the seed lacks chain joints {missing}; it must name every joint of "
                      f"{list(chain.joint_names)} (got {names})"), []
    q = np.array([given[n] for n in chain.joint_names])
    bad = [n for n, v in zip(chain.joint_names, q) if not math.isfinite(v)]
    if bad:
        return None, f"NaN or inf seed positions for joints {bad}", []
    q_in = chain.clamp(q)
    clamped = [n for n, a, b in zip(chain.joint_names, q, q_in) if a != b]
    return q_in, "", clamped


class QueryAnswerer:
    """Answers IK questions with solvers of its own (one thread at a time).

    The solver is rebuilt when the robot or the configuration changes; one is
    kept per time budget asked for (at most a few). ``solves_started`` counts the
    solves begun (a question's solve is running once it has grown and the answer is
    not back yet).
    """

    _KEEP = 4

    def __init__(self):
        self._setup = None
        self._solvers: dict = {}
        self.solves_started = 0

    def _solver(self, setup, config: SearchConfig) -> BlindSearchSolver:
        if setup is not self._setup:
            self._setup, self._solvers = setup, {}
        solver = self._solvers.get(config)
        if solver is None:
            if len(self._solvers) >= self._KEEP:
                self._solvers.pop(next(iter(self._solvers)))
            solver = self._solvers[config] = BlindSearchSolver(setup.chain, config)
        return solver

    def answer(self, snapshot, query: IkQuery, still_current=None) -> oc.IkOutcome:
        """Answer one question; nothing of the node changes.

        Args:
            snapshot: the node's robot, configuration and joints
                (:meth:`IkController.snapshot`).
            query: the question.
            still_current: ``still_current(snapshot) -> bool``, asked after the
                solve; False (the robot was replaced meanwhile) gives PREEMPTED.

        Returns:
            The outcome: ``SUCCESS``, or the code and message of the failure.
        """
        chain = snapshot.setup.chain

        def refuse(code, message, T=None):
            return oc.make_outcome(chain, code, message, snapshot.q, T)

        T, goal = None, None
        if query.terms:
            try:
                goal = request_goal(query.terms, chain, snapshot.setup.model,
                                    snapshot.frame_joints)
            except UnknownFrame as exc:
                return refuse(oc.FRAME_TRANSFORM_FAILURE, f"invalid goal: {exc}")
            except ValueError as exc:
                return refuse(oc.INVALID_GOAL_CONSTRAINTS, f"invalid goal: {exc}")
        else:
            problem = pose_problem(query.position, query.quat_xyzw)
            if problem:
                return refuse(oc.INVALID_GOAL_CONSTRAINTS, f"invalid target: {problem}")
            T = pose_matrix(query.position, query.quat_xyzw)
            try:
                if query.frame_id.lstrip("/") not in ("", chain.base_link):
                    T = frame_transform(snapshot.setup.model, chain.base_link, query.frame_id,
                                        snapshot.frame_joints) @ T
            except UnknownFrame as exc:
                return refuse(oc.FRAME_TRANSFORM_FAILURE, f"invalid target: {exc}")
        timeout = float(query.timeout)
        config = snapshot.config
        if timeout != 0.0:
            try:
                config = config.replace(timeout=timeout)
            except ValueError as exc:
                return refuse(oc.FAILURE, f"invalid timeout (0 means the node's own "
                                          f"{snapshot.config.timeout:g} s): {exc}", T)
        q0, problem, clamped = seed_joints(chain, query.seed_names, query.seed_positions,
                                           snapshot.q)
        if problem:
            return refuse(oc.INVALID_ROBOT_STATE, f"invalid seed: {problem}", T)
        solver = self._solver(snapshot.setup, config)
        checker = snapshot.checker if query.avoid_collisions else None
        goal = with_clearance(goal, T, checker, config.position_only)
        self.solves_started += 1
        if goal is None:
            result = solver.solve(T, q0)
        else:
            try:
                result = solver.solve(goal, q0)
            except ValueError as exc:  # refused when bound to the chain (a q_ref's length)
                return refuse(oc.INVALID_GOAL_CONSTRAINTS, f"invalid goal: {exc}")
        code, message = oc.outcome_code(result.success, result.reason), result.reason
        collision = answer_refusal(checker, result.q) if result.success else \
            failure_refusal(checker, result)
        if collision:
            code, message = oc.GOAL_IN_COLLISION, collision
        problem = setpoint_problem(chain, result.q)
        if problem:
            code, message = oc.FAILURE, f"the answer failed the setpoint checks: {problem}"
        if clamped:
            message += (f"; the seed was outside the limits and was clamped for joints "
                        f"{clamped}")
        if still_current is not None and not still_current(snapshot):
            code = oc.PREEMPTED
            message = f"robot model replaced during the solve (it had: {message})"
        T_tip = None if T is None else solver.backend.fk_batch(result.q[None])[0]
        return oc.make_outcome(chain, code, message, result.q, T, [result], T_tip,
                               goal=goal is not None)


__all__ = ["IkQuery", "seed_joints", "QueryAnswerer"]
