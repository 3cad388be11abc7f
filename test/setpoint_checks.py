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


def command_problems(chain, q, prev, vcaps, period, velocity=None, time_from_start=None) -> list:
    """What is wrong with one command (chain order) of any type, or ``[]``.

    Args:
        chain: the chain.
        q: positions.
        prev: ``(positions, velocities)`` of the previous command, or None.
        vcaps: ``(n,)`` velocity caps [rad/s or m/s] (scale x URDF), or None (caps off).
        period: the control period [s].
        velocity: a trajectory point's velocities, or None for position commands.
        time_from_start: a trajectory point's time [s], or None.

    Position commands may move each joint by at most ``vcap * period`` from the
    previous command. A trajectory point's velocities are within the caps, its
    mean velocity from the previous command is too, and between two points at
    rest the cubic that joint_trajectory_controller fits (peak 1.5 x the mean)
    stays within them as well.
    """
    out = setpoint_problems(chain, q)
    if out or vcaps is None or prev is None:
        return out
    q, q_prev = np.asarray(q, float), np.asarray(prev[0], float)
    step = np.abs(q - q_prev)
    slack = 1 + 1e-9
    if velocity is None:
        if np.any(step > vcaps * period * slack + 1e-12):
            out.append(f"step {step.tolist()} exceeds velocity * dt = {(vcaps * period).tolist()}")
        return out
    v = np.abs(np.asarray(velocity, float))
    if not time_from_start or time_from_start <= 0:
        return out + [f"time_from_start {time_from_start} is not positive"]
    mean = step / time_from_start
    if np.any(v > vcaps * slack):
        out.append(f"point velocities {v.tolist()} exceed the caps {vcaps.tolist()}")
    if np.any(mean > vcaps * slack + 1e-12):
        out.append(f"mean velocity {mean.tolist()} exceeds the caps {vcaps.tolist()}")
    if not np.any(v) and not np.any(prev[1]) and np.any(1.5 * mean > vcaps * slack + 1e-12):
        out.append(f"rest-to-rest cubic peak {(1.5 * mean).tolist()} exceeds the caps")
    return out
