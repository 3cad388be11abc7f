"""The ROS-free command logic: joint order, velocity limits, the pre-publish checks, braking
tails, joint and brake runs, stop, and the periodic status (the commands as a controller
executes them: test_app_hardware_commands.py)."""

import dataclasses

import numpy as np
import pytest

from blind_search_ik import load_robot
from blind_search_ik.app.commands import (BrakeRun, JointRun, command_order,
                                          joint_velocity_limits, position_command, velocity_caps)
from blind_search_ik.app.profile import braking_tail, trajectory_problem
from blind_search_ik.app.controller import IkController
from blind_search_ik.app.robot_setup import load_robot_setup
from blind_search_ik.app.settings import NodeSettings
from blind_search_ik.app.status import ERROR, OK, WARN, OutcomeWindow, status_report
from blind_search_ik.core.config import SearchConfig
from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.core.robots import TOOL_DOWN
from blind_search_ik.ros.params import ALIASES, CONFIG_DEFAULTS, alias_conflicts
from core_helpers import UR5_HOME, ur5_controller

UR5, _ = load_robot("ur5")
HOME = np.array(UR5_HOME)


def test_command_order_accepts_permutations_and_names_what_is_wrong():
    """command_order maps a permutation of the chain's joints; unknown, missing and repeated
    names are refused with each named."""
    names = UR5.joint_names
    assert command_order(names, []) == list(range(6))
    assert command_order(names, list(reversed(names))) == [5, 4, 3, 2, 1, 0]
    with pytest.raises(ValueError, match=r"unknown joints \['x'\]; missing joints "
                                         r"\['wrist_3_joint'\]"):
        command_order(names, list(names[:5]) + ["x"], known=set(names))
    with pytest.raises(ValueError, match="repeated joints"):
        command_order(names, list(names) + [names[0]])


def test_command_order_adds_joints_outside_the_chain_held_where_measured():
    """command_joints may list the robot's other joints (a gripper, a torso): they are kept by
    name; names the robot does not have are refused."""
    names = UR5.joint_names
    order = command_order(names, ["gripper"] + list(names), known=set(names) | {"gripper"})
    assert order == ["gripper", 0, 1, 2, 3, 4, 5]
    with pytest.raises(ValueError, match=r"unknown joints \['nope'\]"):
        command_order(names, ["nope"] + list(names), known=set(names))


def test_joint_velocity_limits_are_never_silently_off():
    """A joint without a URDF velocity limit blocks commanding, naming it, until a default or a
    per-joint limit is set; a per-joint limit may lower the URDF's, not raise it."""
    v = np.array(UR5.velocity, float)
    limits, problem = joint_velocity_limits(UR5, 0.0, {})
    assert problem == "" and np.array_equal(limits, v)
    open_joint = dataclasses.replace(UR5, velocity=np.r_[v[:5], np.inf])
    _, problem = joint_velocity_limits(open_joint, 0.0, {})
    assert problem.startswith("joints ['wrist_3_joint'] have no velocity limit in the URDF")
    limits, problem = joint_velocity_limits(open_joint, 0.7, {})
    assert problem == "" and limits[5] == 0.7
    limits, problem = joint_velocity_limits(open_joint, 0.0, {"wrist_3_joint": 0.4,
                                                              "shoulder_pan_joint": 1.0})
    assert problem == "" and limits[5] == 0.4 and limits[0] == 1.0
    _, problem = joint_velocity_limits(UR5, 0.0, {"shoulder_pan_joint": v[0] * 2})
    assert "above the URDF's velocity limits" in problem


def test_position_command_checks_limits_nan_and_the_step():
    """Position commands: limits and NaN, and a step of at most vcap * period; extra joints are
    filled from their held positions."""
    vcaps, dt = velocity_caps(UR5.velocity, 0.5), 0.02
    order = list(range(6))
    c, problem = position_command(UR5, order, {}, HOME + vcaps * dt * 0.99, HOME, vcaps, dt)
    assert problem == "" and np.allclose(c.positions, HOME + vcaps * dt * 0.99)
    assert "faster" in position_command(UR5, order, {}, HOME + vcaps * dt * 1.01, HOME, vcaps,
                                        dt)[1]
    assert "limits" in position_command(UR5, order, {}, np.r_[HOME[:2], 3.5, HOME[3:]], None,
                                        vcaps, dt)[1]
    c, _ = position_command(UR5, ["gripper"] + order, {"gripper": 0.01}, HOME, None, vcaps, dt)
    assert c.names[0] == "gripper" and c.positions[0] == 0.01


