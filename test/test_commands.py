"""The ROS-free command logic: joint order, the one pre-publish check, rest-to-rest timing,
joint runs, stop, the periodic status, and every command of every type against the caps."""

import numpy as np
import pytest

from blind_search_ik import load_robot
from blind_search_ik.app.commands import (CUBIC_PEAK, JointRun, command_order, command_problem,
                                          rest_to_rest_time, velocity_caps)
from blind_search_ik.app.controller import IkController
from blind_search_ik.app.robot_setup import load_robot_setup
from blind_search_ik.app.settings import NodeSettings
from blind_search_ik.app.status import ERROR, OK, WARN, OutcomeWindow, status_report
from blind_search_ik.core.config import SearchConfig
from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.core.robots import TOOL_DOWN
from blind_search_ik.ros.params import ALIASES, CONFIG_DEFAULTS, alias_conflicts
from core_helpers import ur5_controller

UR5, _ = load_robot("ur5")
HOME = np.array([0.0, -1.57, 1.57, -1.57, -1.57, 0.0])


def test_command_order_accepts_permutations_and_names_what_is_wrong():
    """command_order maps a permutation of the chain's joints; unknown, missing and repeated
    names are refused with each named."""
    names = UR5.joint_names
    assert command_order(names, []) == list(range(6))
    assert command_order(names, list(reversed(names))) == [5, 4, 3, 2, 1, 0]
    with pytest.raises(ValueError, match=r"unknown joints \['x'\]; missing joints "
                                         r"\['wrist_3_joint'\]"):
        command_order(names, list(names[:5]) + ["x"])
    with pytest.raises(ValueError, match="repeated joints"):
        command_order(names, list(names) + [names[0]])


def test_command_problem_checks_every_type_against_the_caps():
    """One check for all types: limits and NaN; position steps within vcap * period; trajectory
    point velocities and mean velocity within vcap, and 1.5 x the mean from rest to rest."""
    vcaps = velocity_caps(UR5, 0.5)
    assert velocity_caps(UR5, 0.0) is None
    dt = 0.02
    step = HOME + vcaps * dt * 0.99
    assert command_problem(UR5, step, HOME, vcaps, dt, False) == ""
    assert "faster" in command_problem(UR5, HOME + vcaps * dt * 1.01, HOME, vcaps, dt, False)
    assert "limits" in command_problem(UR5, np.r_[HOME[:2], 3.5, HOME[3:]], None, vcaps, dt,
                                       False)
    far = HOME + 0.3
    t_min = float(np.max(0.3 / vcaps))
    assert command_problem(UR5, far, HOME, vcaps, dt, True, np.zeros(6),
                           CUBIC_PEAK * t_min) == ""
    assert "faster" in command_problem(UR5, far, HOME, vcaps, dt, True, np.zeros(6), t_min)
    moving = (far - HOME) / t_min  # a moving point at its mean velocity: the mean rule only
    assert command_problem(UR5, far, HOME, vcaps, dt, True, moving, t_min * 1.001) == ""
    assert "point velocities" in command_problem(UR5, far, HOME, vcaps, dt, True, moving * 2,
                                                 t_min * 2)
    assert "time_from_start" in command_problem(UR5, far, HOME, vcaps, dt, True, np.zeros(6), 0)


def test_rest_to_rest_time():
    """rest_to_rest_time is 1.5 x the slowest joint's time, at least one period, one period with
    the caps off."""
    vcaps = velocity_caps(UR5, 1.0)
    d = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    assert rest_to_rest_time(HOME, HOME + d, vcaps, 0.02) == pytest.approx(1.5 / vcaps[2])
    assert rest_to_rest_time(HOME, HOME + d * 1e-6, vcaps, 0.02) == 0.02
    assert rest_to_rest_time(HOME, HOME + d, None, 0.02) == 0.02


def test_joint_run_steps_are_capped_and_end_on_the_goal():
    """A JointRun moves all joints by one factor, never more than the caps, and ends exactly on
    the goal."""
    caps = velocity_caps(UR5, 1.0) * 0.02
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


