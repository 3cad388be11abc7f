"""Outcome codes of a finished target or IK question, with no ROS import.

The codes are MoveIt's ``MoveItErrorCodes`` values, as plain ints; they mirror
the constants of ``blind_search_ik_interfaces/msg/IkResult`` (a test checks that
they are equal). :func:`outcome_code` maps the solver's reason text to a code,
and :class:`IkOutcome` is what the node publishes on ``ik_result`` and answers
on ``compute_ik``.

How a ``target_pose`` message finishes, and its code on ``ik_result``
(:func:`kind_code`; the controller passes the rejection codes itself):

======================================  ===========================  ==============
the target                              ``ik_error`` (flag)          code
======================================  ===========================  ==============
solved                                  False                        SUCCESS
failed (solver or setpoint checks)      True                         :func:`outcome_code`
rejected: NaN, zero or non-unit quat    True                         INVALID_GOAL_CONSTRAINTS
rejected: unknown frame                 True                         FRAME_TRANSFORM_FAILURE
rejected: "no robot model yet"          True                         FAILURE
rejected: "no joint_states yet"         True                         INVALID_ROBOT_STATE
stopped (``~/stop``)                    True ("stopped")             PREEMPTED
superseded by a newer target, a mode    none (``ik_error``           PREEMPTED
change, or a robot replaced before      unchanged)
its solve
robot replaced during its motion or     True                         PREEMPTED
its direct solve
paused (stale joint_states)             True, not final: no result   none
======================================  ===========================  ==============

"no joint_states yet" is INVALID_ROBOT_STATE: the robot's state (its measured
joints) is what is missing, as for a bad seed of ``compute_ik``; a robot model
that has not arrived is FAILURE.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.chain import Chain
from ..core.result import AT_LIMITS, INVALID_TARGET, NOT_CONVERGED, OUT_OF_REACH
from ..core.search.problem import TIME_SPENT

SUCCESS = 1
FAILURE = 99999
NO_IK_SOLUTION = -31
TIMED_OUT = -6
PREEMPTED = -7
INVALID_GOAL_CONSTRAINTS = -16
INVALID_ROBOT_STATE = -17
FRAME_TRANSFORM_FAILURE = -21
GOAL_IN_COLLISION = -12

CODE_NAMES = {SUCCESS: "SUCCESS", FAILURE: "FAILURE", NO_IK_SOLUTION: "NO_IK_SOLUTION",
              TIMED_OUT: "TIMED_OUT", PREEMPTED: "PREEMPTED",
              INVALID_GOAL_CONSTRAINTS: "INVALID_GOAL_CONSTRAINTS",
              INVALID_ROBOT_STATE: "INVALID_ROBOT_STATE",
              FRAME_TRANSFORM_FAILURE: "FRAME_TRANSFORM_FAILURE",
              GOAL_IN_COLLISION: "GOAL_IN_COLLISION"}
# The start of every refusal of an answer, or a motion, in collision (app.collision_setup).
IN_COLLISION = "answer refused: collision"

NO_MODEL = "no robot model yet"
NO_JOINT_STATES = ("no joint_states yet: targets wait for the measured joints "
                   "(use_joint_states)")

# uint32 field of the messages
_MAX_ITERATIONS = 2 ** 32 - 1


def outcome_code(ok: bool, reason: str) -> int:
    """The code of a solve (or a servo run) from its success and its reason text.

    * ``SUCCESS`` when ``ok``;
    * ``TIMED_OUT`` for "not converged: time budget spent ...";
    * ``NO_IK_SOLUTION`` for the other "not converged" reasons (iteration
      budget, cmax), "out of reach" and "held at the joint limits";
    * ``INVALID_GOAL_CONSTRAINTS`` for "invalid target" (a matrix that is not
      a rigid transform);
    * ``GOAL_IN_COLLISION`` for "answer refused: collision ..." (the exact check);
    * ``FAILURE`` for anything else (for example a setpoint that failed the checks).
    """
    if ok:
        return SUCCESS
    if reason.startswith(NOT_CONVERGED):
        return TIMED_OUT if reason[len(NOT_CONVERGED):].lstrip(": ").startswith(TIME_SPENT) \
            else NO_IK_SOLUTION
    if reason.startswith((OUT_OF_REACH, AT_LIMITS)):
        return NO_IK_SOLUTION
    if reason.startswith(INVALID_TARGET):
        return INVALID_GOAL_CONSTRAINTS
    if reason.startswith(IN_COLLISION):
        return GOAL_IN_COLLISION
    return FAILURE


def kind_code(kind: str, reason: str) -> int:
    """The code of a finished target from the controller's kind and reason.

    ``solved`` -> SUCCESS; ``stopped`` -> PREEMPTED; a rejection for no robot
    model -> FAILURE, for no joint_states -> INVALID_ROBOT_STATE; else
    :func:`outcome_code` of the reason ("invalid target: ..." ->
    INVALID_GOAL_CONSTRAINTS).
    """
    if kind == "solved":
        return SUCCESS
    if kind == "stopped":
        return PREEMPTED
    if reason.startswith(NO_MODEL):
        return FAILURE
    if reason.startswith(NO_JOINT_STATES):
        return INVALID_ROBOT_STATE
    return outcome_code(False, reason)


@dataclass(frozen=True)
class IkOutcome:
    """One answer: a code, a message and the joints, with their real errors.

    Attributes:
        code: one of the codes above.
        message: ``"converged"`` or why not (the solver's reason, or why the
            target or seed was refused), plus notes such as a clamped seed.
        joint_names: the chain's joint names, base to tip.
        positions: ``(n,)`` the solution, a best effort on failure (the
            current joints when nothing was solved); finite and within limits.
        position_error: distance [m] from the tip at ``positions`` to the
            target (forward kinematics); NaN when the target could not be used.
        orientation_error: angle [rad] between the tip's and the target's axes
            at ``positions``; NaN when the target could not be used.
        iterations: search iterations spent on the target.
        solve_time: wall time of the solves [s].
        term_errors: ``((name, error), ...)`` of a goal's terms at ``positions`` (empty
            for a plain pose target).
    """

    code: int
    message: str
    joint_names: tuple
    positions: np.ndarray
    position_error: float
    orientation_error: float
    iterations: int = 0
    solve_time: float = 0.0
    term_errors: tuple = ()

    @property
    def code_name(self) -> str:
        """The constant's name, e.g. ``"NO_IK_SOLUTION"``."""
        return CODE_NAMES.get(self.code, str(self.code))


