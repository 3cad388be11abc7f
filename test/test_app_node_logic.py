"""The node's ROS-free helpers: servo stepping, setpoint checks, pose checks, frames, robot
sources, controller."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from blind_search_ik import ROBOTS, SearchResult, load_chain, load_robot
from blind_search_ik.core.config import SearchConfig
from blind_search_ik.app.controller import IkController
from blind_search_ik.app.robot_setup import (default_tip, initial_joints, load_robot_setup,
                                             root_link)
from blind_search_ik.app.settings import NodeSettings
from blind_search_ik.app.targets import (QUAT_NORM_TOLERANCE, UnknownFrame, frame_transform,
                                         pose_problem)
from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.app.motion import (ServoRun, cap_step, line_pieces, setpoint_problem,
                                        step_caps)
from blind_search_ik.core.robots import TOOL_DOWN, robot_path, robot_urdf
from blind_search_ik.core.search.solver import BlindSearchSolver
from blind_search_ik.core.search.tracker import Tracker
from core_helpers import UNTIMED, UR5_HOME
from setpoint_checks import assert_reaches, setpoint_problems

UR5, _ = load_robot("ur5")
HOME = np.array(UR5_HOME)


def test_cap_step_scales_all_joints_by_one_factor():
    """cap_step keeps the direction, meets the tightest cap exactly, arrives when within caps."""
    caps = np.array([0.1, 0.2, np.inf])
    q, done = cap_step(np.zeros(3), np.array([0.5, 0.5, 9.0]), caps)
    assert not done and np.allclose(q, [0.1, 0.1, 1.8])
    q, done = cap_step(np.zeros(3), np.array([0.05, -0.2, 9.0]), caps)
    assert done and np.allclose(q, [0.05, -0.2, 9.0])
    q, done = cap_step(np.zeros(3), np.array([5.0, 5.0, 5.0]), None)
    assert done and np.allclose(q, 5.0)
    assert step_caps(UR5, 0.02, 0.0) is None
    assert np.allclose(step_caps(UR5, 0.02, 0.5), UR5.velocity * 0.01)


def test_setpoint_problem_catches_nan_limits_and_speed():
    """setpoint_problem refuses NaN, out-of-limit and over-velocity setpoints, passes good ones."""
    caps = step_caps(UR5, 0.02, 1.0)
    assert setpoint_problem(UR5, HOME) == ""
    assert "NaN" in setpoint_problem(UR5, np.r_[HOME[:5], np.nan])
    assert "limits" in setpoint_problem(UR5, np.r_[HOME[:2], 3.5, HOME[3:]])
    assert "velocity" in setpoint_problem(UR5, HOME + 0.1, HOME, caps)
    assert setpoint_problem(UR5, HOME + 0.06, HOME, caps) == ""
    assert "expected 6" in setpoint_problem(UR5, HOME[:5])


def test_line_pieces_bounds_both_steps():
    """line_pieces gives enough waypoints for both the linear and the angular step."""
    a = make_transform(np.eye(3), [0, 0, 0])
    b = make_transform(TOOL_DOWN, [0.1, 0, 0])  # pi rotation
    assert line_pieces(a, b, 0.01, 10.0) == 10
    assert line_pieces(a, b, 1.0, 0.1) == 32
    assert line_pieces(a, b, 1.0, 0.1, position_only=True) == 1
    assert line_pieces(a, a, 0.01, 0.01) == 1


@settings(max_examples=12, deadline=None, derandomize=True, database=None)
@given(st.lists(st.floats(-0.08, 0.08), min_size=3, max_size=3), st.floats(0.05, 1.0))
def test_servo_run_is_velocity_limited_and_ends_on_target(offset, scale):
    """ServoRun setpoints never exceed velocity * scale * dt per joint and the last meets the
    tolerance."""
    cfg = SearchConfig(restarts=0, timeout=UNTIMED)
    solve = Tracker(BlindSearchSolver(UR5, cfg)).solve
    T = make_transform(TOOL_DOWN, UR5.fk(HOME)[:3, 3] + np.array(offset))
    caps = step_caps(UR5, 0.02, scale)
    run = ServoRun(UR5, solve, T, HOME, 0.005, 0.02, caps, cfg.waypoint_tolerance, False)
    q_prev, steps = HOME, 0
    while True:
        step = run.step()
        assert not step.failed, step.result.reason
        assert setpoint_problems(UR5, step.q, q_prev, caps) == []
        q_prev, steps = step.q, steps + 1
        if step.done:
            break
        assert steps < 2000
    assert steps >= run.pieces
    assert_reaches(UR5, q_prev, T, cfg.etol, cfg.orientation_tolerance)


def test_servo_run_reports_a_failed_waypoint():
    """A waypoint the local solve cannot meet ends the run as failed, with no setpoint."""
    T = make_transform(TOOL_DOWN, [0.45, 0.1, 0.35])

    def bad_solve(T_target, q_seed):
        return SearchResult(np.asarray(q_seed), False, 0.5, 0.5, 3, "not converged: test")

    run = ServoRun(UR5, bad_solve, T, HOME, 0.005, 0.02, None, 1e-3, False)
    step = run.step()
    assert step.failed and step.q is None and "test" in step.reason


@pytest.mark.parametrize("position, quat, ok", [
    ([0, 0, 0], [0, 0, 0, 1], True),
    ([0, 0, 0], [0, 0, 0, 1 + 0.9 * QUAT_NORM_TOLERANCE], True),
    ([0, 0, 0], [0, 0, 0, 1 + 1.1 * QUAT_NORM_TOLERANCE], False),
    ([0, 0, 0], [0, 0, 0, 0], False),
    ([np.nan, 0, 0], [0, 0, 0, 1], False),
    ([0, 0, 0], [0, np.inf, 0, 1], False),
])
def test_pose_problem_bounds(position, quat, ok):
    """pose_problem accepts unit quaternions within 1e-3 and rejects NaN, inf, zero and off-unit
    ones."""
    assert (pose_problem(position, quat) == "") == ok


def test_frame_transform_known_and_unknown():
    """frame_transform returns identity for "" and the base, follows the URDF for links, and names
    known frames otherwise."""
    setup = load_robot_setup(robot="ur5")
    m = setup.model
    assert np.allclose(frame_transform(m, "base_link", "", {}), np.eye(4))
    assert np.allclose(frame_transform(m, "base_link", "/base_link", {}), np.eye(4))
    q = dict(zip(UR5.joint_names, HOME))
    assert np.allclose(frame_transform(m, "base_link", "tool0", q), UR5.fk(HOME))
    with pytest.raises(UnknownFrame, match="known frames: .*tool0"):
        frame_transform(m, "base_link", "map", q)


def test_default_chain_ends():
    """The URDF root and default_tip give each bundled robot's chain (or its last link before a
    branch)."""
    expected = {"paper_leg": "foot", "ur5": "wrist_3_link", "panda": "panda_hand",
                "gantry": "tool", "snake12": "snake_tip"}
    for name, spec in ROBOTS.items():
        model = load_robot_setup(robot=name).model
        assert root_link(model) == spec.base_link
        assert default_tip(model, spec.base_link) == expected[name]


def test_load_robot_setup_precedence():
    """robot_description wins over urdf_path, which wins over robot, then the topic, then the
    default."""
    leg, gantry = robot_urdf("paper_leg"), robot_path("gantry")
    assert load_robot_setup("panda", leg, gantry).source == "robot_description"
    assert load_robot_setup("panda", "", gantry).source == "urdf_path"
    assert load_robot_setup("panda", "", "", topic_xml=leg).source == "robot"
    assert load_robot_setup(topic_xml=leg).chain.joint_names == ("theta1", "theta2", "theta3")
    assert load_robot_setup() is None  # no bundled robot unless one is asked for
    assert load_robot_setup(base_link="base_link", tip_link="wrist_2_link") is None
    with pytest.raises(ValueError, match="unknown robot"):
        load_robot_setup(robot="r2d2")


def test_initial_joints():
    """initial_joints defaults to mid-limits and checks length, NaN and limits."""
    assert np.allclose(initial_joints(UR5, None), UR5.mid)
    assert np.allclose(initial_joints(UR5, []), UR5.mid)
    assert np.allclose(initial_joints(UR5, HOME), HOME)
    for bad in ([0.0], [np.nan] * 6, [0, 0, 4.0, 0, 0, 0]):
        with pytest.raises(ValueError, match="initial_positions"):
            initial_joints(UR5, bad)


def _controller(**values):
    out = {"setpoints": [], "outcomes": [], "logs": []}
    ctl = IkController(load_robot_setup(robot="ur5"), NodeSettings(**values),
                       SearchConfig(timeout=UNTIMED),
                       lambda cmd: out["setpoints"].append(np.array(cmd.positions)),
                       lambda ok, rejected, reason, vals: out["outcomes"].append((ok, reason)),
                       lambda level, text: out["logs"].append((level, text)))
    return ctl, out


@pytest.mark.parametrize("mode", ["direct", "servo"])
def test_controller_never_emits_a_setpoint_that_fails_the_checks(mode):
    """A solver answer that is NaN or outside the limits is not emitted; the target is flagged and
    logged."""
    ctl, out = _controller(mode=mode, initial_positions=list(HOME))
    bad_q = np.r_[HOME[:2], 7.0, HOME[3:]] if mode == "servo" else np.r_[HOME[:5], np.nan]

    class Liar:
        def solve(self, T, q_seed=None):
            return SearchResult(bad_q, True, 0.0, 0.0, 1, "converged")

    ctl._solvers = (Liar(), Liar())
    T = make_transform(TOOL_DOWN, UR5.fk(HOME)[:3, 3] + [0.0, 0.0, -0.001])
    assert ctl.submit(T, "", {"frame_id": "", "target_stamp": "0.0"})
    ctl.work()
    while ctl.tick():
        pass
    assert all(np.all(np.isfinite(q)) and not setpoint_problem(UR5, q) for q in out["setpoints"])
    if mode == "direct":
        assert out["setpoints"] == []
        assert len(out["outcomes"]) == 1 and out["outcomes"][0][0] is False
        assert out["outcomes"][0][1].startswith("setpoint failed the checks: the setpoint "
                                                "contains NaN")
        assert any(level == "error" and "not published" in text for level, text in out["logs"])
    else:  # the servo run refuses the waypoint before moving toward it
        assert out["setpoints"] == []
        assert len(out["outcomes"]) == 1 and out["outcomes"][0][0] is False
        assert "limits" in out["outcomes"][0][1]


def test_controller_servo_run_follows_a_lowered_velocity_limit():
    """Lowering velocity_limit_scale during a servo run applies to the next setpoints; the run
    still finishes."""
    ctl, out = _controller(mode="servo", initial_positions=list(HOME), velocity_limit_scale=1.0)
    T = make_transform(TOOL_DOWN, UR5.fk(HOME)[:3, 3] + [0.0, -0.1, -0.05])
    assert ctl.submit(T, "", {"frame_id": "", "target_stamp": "0.0"}) and ctl.work()
    for _ in range(3):
        assert ctl.tick()
    settings = dataclasses.replace(ctl.settings, velocity_limit_scale=0.05)
    ctl.configure(settings, ctl.config)
    n_before = len(out["setpoints"])
    while ctl.tick():
        pass
    caps = step_caps(UR5, 1.0 / settings.control_rate, 0.05)
    qs = out["setpoints"][n_before - 1:]
    assert all(setpoint_problems(UR5, b, a, caps) == [] for a, b in zip(qs, qs[1:]))
    assert out["outcomes"][-1][0] is True
    assert_reaches(UR5, qs[-1], T, 2e-5, 1e-4)


def test_servo_run_with_an_unbounded_sliding_joint_has_a_finite_orientation_tolerance():
    """A sliding mimic driven by a continuous joint makes the reach infinite; the servo
    waypoints still get the solver's finite orientation tolerance (it used to be 0), and a
    run along a move the 2-joint chain cannot follow exactly in orientation still finishes."""
    xml = ('<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'
           '<link name="d"/><joint name="j" type="continuous"><parent link="a"/>'
           '<child link="b"/><axis xyz="0 0 1"/></joint><joint name="s" type="prismatic">'
           '<parent link="b"/><child link="c"/><origin xyz="0.3 0 0"/><axis xyz="1 0 0"/>'
           '<mimic joint="j" multiplier="0.1" offset="0.1"/></joint>'
           '<joint name="t" type="revolute"><parent link="c"/><child link="d"/>'
           '<origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>'
           '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>')
    chain = load_chain(xml, "a", "d")
    assert chain.reach() == np.inf
    solver = Tracker(BlindSearchSolver(chain, SearchConfig(timeout=UNTIMED, restarts=0)))
    q0, q_goal = np.array([0.0, 0.0]), np.array([0.3, 0.2])
    run = ServoRun(chain, solver.solve, chain.fk(q_goal), q0, 0.01, 0.05, None, 0.01, False)
    assert run.wp_ori_tol == 0.01 / chain.length_scale() > 0.0
    steps = [run.step() for _ in range(2000)]
    last = next(i for i, s in enumerate(steps) if s.done or s.failed)
    assert steps[last].done and not steps[last].failed
    assert_reaches(chain, steps[last].q, chain.fk(q_goal), 2e-5, 1e-4)