def test_braking_tail_stops_on_one_line_at_the_cap():
    """braking_tail: every joint slows by one factor, by at most the acceleration cap per
    period, the last point at rest, positions by the trapezoid rule (constant acceleration
    between points: exact under JTC's cubic); nothing for a point at rest."""
    P, W = HOME.copy(), np.array([1.0, -0.5, 0.0, 0.2, 0.0, 0.0])
    accel, dt = np.full(6, 4.0), 0.02
    ps, ws = braking_tail(P, W, accel, dt)
    assert len(ps) == int(np.ceil(1.0 / (4.0 * dt))) == 13
    assert np.all(ws[-1] == 0.0)
    ratios = ws[:, 0] / W[0]
    assert np.allclose(ws, ratios[:, None] * W[None, :])
    prev_w, prev_p = np.r_[[W], ws[:-1]], np.r_[[P], ps[:-1]]
    assert np.all(np.abs(ws - prev_w) <= accel * dt * (1 + 1e-12))
    assert np.allclose(ps - prev_p, (prev_w + ws) / 2 * dt)
    assert braking_tail(P, np.zeros(6), accel, dt)[0].shape == (0, 6)


def test_trajectory_problem_catches_what_jtc_or_the_caps_would_not_take():
    """trajectory_problem: a moving last point, times that do not increase, and a cubic whose
    velocity peak or acceleration exceeds the caps; constant-acceleration points pass."""
    vcaps, accel = np.full(6, 1.0), np.full(6, 5.0)
    start = (HOME, np.zeros(6))
    p1, p2 = HOME + 0.004, HOME + 0.008  # 0.2 rad/s after 0.04 s at 5 rad/s^2, then braking
    ok = trajectory_problem(start, np.array([p1, p2]), np.array([np.full(6, 0.2), np.zeros(6)]),
                            [0.04, 0.08], vcaps, accel)
    assert ok == ""
    assert "not at rest" in trajectory_problem(start, np.array([p1]), np.array([np.ones(6)]),
                                               [0.04], vcaps, accel)
    assert "strictly increasing" in trajectory_problem(
        start, np.array([p1, p2]), np.zeros((2, 6)), [0.04, 0.04], vcaps, accel)
    assert "velocities" in trajectory_problem(start, np.array([HOME + 0.2]), np.zeros((1, 6)),
                                              [0.2], vcaps, None)
    assert "accelerations" in trajectory_problem(start, np.array([p2]), np.zeros((1, 6)),
                                                 [0.04], vcaps, accel)


def test_a_first_segment_microseconds_long_on_the_curve_at_the_cap_passes():
    """A message taken 1.4 us before its first point, from a state on the curve it follows
    (accelerating at exactly the cap): the cubic's rounding at so short a segment is below
    the check's slack, so it passes; 1 % above the cap still fails on a 40 ms segment."""
    vcaps, accel = np.full(6, 1.0), np.full(6, 5.0)
    t = 0.04 - 1.4e-6  # on the segment from rest to p1 at 5 rad/s^2
    start = (HOME + 0.5 * 5.0 * t ** 2, np.full(6, 5.0 * t))
    p1, p2 = HOME + 0.004, HOME + 0.008
    points, velocities = np.array([p1, p2]), np.array([np.full(6, 0.2), np.zeros(6)])
    assert trajectory_problem(start, points, velocities, [1.4e-6, 0.04 + 1.4e-6],
                              vcaps, accel) == ""
    over = HOME + 0.5 * 5.05 * 0.04 ** 2  # 1 % above the cap, from rest
    assert "accelerations" in trajectory_problem(
        (HOME, np.zeros(6)), np.array([over, over + 0.004]),
        np.array([np.full(6, 5.05 * 0.04), np.zeros(6)]), [0.04, 0.08], vcaps, accel)


def test_brake_run_slows_on_one_line_to_rest():
    """BrakeRun: steps shrink by at most acc per period, one factor for all joints, to rest."""
    dq, acc = np.array([0.02, -0.01, 0.0, 0.005, 0.0, 0.0]), np.full(6, 0.002)
    run, steps = BrakeRun(HOME, dq, acc), []
    for _ in range(100):
        step = run.step()
        steps.append(run.dq.copy())
        if step.done:
            break
    steps = np.array(steps)
    assert step.done and np.all(steps[-1] == 0.0) and len(steps) == 10
    assert np.all(np.abs(np.diff(np.r_[[dq], steps], axis=0)) <= acc * (1 + 1e-12))
    assert np.allclose(steps[:, 1] * dq[0], steps[:, 0] * dq[1])


