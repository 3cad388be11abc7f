"""Servo mode: velocity-limited setpoints along a straight line, newest target wins."""

import numpy as np

from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.core.robots import TOOL_DOWN
from core_helpers import ETOL, OTOL, UR5_HOME
from setpoint_checks import assert_reaches

HOME = list(UR5_HOME)


def servo_rig(rig, **extra):
    params = dict(mode="servo", control_rate=50.0, velocity_limit_scale=0.2,
                  servo_linear_speed=0.25, initial_positions=HOME)
    params.update(extra)
    return rig(**params)


def chain_of(r, ros):
    return ros.chains[tuple(r.node.ik.setup.chain.joint_names)]


def reached(r, chain, T):
    """True once the newest setpoint's tip is within the tolerances of ``T``."""
    if not r.setpoints:
        return False
    T_tip = chain.fk(np.array(r.setpoints[-1].position))
    return bool(np.linalg.norm(T_tip[:3, 3] - T[:3, 3]) <= ETOL)


def test_servo_streams_velocity_limited_steps_to_the_target(rig, ros):
    """Servo setpoints differ by at most velocity * scale / rate per joint, follow the line, and
    the last reaches the target."""
    r = servo_rig(rig, velocity_limit_scale=0.1)
    chain = chain_of(r, ros)
    start = chain.fk(np.array(HOME))
    T = make_transform(TOOL_DOWN, start[:3, 3] + [0.0, -0.05, -0.03])
    n0 = len(r.setpoints)
    out = r.solve(T)
    assert out.flag is False
    assert r.spin_until(lambda: reached(r, chain, T))
    sps = [np.array(m.position) for m in r.setpoints[n0:]]
    assert len(sps) >= 10  # 5.8 cm at 5 mm per period
    assert_reaches(chain, sps[-1], T, ETOL, OTOL)
    # velocity cap (the harness checks every pair too) and that it binds somewhere
    caps = np.asarray(chain.velocity) * 0.1 / 50.0
    steps = np.abs(np.diff(np.vstack([HOME] + sps), axis=0))
    assert np.all(steps <= caps * (1 + 1e-9) + 1e-12)
    assert np.max(steps / caps) > 0.9
    # every setpoint's tip stays near the straight line from start to target
    a, b = start[:3, 3], T[:3, 3]
    for q in sps:
        p = chain.fk(q)[:3, 3]
        s = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        assert np.linalg.norm(p - (a + s * (b - a))) < 1e-3
    assert int(out.diag["solves"]) >= 2


def test_servo_new_target_replaces_the_one_in_progress(rig, ros):
    """A new target during a servo motion takes over from the current setpoint; only it gets a
    flag."""
    r = servo_rig(rig, velocity_limit_scale=0.1)
    chain = chain_of(r, ros)
    start = chain.fk(np.array(HOME))
    T_a = make_transform(TOOL_DOWN, start[:3, 3] + [0.0, -0.15, 0.0])
    T_b = make_transform(TOOL_DOWN, start[:3, 3] + [0.0, 0.0, -0.05])
    n_flags = len(r.flags)
    r.send(T_a)
    assert r.spin_until(lambda: len(r.setpoints) >= 5)
    assert len(r.flags) == n_flags  # still on the way to T_a
    out = r.solve(T_b)
    assert out.flag is False and out.diag["outcome"] == "solved"
    assert r.spin_until(lambda: reached(r, chain, T_b))
    assert r.flags[n_flags:] == [False]
    assert int(out.diag["targets_dropped"]) == 1


def test_servo_unreachable_target_is_flagged_without_motion(rig, ros):
    """An out-of-reach target in servo mode raises the flag and streams nothing; a good one still
    works."""
    r = servo_rig(rig)
    out = r.solve(make_transform(TOOL_DOWN, [1.5, 0.0, 0.3]))
    assert out.flag is True and out.setpoints == []
    assert "out of reach" in out.diag["reason"]
    chain = chain_of(r, ros)
    T = make_transform(TOOL_DOWN, chain.fk(np.array(HOME))[:3, 3] + [0.02, 0.0, 0.0])
    assert r.solve(T).flag is False
    assert r.spin_until(lambda: reached(r, chain, T))


