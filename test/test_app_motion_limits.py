"""Motion limits without ROS: the use_joint_states gate, start and stale hold, the servo
solve bounded by the control period, and the acceleration ramp on whole command streams."""

import numpy as np
import pytest

from blind_search_ik import SearchResult, load_robot
from blind_search_ik.app.commands import velocity_caps
from blind_search_ik.app.controller import IkController
from blind_search_ik.app.outcomes import NO_JOINT_STATES
from blind_search_ik.app.robot_setup import load_robot_setup
from blind_search_ik.app.settings import NodeSettings
from blind_search_ik.app.work import waypoint_timeout
from blind_search_ik.core.config import UNTIMED, SearchConfig
from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.core.robots import TOOL_DOWN
from setpoint_checks import assert_reaches
from core_helpers import UR5_HOME, ur5_controller

UR5, _ = load_robot("ur5")
HOME = np.array(UR5_HOME)


def _js_controller(clock, **values):
    out = {"commands": [], "outcomes": []}
    ctl = IkController(load_robot_setup(robot="ur5"), NodeSettings(use_joint_states=True,
                                                                   **values), SearchConfig(),
                       out["commands"].append,
                       lambda ok, rejected, reason, vals: out["outcomes"].append((ok, reason)),
                       lambda level, text: None, clock=clock)
    return ctl, out


def test_joint_states_gate_start_and_staleness():
    """With use_joint_states: a target before the first joint_states is refused; a run starts
    at the measured joints; stale joint states pause it (it brakes to rest within the
    acceleration cap, then no command; the flag raised once) and fresh ones resume it to the
    target."""
    now = [0.0]
    ctl, out = _js_controller(lambda: now[0], mode="servo", velocity_limit_scale=0.2,
                              joint_states_timeout=0.5)
    T = make_transform(TOOL_DOWN, UR5.fk(HOME)[:3, 3] + [0.0, -0.05, 0.0])
    assert not ctl.submit(T, "", {})
    assert out["outcomes"] == [(False, NO_JOINT_STATES)]
    measured = dict(zip(UR5.joint_names, HOME))
    ctl.set_measured(measured)
    assert ctl.submit(T, "", {}) and ctl.work()
    caps = velocity_caps(UR5.velocity, 0.2) * 0.02
    for _ in range(3):
        now[0] += 0.02
        ctl.set_measured(measured)
        assert ctl.tick()
    assert np.all(np.abs(out["commands"][0].positions - HOME) <= caps * (1 + 1e-9))
    now[0] += 0.6  # no joint_states for 0.6 s
    for _ in range(40):  # brakes to rest, then holds
        assert ctl.tick()
    n = len(out["commands"])
    for _ in range(5):
        assert ctl.tick()
    assert len(out["commands"]) == n and len(out["outcomes"]) == 2
    assert out["outcomes"][1][0] is False and "joint_states stale" in out["outcomes"][1][1]
    assert "stale" in ctl.joint_states_problem()
    ctl.set_measured(dict(zip(UR5.joint_names, out["commands"][-1].positions)))
    assert ctl.joint_states_problem() == ""
    while ctl.tick():
        ctl.set_measured(dict(zip(UR5.joint_names, out["commands"][-1].positions)))
    assert len(out["commands"]) > n and out["outcomes"][-1][0] is True
    assert len(out["outcomes"]) == 3


def test_motion_starts_from_the_measured_joints():
    """With use_joint_states each motion starts at the measured joints, not the last command: a
    servo run's first command is within one capped step of them."""
    ctl, out = _js_controller(None, mode="servo", velocity_limit_scale=0.2)
    ctl.set_measured(dict(zip(UR5.joint_names, HOME)))
    T = make_transform(TOOL_DOWN, UR5.fk(HOME)[:3, 3] + [0.0, -0.03, 0.0])
    assert ctl.submit(T, "", {}) and ctl.work()
    while ctl.tick():
        pass
    moved = HOME + np.array([0.1, -0.05, 0.05, 0.0, 0.0, 0.1])  # the robot was pushed away
    ctl.set_measured(dict(zip(UR5.joint_names, moved)))
    n = len(out["commands"])
    assert ctl.submit(make_transform(TOOL_DOWN, UR5.fk(moved)[:3, 3] + [0.0, 0.0, -0.02]), "",
                      {}) and ctl.work()
    assert ctl.tick()
    caps = velocity_caps(UR5.velocity, 0.2) * 0.02
    assert np.all(np.abs(out["commands"][n].positions - moved) <= caps * (1 + 1e-9))
    assert np.max(np.abs(out["commands"][n].positions - out["commands"][n - 1].positions)) > 0.04