def test_joint_run_steps_are_capped_and_end_on_the_goal():
    """A JointRun moves all joints by one factor, never more than the caps, and ends exactly on
    the goal."""
    caps = velocity_caps(UR5.velocity, 1.0) * 0.02
    goal = HOME + np.array([1.0, -0.5, 0.2, 0.0, 0.3, -2.0])
    run, q, n = JointRun(HOME, goal, caps), HOME, 0
    while True:
        step = run.step()
        assert np.all(np.abs(step.q - q) <= caps * (1 + 1e-12))
        q, n = step.q, n + 1
        if step.done:
            break
    assert np.array_equal(q, goal)
    assert n == int(np.ceil(np.max(np.abs(goal - HOME) / caps)))


def test_controller_stop_and_no_model():
    """stop() ends a run with the flag and "stopped", and says when there is nothing to stop;
    a controller with no robot refuses a target with "no robot model yet"."""
    ctl, out = ur5_controller(mode="servo", initial_positions=list(HOME), velocity_limit_scale=0.1)
    assert ctl.stop() == "nothing to stop; targets are refused until ~/start"
    assert ctl.start() == "targets are taken again"
    assert out["outcomes"] == []
    assert ctl.submit(make_transform(TOOL_DOWN, UR5.fk(HOME)[:3, 3] + [0, -0.1, 0]), "", {})
    assert ctl.work() and ctl.tick() and ctl.tick()
    assert ctl.stop() == ("stopped the motion in progress and the arm (braking to rest); "
                          "targets are refused until ~/start")
    assert out["outcomes"] == [(False, "stopped")] and ctl.stats["stopped"] == 1
    empty = IkController(None, NodeSettings(), SearchConfig(), out["commands"].append,
                         lambda ok, rejected, reason, vals: out["outcomes"].append((ok, reason)),
                         lambda level, text: None)
    assert not empty.submit(np.eye(4), "", {})
    assert out["outcomes"][-1] == (False, "no robot model yet")
    assert empty.stats["rejected"] == 1 and empty.stats["received"] == 1


def test_status_report_levels_and_values():
    """status_report: ERROR with a problem, WARN when a target of the window raised the flag,
    else OK; counters, window size, success rate and solve-time percentiles [ms]."""
    window = OutcomeWindow()
    window.add("solved", 0.001)
    window.add("failed", 0.003)
    kinds, times = window.take()
    assert window.take() == ([], [])
    stats = {"received": 2, "solved": 1, "failed": 1}
    level, message, values = status_report(stats, kinds, times, 1.0)
    values = dict(values)
    assert level == WARN and message.startswith("1 of 2 targets")
    assert values["targets_received"] == "2" and values["servo_overruns"] == "0"
    assert values["window_success_rate"] == "0.5"
    assert values["window_solve_time_p50_ms"] == "2" and float(
        values["window_solve_time_p99_ms"]) == pytest.approx(2.98)
    assert status_report(stats, ["solved"], [0.001], 1.0)[0] == OK
    assert status_report(stats, [], [], 1.0, "no robot model yet")[:2] == (
        ERROR, "no robot model yet")


def test_alias_conflicts():
    """alias_conflicts warns only when both names of a pair were set, to different values."""
    values = dict(CONFIG_DEFAULTS, **{a: CONFIG_DEFAULTS[f] for a, f in ALIASES.items()})
    assert alias_conflicts(values) == []
    assert alias_conflicts(dict(values, kinematics_solver_timeout=0.5)) == []
    both = alias_conflicts(dict(values, kinematics_solver_timeout=0.5, timeout=0.7))
    assert len(both) == 1 and "using timeout: 0.7" in both[0]


def test_command_joints_that_do_not_fit_a_new_robot_block_every_command():
    """command_joints checked against a robot that arrives later (robot_description topic):
    when they do not fit, no command goes out and each target is refused with the reason; a
    fitting order is used."""
    out = {"commands": [], "outcomes": []}
    ctl = IkController(None, NodeSettings(command_joints=("a", "b")), SearchConfig(),
                       out["commands"].append,
                       lambda ok, rejected, reason, vals: out["outcomes"].append((ok, reason)),
                       lambda level, text: None)
    ctl.install(load_robot_setup(robot="ur5"))
    T = UR5.fk(UR5.mid + 0.01)
    assert not ctl.submit(T, "", {})
    assert out["commands"] == [] and out["outcomes"][-1][0] is False
    assert "command_joints: unknown joints ['a', 'b']" in out["outcomes"][-1][1]
    order = tuple(reversed(UR5.joint_names))
    ctl.configure(NodeSettings(command_joints=order), ctl.config)
    assert ctl.submit(T, "", {})
    moving = ctl.work()
    while moving:
        moving = ctl.tick()
    assert out["outcomes"][-1][0] is True and out["commands"][-1].names == order
    assert np.allclose(out["commands"][-1].positions[::-1], ctl.q)
