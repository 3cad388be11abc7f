"""Servo runs end, without ROS: the ramp's last steps arrive, and ``servo_timeout`` bounds a run
that does not (flag raised, TIMED_OUT, the last command holding)."""

import numpy as np
import pytest

from blind_search_ik.app import outcomes as oc
from blind_search_ik.app.controller import IkController
from blind_search_ik.app.ramp import ramp_step, stop_speed
from blind_search_ik.app.robot_setup import load_robot_setup
from blind_search_ik.app.settings import NodeSettings
from blind_search_ik.core.config import SearchConfig
from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.core.robots import TOOL_DOWN, robot_urdf
from core_helpers import UNTIMED, UR5_HOME

HOME = UR5_HOME
TICKS = 2000  # far more than any run here needs (about 105 periods)


def _controller(**settings):
    """An IkController on the ur5 from its URDF text, tip wrist_3_link, with its sinks."""
    out = {"commands": [], "flags": [], "results": []}
    setup = load_robot_setup(robot_description=robot_urdf("ur5"), tip_link="wrist_3_link")
    ctl = IkController(setup, NodeSettings(mode="servo", initial_positions=HOME, **settings),
                       SearchConfig(timeout=UNTIMED), out["commands"].append,
                       lambda ok, rejected, reason, values: out["flags"].append((ok, reason)),
                       lambda level, text: None,
                       lambda tag, outcome: out["results"].append(outcome))
    return ctl, out


def _run(ctl, offset):
    """Submit a TOOL_DOWN target ``offset`` [m] from HOME and tick until the run ends (at
    most TICKS periods); returns the number of periods."""
    T = make_transform(TOOL_DOWN, ctl.setup.chain.fk(np.array(HOME))[:3, 3] + offset)
    assert ctl.submit(T, "", {"frame_id": "", "target_stamp": "0"})
    ctl.work()
    ticks = 0
    while ctl.motion is not None and ticks < TICKS:
        ctl.tick()
        ticks += 1
    return ticks


def test_stop_speed_of_a_tiny_remainder_is_not_zero():
    """A joint 2.6e-23 rad from its goal may still move (about twice that); the old formula
    cancelled to exactly 0, and the joint never arrived."""
    acc = np.array([0.0064])
    v = stop_speed(np.array([2.6469779601696886e-23]), acc)
    assert 0.0 < v[0] <= 2 * 2.6469779601696886e-23
    assert stop_speed(np.array([0.0]), acc)[0] == 0.0
    # and it matches the closed form where that does not cancel
    r = np.array([1e-3, 0.05])
    acc2 = np.array([0.0064, 0.0064])
    np.testing.assert_allclose(stop_speed(r, acc2), acc2 * (np.sqrt(0.25 + 2 * r / acc2) - 0.5))


def test_final_step_arrives_with_a_joint_a_hair_from_its_goal():
    """The state a servo run once stayed in for ever: one joint 6e-4 rad from the goal, one
    2.6e-23 rad, at rest; ramp_step now arrives."""
    q = np.array([-2.98e-06, -1.5553, 1.3117, 0.24421978768927960, -1.5708,
                  -1.2219039378522713e-10])
    goal = q.copy()
    goal[3], goal[5] = 0.24361992438162469, -1.2219039378525360e-10
    caps = np.array([0.063, 0.063, 0.063, 0.064, 0.064, 0.064])
    q_next, dq, reached = q, np.zeros(6), False
    for _ in range(50):
        step, reached = ramp_step(q_next, goal, dq, caps, caps / 10, True)
        dq, q_next = step - q_next, step
        if reached:
            break
    assert reached and np.array_equal(q_next, goal)


@pytest.mark.parametrize("offset", [(-0.1, 0.0, 0.0), (0.0, 0.1, 0.0), (0.0, 0.0, -0.1),
                                    (0.1, 0.0, 0.0)], ids=["-x", "+y", "-z", "+x"])
def test_servo_run_toward_a_target_a_tenth_of_a_metre_away_finishes(offset):
    """ur5 from robot_description, tip wrist_3_link, TOOL_DOWN 0.1 m from HOME, servo at
    0.05 m/s: the run ends solved within TICKS periods, the last command on the target (three
    of these four ran for ever before the stop_speed fix)."""
    ctl, out = _controller(servo_linear_speed=0.05)
    ticks = _run(ctl, np.array(offset))
    assert ctl.motion is None, f"still running after {ticks} periods"
    assert out["flags"][-1] == (True, "converged")
    assert out["results"][-1].code == oc.SUCCESS


def test_servo_timeout_ends_a_run_with_the_flag_and_holds_the_last_command():
    """servo_timeout 0.5 s at 50 Hz: a run that needs about 100 periods ends after 25 with
    the flag raised, TIMED_OUT and a reason naming servo_timeout, reporting where the run was;
    then the commands brake to rest under the acceleration cap and hold (nothing more is
    published), and the next target is served again."""
    ctl, out = _controller(servo_linear_speed=0.05, servo_timeout=0.5)
    ticks = _run(ctl, np.array([-0.1, 0.0, 0.0]))
    assert ctl.motion is None
    n_brake = len(out["commands"]) - 25
    # work() publishes the first period; 24 ticks the others, one ends the run, then the brake
    assert ticks == 24 + 1 + n_brake and n_brake > 0
    ok, reason = out["flags"][-1]
    assert not ok and "servo_timeout" in reason and "braking to rest and holding" in reason
    result = out["results"][-1]
    assert result.code == oc.TIMED_OUT
    np.testing.assert_allclose(result.positions, out["commands"][24].positions)
    steps = np.abs(np.diff([c.positions for c in out["commands"][23:]], axis=0)).max(axis=1)
    assert np.all(np.diff(steps) <= 1e-15) and steps[-1] == 0.0  # slower each period, to rest
    np.testing.assert_array_equal(ctl.q, out["commands"][-1].positions)
    # the controller is ready for the next target: with the bound raised, the same target
    # is reached from where the run held
    ctl.configure(NodeSettings(mode="servo", initial_positions=HOME, servo_linear_speed=0.05),
                  ctl.config)
    _run(ctl, np.array([-0.1, 0.0, 0.0]))
    assert ctl.motion is None and out["flags"][-1] == (True, "converged")


def test_servo_timeout_zero_means_no_bound():
    """servo_timeout 0: no period limit; the run finishes as without the setting."""
    ctl, out = _controller(servo_linear_speed=0.05, servo_timeout=0.0)
    _run(ctl, np.array([-0.1, 0.0, 0.0]))
    assert ctl.motion is None and out["flags"][-1] == (True, "converged")