def test_servo_waypoint_solve_is_bounded_by_the_period_and_overruns_are_counted():
    """The servo's local solver gets timeout = one control period; a waypoint whose solve runs
    out of it publishes nothing that period, counts an overrun, and the run goes on from the
    best joints found and still reaches the target."""
    ctl, out = ur5_controller(mode="servo", initial_positions=list(HOME), control_rate=50.0)
    direct, local = ctl._get_solvers()
    assert local.solver.config.timeout == 0.02 and direct.solver.config.timeout == 2.0
    calls, seeds = [0], []

    class Slow:
        def solve(self, T, q_seed=None):
            calls[0] += 1
            seeds.append(np.array(q_seed))
            result = local.solve(T, q_seed)
            if calls[0] <= 2:  # the first waypoint runs out of its period twice
                return SearchResult(np.asarray(q_seed) + 1e-4, False, 0.1, 0.1, 5,
                                    "not converged: time budget spent after 5 iterations")
            return result

    ctl._solvers = (direct, Slow())
    T = make_transform(TOOL_DOWN, UR5.fk(HOME)[:3, 3] + [0.0, -0.02, 0.0])
    assert ctl.submit(T, "", {}) and ctl.work()  # its first period at once
    assert ctl.tick() and out["commands"] == []
    assert ctl.stats["overruns"] == 2
    while ctl.tick():
        pass
    assert np.allclose(seeds[0], HOME) and np.allclose(seeds[1], HOME + 1e-4)
    assert np.allclose(seeds[2], HOME + 2e-4)  # each retry goes on from the best joints
    assert out["outcomes"][-1][0] is True and len(out["commands"]) >= 2


@pytest.mark.parametrize("timeout, waypoint", [(UNTIMED, UNTIMED), (2.0, 0.02), (0.01, 0.01)],
                         ids=["untimed", "timed", "timeout-under-a-period"])
def test_servo_waypoint_budget_is_one_period_unless_untimed(timeout, waypoint):
    """A servo run's waypoint solver gets one control period (20 ms at 50 Hz), or the solve
    timeout when that is shorter; under UNTIMED (the tests' setting: solves bounded by
    iterations) its waypoints are untimed too. The run reaches its target either way."""
    out = {"commands": [], "outcomes": []}
    ctl = IkController(load_robot_setup(robot="ur5"),
                       NodeSettings(mode="servo", initial_positions=list(HOME), control_rate=50.0,
                                    max_joint_displacement=0.0), SearchConfig(timeout=timeout),
                       out["commands"].append,
                       lambda ok, rejected, reason, vals: out["outcomes"].append((ok, reason)),
                       lambda level, text: None)
    T = make_transform(TOOL_DOWN, UR5.fk(HOME)[:3, 3] + [0.0, -0.02, 0.0])
    assert ctl.submit(T, "", {}) and ctl.work()
    direct, local = ctl._get_solvers()
    assert ctl.motion._solve == local.solve  # the run solves its waypoints with the local one
    assert local.solver.config.timeout == waypoint and direct.solver.config.timeout == timeout
    assert waypoint_timeout(timeout, 0.02) == waypoint  # the warm-up's waypoint budget
    while ctl.tick():
        pass
    assert out["outcomes"][-1][0] is True, out["outcomes"]
    assert_reaches(UR5, out["commands"][-1].positions, T, 2e-5, 1e-4)


def _steps_of(q0, commands):
    """Per-period steps of a command stream that starts and ends at rest at ``q0`` / the end."""
    qs = np.vstack([q0] + [c.positions for c in commands])
    steps = np.diff(qs, axis=0)
    return np.vstack([np.zeros(qs.shape[1]), steps, np.zeros(qs.shape[1])])


@pytest.mark.parametrize("mode, kind", [("direct", "joint_state"), ("direct", "multi_array"),
                                        ("servo", "joint_state"), ("servo", "multi_array")])
def test_streamed_steps_ramp_under_the_acceleration_cap(mode, kind):
    """Position commands: no change of the commanded joint velocity between two periods
    exceeds cap / acceleration_time x period: from rest, through a newer target that replaces
    the run in progress, to rest on the target; with the ramp off the first step is a jump
    (trajectories: test_app_hardware_commands.py, on the controller's spline)."""
    params = dict(mode=mode, command_out_type=kind, initial_positions=list(HOME),
                  velocity_limit_scale=0.5, use_joint_states="false")
    caps = velocity_caps(UR5.velocity, 0.5) * 0.02
    acc = caps * 0.02 / 0.3
    far = make_transform(TOOL_DOWN, [0.45, 0.1, 0.35] if mode == "direct" else
                         UR5.fk(HOME)[:3, 3] + [0.0, -0.15, 0.0])
    near = make_transform(TOOL_DOWN, UR5.fk(HOME)[:3, 3] + [0.02, -0.03, -0.02])
    ctl, out = ur5_controller(acceleration_time=0.3, **params)
    assert ctl.submit(far, "", {}) and ctl.work()
    for _ in range(12):
        assert ctl.tick()
    assert ctl.submit(near, "", {}) and ctl.work()  # the newest wins, at the current speed
    while ctl.tick():
        pass
    assert [ok for ok, _ in out["outcomes"]] == [True] and ctl.stats["dropped"] == 1
    steps = _steps_of(HOME, out["commands"])
    assert np.all(np.abs(np.diff(steps, axis=0)) <= acc * (1 + 1e-9) + 1e-15)
    assert np.all(np.abs(steps) <= caps * (1 + 1e-9))
    last = out["commands"][-1].positions
    assert np.max(np.abs(steps[12]) / acc) > 2  # moving fast when the newer target came
    ctl.submit(near, "", {})
    assert_reaches(UR5, last, near, 2e-5, 1e-4)
    ctl0, out0 = ur5_controller(acceleration_time=0.0, **params)
    assert ctl0.submit(far, "", {}) and ctl0.work()
    ctl0.tick()
    assert np.any(np.abs(_steps_of(HOME, out0["commands"][:1])[1]) > acc * 2)