def pose_errors(T_tip: np.ndarray, T: np.ndarray) -> tuple:
    """``(position error [m], orientation error [rad])`` of one tip pose against ``T``:
    :func:`pose_error.position_error` and :func:`pose_error.orientation_error` for a
    single pose, in plain floats (this runs for every target: Python floats of the two
    poses cost less than numpy's per-element indexing)."""
    (a0, a1, a2, a3), (b0, b1, b2, b3), (c0, c1, c2, c3), _ = np.asarray(T_tip).tolist()
    (d0, d1, d2, d3), (e0, e1, e2, e3), (f0, f1, f2, f3), _ = np.asarray(T).tolist()
    dx, dy, dz = d3 - a3, e3 - b3, f3 - c3
    # R = T_tip[:3, :3].T @ T[:3, :3]: its trace and the off-diagonal differences
    r00, r11, r22 = a0 * d0 + b0 * e0 + c0 * f0, a1 * d1 + b1 * e1 + c1 * f1, \
        a2 * d2 + b2 * e2 + c2 * f2
    vx = (a2 * d1 + b2 * e1 + c2 * f1) - (a1 * d2 + b1 * e2 + c1 * f2)
    vy = (a0 * d2 + b0 * e2 + c0 * f2) - (a2 * d0 + b2 * e0 + c2 * f0)
    vz = (a1 * d0 + b1 * e0 + c1 * f0) - (a0 * d1 + b0 * e1 + c0 * f1)
    return (math.sqrt(dx * dx + dy * dy + dz * dz),
            math.atan2(0.5 * math.sqrt(vx * vx + vy * vy + vz * vz),
                       0.5 * (r00 + r11 + r22 - 1.0)))


def make_outcome(chain: Chain, code: int, message: str, q, T=None, solves=(),
                 T_tip=None, goal: bool = False, point: bool = False) -> IkOutcome:
    """An :class:`IkOutcome` whose errors are the forward kinematics of ``q`` against ``T``.

    Args:
        chain: the chain ``q`` is for.
        code: the outcome code.
        message: the outcome text.
        q: ``(n,)`` the joints to report (clamped into the limits here).
        T: ``(4, 4)`` target in the chain's base frame, or None when there is
            none (errors NaN).
        solves: the SearchResults spent on the target (iterations, solve time).
        T_tip: ``chain.fk(q)`` if the caller has it already.
        goal: the target was a goal: the last solve's ``term_errors`` are reported.
        point: ``T`` is a point's translation: the orientation error is NaN.
    """
    q = chain.clamp(np.asarray(q, dtype=float))
    p_err = o_err = math.nan
    if T is not None:
        p_err, o_err = pose_errors(chain.fk(q) if T_tip is None else T_tip, T)
    if point:
        o_err = math.nan
    iterations = min(sum(int(r.iterations) for r in solves), _MAX_ITERATIONS)
    errors = ()
    if goal and solves:
        errors = tuple((str(k), float(v)) for k, v in
                       (getattr(solves[-1], "term_errors", None) or {}).items())
    q.setflags(write=False)
    return IkOutcome(int(code), message, tuple(chain.joint_names), q, p_err, o_err,
                     iterations, float(sum(r.solve_time for r in solves)), errors)


def no_robot_outcome(code: int, message: str) -> IkOutcome:
    """An outcome when there is no robot model: no joints, NaN errors."""
    q = np.zeros(0)
    q.setflags(write=False)
    return IkOutcome(int(code), message, (), q, math.nan, math.nan)


__all__ = ["NO_MODEL", "NO_JOINT_STATES", "kind_code", "no_robot_outcome",
           "SUCCESS", "FAILURE", "NO_IK_SOLUTION", "TIMED_OUT", "PREEMPTED", "GOAL_IN_COLLISION",
           "INVALID_GOAL_CONSTRAINTS", "INVALID_ROBOT_STATE", "FRAME_TRANSFORM_FAILURE",
           "CODE_NAMES", "outcome_code", "IkOutcome", "pose_errors", "make_outcome"]