@pytest.mark.parametrize("kind", ["joint_state", "trajectory", "multi_array"])
@pytest.mark.parametrize("mode", ["direct", "servo"])
def test_every_command_of_every_type_is_within_the_caps(kind, mode):
    """Every command the controller emits, for a far target and a near one, of each type and
    mode, passes the limits and velocity caps against the previous command (from the start)."""
    ctl, out = ur5_controller(mode=mode, command_out_type=kind, initial_positions=list(HOME),
                           velocity_limit_scale=0.5)
    vcaps = velocity_caps(UR5, 0.5)
    for xyz in ([0.45, 0.1, 0.35], [0.45, 0.12, 0.34]):
        assert ctl.submit(make_transform(TOOL_DOWN, xyz), "", {"frame_id": ""})
        moving = ctl.work()
        while moving:
            moving = ctl.tick()
    assert [ok for ok, _ in out["outcomes"]] == [True, True]
    prev, v_prev = HOME, np.zeros(6)
    for c in out["commands"]:
        assert c.names == UR5.joint_names
        assert command_problem(UR5, c.positions, prev, vcaps, 0.02, kind == "trajectory",
                               c.velocities, c.time_from_start, v_prev) == ""
        prev, v_prev = c.positions, (c.velocities if c.velocities is not None else v_prev)
    expect_one = mode == "direct" and kind == "trajectory"
    assert (len(out["commands"]) == 2) == expect_one


def test_controller_stop_and_no_model():
    """stop() ends a run with the flag and "stopped", and says when there is nothing to stop;
    a controller with no robot refuses a target with "no robot model yet"."""
    ctl, out = ur5_controller(mode="servo", initial_positions=list(HOME), velocity_limit_scale=0.1)
    assert ctl.stop() == "nothing to stop" and out["outcomes"] == []
    assert ctl.submit(make_transform(TOOL_DOWN, UR5.fk(HOME)[:3, 3] + [0, -0.1, 0]), "", {})
    assert ctl.work() and ctl.tick() and ctl.tick()
    n = len(out["commands"])
    assert ctl.stop() == "stopped the motion in progress"
    assert not ctl.tick() and len(out["commands"]) == n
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
    when they do not fit, no command goes out and each solved target is flagged with the
    reason; a fitting order is used."""
    out = {"commands": [], "outcomes": []}
    ctl = IkController(None, NodeSettings(command_joints=("a", "b")), SearchConfig(),
                       out["commands"].append,
                       lambda ok, rejected, reason, vals: out["outcomes"].append((ok, reason)),
                       lambda level, text: None)
    ctl.install(load_robot_setup(robot="ur5"))
    T = UR5.fk(UR5.mid + 0.01)
    assert ctl.submit(T, "", {})
    moving = ctl.work()
    while moving:
        moving = ctl.tick()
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


def test_stop_cuts_a_direct_trajectory_short_where_it_is():
    """~/stop while a direct trajectory is still being followed (node clock) sends one point at
    rest ahead of the estimated position on the controller's cubic, reached by slowing down
    within the caps; after the trajectory's time there is nothing to stop."""
    now = [0.0]
    out = {"commands": [], "outcomes": []}
    ctl = IkController(load_robot_setup(robot="ur5"),
                       NodeSettings(command_out_type="trajectory", initial_positions=list(HOME),
                                    velocity_limit_scale=0.5), SearchConfig(),
                       out["commands"].append,
                       lambda ok, rejected, reason, vals: out["outcomes"].append((ok, reason)),
                       lambda level, text: None, clock=lambda: now[0])
    assert ctl.submit(make_transform(TOOL_DOWN, [0.45, 0.1, 0.35]), "", {}) and not ctl.work()
    first = out["commands"][0]
    T = first.time_from_start
    assert T > 0.2 and out["outcomes"] == [(True, "converged")]
    now[0] = T / 2
    assert ctl.stop() == "stopped the trajectory in progress, holding where it is"
    assert len(out["commands"]) == 2 and len(out["outcomes"]) == 1
    hold = out["commands"][1]
    q_mid = (HOME + first.positions) / 2  # the rest-to-rest cubic at half time
    v_mid = 1.5 * (first.positions - HOME) / T
    vcaps = velocity_caps(UR5, 0.5)
    t_hold = max(0.02, 0.2 * float(np.max(np.abs(v_mid) / vcaps)))
    assert hold.time_from_start == pytest.approx(t_hold)
    assert np.allclose(hold.positions, q_mid + v_mid * t_hold / 2)
    assert np.all(hold.velocities == 0.0)
    assert command_problem(UR5, hold.positions, q_mid, vcaps, 0.02, True, hold.velocities,
                           hold.time_from_start, v_mid) == ""
    assert ctl.stop() == "nothing to stop"
    assert ctl.submit(make_transform(TOOL_DOWN, [0.4, 0.1, 0.35]), "", {}) and not ctl.work()
    now[0] += 100.0  # long after its time: the controller is there
    assert ctl.stop() == "nothing to stop" and len(out["commands"]) == 3
