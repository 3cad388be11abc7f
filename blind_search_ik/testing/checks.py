"""The setpoint invariant, checked on every JointState a test sees.

Independent of the node's own checks: it uses the bundled robots' chains
(matched by joint names) or chains a test registers.
"""

import numpy as np

from blind_search_ik import ROBOTS, load_robot
from blind_search_ik.core.pose_error import orientation_error

LIMIT_EPS = 1e-9


def bundled_chains() -> dict:
    """joint-name tuple -> Chain for every bundled robot."""
    chains = {}
    for name in ROBOTS:
        chain = load_robot(name)[0]
        chains[tuple(chain.joint_names)] = chain
    return chains


def setpoint_problems(chain, q, q_prev=None, max_step=None) -> list:
    """What is wrong with a setpoint: NaN, out of limits, or (servo) too big a step."""
    q = np.asarray(q, dtype=float)
    if q.shape != (chain.n,):
        return [f"expected {chain.n} positions, got {q.shape}"]
    out = []
    if not np.all(np.isfinite(q)):
        out.append(f"not finite: {q.tolist()}")
    if np.any(q < chain.lower - LIMIT_EPS) or np.any(q > chain.upper + LIMIT_EPS):
        out.append(f"outside the limits: {q.tolist()}")
    if q_prev is not None and max_step is not None:
        step = np.abs(q - np.asarray(q_prev, dtype=float))
        if np.any(step > max_step * (1 + 1e-9) + 1e-12):
            out.append(f"step {step.tolist()} exceeds velocity * dt = {max_step.tolist()}")
    return out


def assert_reaches(chain, q, T, position_tolerance, orientation_tolerance=None):
    """Forward kinematics of ``q`` is within the tolerances of target ``T``."""
    T_tip = chain.fk(np.asarray(q, dtype=float))
    p_err = float(np.linalg.norm(T_tip[:3, 3] - T[:3, 3]))
    assert p_err <= position_tolerance * (1 + 1e-6), f"position error {p_err} m"
    if orientation_tolerance is not None:
        o_err = float(orientation_error(T_tip[None], T)[0])
        assert o_err <= orientation_tolerance * (1 + 1e-6), f"orientation error {o_err} rad"


def command_problems(chain, q, prev, vcaps, period) -> list:
    """What is wrong with one position command (chain order), or ``[]``: finite, within the
    limits, and (with ``prev``, the previous command's ``(positions, velocities)``) each joint
    at most ``vcap * period`` from the previous command."""
    out = setpoint_problems(chain, q)
    if out or prev is None:
        return out
    step = np.abs(np.asarray(q, float) - np.asarray(prev[0], float))
    if np.any(step > vcaps * period * (1 + 1e-9) + 1e-12):
        out.append(f"step {step.tolist()} exceeds velocity * dt = {(vcaps * period).tolist()}")
    return out


def trajectory_problems(msg, chain, scale: float, acceleration_time: float) -> list:
    """What is wrong with one JointTrajectory message, or ``[]``.

    Independent of the node's own checks: JTC's validation with Jazzy's defaults (every joint
    of the chain, the last point at rest, strictly increasing times, sizes; the mock
    controller's rules), a zero stamp, every point within the limits and its velocities
    within ``scale`` x the URDF limits, and every cubic JTC samples between two of the
    message's points within the velocity and acceleration caps (the first segment starts
    from the controller's state, which only the controller knows: the mock controller's
    tests check that one).
    """
    from blind_search_ik.app.jtc import JointTrajectory, JtcRules, validate_trajectory
    from blind_search_ik.app.jtc_rules import TrajectoryPoint
    from blind_search_ik.app.jtc_spline import interpolate_between_points

    if chain is None:
        return [f"trajectory with unknown joint names {list(msg.joint_names)}"]
    out = []
    if msg.header.stamp.sec or msg.header.stamp.nanosec:
        out.append("trajectory header stamp is not zero")
    points = [TrajectoryPoint(p.positions, p.velocities, p.accelerations, p.effort,
                              p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec)
              for p in msg.points]
    error = validate_trajectory(JtcRules(joints=tuple(chain.joint_names)),
                                JointTrajectory(tuple(msg.joint_names), tuple(points)), 0.0)
    if error:
        return out + [f"JTC rejects it: {error}"]
    index = [list(msg.joint_names).index(n) for n in chain.joint_names]
    vcaps = np.asarray(chain.velocity, float) * scale
    acaps = vcaps / acceleration_time if acceleration_time > 0 else None
    for p in points:
        out += setpoint_problems(chain, np.asarray(p.positions)[index])
        if np.any(np.abs(np.asarray(p.velocities)[index]) > vcaps * (1 + 1e-9)):
            out.append(f"point velocities {list(p.velocities)} above the caps")
    for a, b in zip(points, points[1:]):
        for t in np.linspace(a.time_from_start, b.time_from_start, 9):
            _, v, acc = interpolate_between_points(a.time_from_start, a, b.time_from_start, b, t)
            if np.any(np.abs(np.asarray(v)[index]) > vcaps * (1 + 1e-9)):
                out.append(f"the cubic between two points exceeds the velocity caps at {t}")
            if acaps is not None and np.any(np.abs(np.asarray(acc)[index]) > acaps * (1 + 1e-6)):
                out.append(f"the cubic between two points exceeds the acceleration caps at {t}")
    return out
