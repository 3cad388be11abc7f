"""The ROS-free JTC model against Jazzy's joint_trajectory_controller: its checks and their
wording, their order, the splines it samples, when it picks a message up, and the two simpler
command models (forward_command_controller, joint_state)."""

from dataclasses import fields, replace

import numpy as np
import pytest

from blind_search_ik.app.jtc import (ForwardCommandModel, JointStateModel, JointTrajectory,
                                     JtcModel, JtcRules, TrajectoryPoint as P,
                                     validate_trajectory)
from blind_search_ik.app.jtc_rules import FLOAT_EPS

AB = ("a", "b")
RULES = JtcRules(AB)


def traj(*points, names=AB, stamp=0.0) -> JointTrajectory:
    return JointTrajectory(names, points, stamp)


GOOD = traj(P((0.1, 0.2), time_from_start=0.5), P((0.3, 0.4), (0.0, 0.0), time_from_start=1.0))

# (what is broken, the message, JTC's text, rules)
BROKEN = [
    ("one name of two", replace(GOOD, joint_names=("a",)),
     "Joints on incoming trajectory don't match the controller joints.", RULES),
    ("no names (partial goals allowed)", replace(GOOD, joint_names=()),
     "Empty joint names on incoming trajectory.", replace(RULES, allow_partial_joints_goal=True)),
    ("no points", replace(GOOD, points=()), "Empty trajectory received.", RULES),
    ("unknown joint", replace(GOOD, joint_names=("a", "x")),
     "Incoming joint x doesn't match the controller's joints.", RULES),
    ("moving end", traj(P((0.1, 0.2), (0.0, 1e-3), time_from_start=1.0)),
     "Velocity of last trajectory point of joint b is not zero: 0.001000000000000", RULES),
    ("ends in the past", replace(GOOD, stamp=10.0),
     "Received trajectory with non-zero start time (10.000000) that ends in the past "
     "(11.000000)", RULES),
    ("time not increasing", traj(P((0, 0), time_from_start=0.5), P((0, 0), time_from_start=0.5)),
     "Time between points 0 and 1 is not strictly increasing, it is 0.500000 and 0.500000 "
     "respectively", RULES),
    ("short positions", traj(P((0.1,), time_from_start=1.0)),
     "Mismatch between joint_names size (2) and positions (1) at point #0.", RULES),
    ("long velocities", traj(P((0, 0), time_from_start=0.5), P((0, 0), (0, 0, 0), (), (), 1.0)),
     "Mismatch between joint_names size (2) and velocities (3) at point #1.", RULES),
    ("short accelerations", traj(P((0, 0), (), (0.0,), (), 1.0)),
     "Mismatch between joint_names size (2) and accelerations (1) at point #0.", RULES),
    ("effort", traj(P((0, 0), (), (), (1.0, 1.0), 1.0)),
     "Trajectories with effort fields are only supported for controllers using the 'effort' "
     "command interface.", RULES),
]


@pytest.mark.parametrize("what,msg,text,rules", BROKEN, ids=[b[0] for b in BROKEN])
def test_each_rule_rejects_with_jtc_wording(what, msg, text, rules):
    """Each broken message gets exactly the RCLCPP_ERROR text of its check."""
    assert validate_trajectory(rules, msg, now=11.5) == text


@pytest.mark.parametrize("rules", [RULES, replace(RULES, allow_partial_joints_goal=True)])
def test_the_fixed_messages_are_accepted(rules):
    """The same messages, mended, pass (so each rejection above is its own rule's)."""
    assert validate_trajectory(rules, GOOD, now=10.5) == ""
    assert validate_trajectory(rules, replace(GOOD, stamp=10.0), now=11.0) == ""  # ends now
    assert validate_trajectory(rules, traj(P((0.1, 0.2), (0.0, 0.0), (0.0, 0.0), (),
                                             1.0)), now=0.0) == ""
    effort = replace(rules, has_effort_command_interface=True)
    assert validate_trajectory(effort, traj(P((0, 0), (), (), (1.0, 1.0), 1.0)), 0.0) == ""
    moving = replace(rules, allow_nonzero_velocity_at_trajectory_end=True)
    assert validate_trajectory(moving, traj(P((0.1, 0.2), (0.0, 1e-3), time_from_start=1)),
                               0.0) == ""


def test_partial_goal_allowed_accepts_a_subset_in_any_order():
    rules = replace(JtcRules(("a", "b", "c")), allow_partial_joints_goal=True)
    assert validate_trajectory(rules, traj(P((1.0, 2.0), time_from_start=1), names=("c", "a")),
                               0.0) == ""
    assert "don't match" in validate_trajectory(JtcRules(("a", "b", "c")), traj(
        P((1.0, 2.0), time_from_start=1), names=("c", "a")), 0.0)


def test_end_velocity_uses_float_epsilon_strictly():
    """|v| <= float32 epsilon counts as at rest, the next double above it does not."""
    def end(v):
        return validate_trajectory(RULES, traj(P((0, 0), (0.0, v), time_from_start=1)), 0.0)
    assert end(1e-9) == "" and end(FLOAT_EPS) == "" and end(-FLOAT_EPS) == ""
    above = float(np.nextafter(FLOAT_EPS, 1.0))
    assert end(above) == f"Velocity of last trajectory point of joint b is not zero: {above:.15f}"
    assert end(-1e-6) == ("Velocity of last trajectory point of joint b is not zero: "
                          "-0.000001000000000")


def test_time_from_start_compares_exactly():
    """1 ns apart is increasing; the same nanosecond is not."""
    ok = traj(P((0, 0), time_from_start=0.5), P((0, 0), time_from_start=0.500000001))
    assert validate_trajectory(RULES, ok, 0.0) == ""
    same = traj(P((0, 0), time_from_start=0.5), P((0, 0), time_from_start=0.5 + 1e-13))
    assert "not strictly increasing" in validate_trajectory(RULES, same, 0.0)


ORDER = [  # a message breaking two rules gets the first rule's text
    (replace(GOOD, joint_names=("x",), points=()), "Joints on incoming trajectory don't match"),
    (traj(names=()), "Joints on incoming trajectory don't match"),
    (traj(names=("a", "x")), "Empty trajectory received."),
    (traj(P((0, 0), (0, 1.0), time_from_start=1), names=("x", "b")), "Incoming joint x"),
    (traj(P((0, 0), (0, 1.0), time_from_start=1), stamp=1.0), "Velocity of last trajectory"),
    (traj(P((0, 0, 0), time_from_start=2), P((0, 0), time_from_start=1), stamp=1.0),
     "non-zero start time"),
    (traj(P((0, 0, 0), time_from_start=2), P((0, 0), time_from_start=1)),
     "and positions (3) at point #0"),
    (traj(P((0, 0), time_from_start=2), P((0,), time_from_start=1)),
     "Time between points 0 and 1"),
    (traj(P((0, 0), (0,), (), (1, 1), 1)), "and velocities (1) at point #0"),
]


@pytest.mark.parametrize("msg,text", ORDER)
def test_order_of_checks(msg, text):
    error = validate_trajectory(RULES, msg, now=100.0)
    assert text in error and "\n" not in error


def test_integration_branch_logs_each_mismatch_and_allows_missing_positions():
    """With allow_integration_in_goal_trajectories JTC evaluates the three size checks
    without short circuit (each logs), and a point may lack positions."""
    rules = replace(RULES, allow_integration_in_goal_trajectories=True)
    assert validate_trajectory(rules, traj(P((), (0.1, 0.1), (), (), 1.0),
                                           P((), (0.0, 0.0), (), (), 2.0)), 0.0) == ""
    assert validate_trajectory(rules, traj(P(time_from_start=1.0)), 0.0) == (
        "The given trajectory has no position, velocity, or acceleration points.")
    assert validate_trajectory(rules, traj(P((0,), (0, 0, 0), (0,), (), 1.0)), 0.0) == (
        "Mismatch between joint_names size (2) and positions (1) at point #0.\n"
        "Mismatch between joint_names size (2) and velocities (3) at point #0.\n"
        "Mismatch between joint_names size (2) and accelerations (1) at point #0.")
    assert validate_trajectory(RULES, traj(P((0,), (0, 0, 0), (0,), (), 1.0)), 0.0) == (
        "Mismatch between joint_names size (2) and positions (1) at point #0.")


def test_jazzy_defaults():
    rules = JtcRules(("a",))
    assert {f.name: getattr(rules, f.name) for f in fields(rules)} == {
        "joints": ("a",), "allow_partial_joints_goal": False,
        "allow_nonzero_velocity_at_trajectory_end": False,
        "allow_integration_in_goal_trajectories": False, "has_effort_command_interface": False}


def started(msg, q0=(0.0, 0.0), rules=RULES, t=0.0, **kw) -> JtcModel:
    """A model that received ``msg`` at ``t`` and picked it up at the same update."""
    model = JtcModel(rules, q0, **kw)
    assert model.receive(msg, t) == ""
    model.update(t)
    return model


def test_cubic_segment_is_the_hermite_spline():
    """From rest at 0 to (1, v=0.5) in T = 2 s: the Hermite cubic's ends and mid-point
    (q = (p0 + p1)/2 + T (v0 - v1)/8 = 0.375, v = 3 (p1 - p0)/(2 T) - (v0 + v1)/4 = 0.625)."""
    msg = traj(P((1.0, 1.0), (0.5, 0.5), time_from_start=2.0),
               P((2.0, 2.0), (0.0, 0.0), time_from_start=4.0))
    model = started(msg)
    q, v, a = model.state(0.0)
    assert np.allclose(q, 0.0) and np.allclose(v, 0.0)
    q, v, a = model.state(1.0)
    assert np.allclose(q, 0.375) and np.allclose(v, 0.625)
    q, v, _ = model.state(2.0 - 1e-9)
    assert np.allclose(q, 1.0, atol=1e-8) and np.allclose(v, 0.5, atol=1e-7)
    q, v, _ = model.state(2.0)  # the second segment starts at the first point
    assert np.allclose(q, 1.0) and np.allclose(v, 0.5)
    # second segment, mid-point: (1 + 2)/2 + 2 (0.5 - 0)/8 = 1.625
    assert np.allclose(model.state(3.0)[0], 1.625)


def test_quintic_when_accelerations_are_given():
    """Rest to rest with accelerations: the minimum-jerk quintic 10 s^3 - 15 s^4 + 6 s^5
    (at s = 1/4: 0.103515625; a cubic would give 0.15625)."""
    msg = traj(P((1.0, -1.0), (0.0, 0.0), (0.0, 0.0), (), 2.0))
    model = started(msg)
    q, v, a = model.state(0.5)
    assert np.allclose(q, [0.103515625, -0.103515625])
    q, v, a = model.state(1.0)
    assert np.allclose(q, [0.5, -0.5]) and np.allclose(v, [1.875 / 2, -1.875 / 2])
    assert np.allclose(model.state(0.0)[2], 0.0) and np.allclose(a, 0.0, atol=1e-12)
    cubic = started(traj(P((1.0, -1.0), (0.0, 0.0), (), (), 2.0)))
    assert np.allclose(cubic.state(0.5)[0], [0.15625, -0.15625])


def test_linear_when_positions_only():
    model = started(traj(P((1.0, 3.0), time_from_start=2.0)), q0=(0.0, 1.0))
    for t in (0.0, 0.5, 1.0, 1.5):
        q, v, a = model.state(t)
        assert np.allclose(q, [t / 2.0, 1.0 + t]) and np.allclose(v, [0.5, 1.0])
        assert np.all(a == 0.0)


def test_accelerations_without_velocities_sample_as_zero():
    """A JTC quirk: a point with positions and accelerations but no velocities passes
    validation, and interpolate_between_points matches none of its branches, so every
    sample inside that segment is all zeros (not the start, not the goal)."""
    msg = traj(P((1.0, 1.0), (), (0.0, 0.0), (), 2.0))
    assert validate_trajectory(RULES, msg, 0.0) == ""
    model = started(msg, q0=(0.5, 0.5))
    q, v, a = model.state(1.0)
    assert np.all(q == 0.0) and np.all(v == 0.0) and np.all(a == 0.0)
    assert np.allclose(model.state(2.0)[0], 1.0)  # at and after the end: the point itself


def test_samples_grid_and_consistent_derivatives():
    """samples() covers [t0, t1] with the step, and its velocities are the derivative of its
    positions (a finite difference of the executed spline), its accelerations of those."""
    model = started(traj(P((1.0, 0.5), (0.3, 0.0), time_from_start=1.0),
                         P((0.0, 1.0), (0.0, 0.0), time_from_start=2.5)))
    t, q, v, a = model.samples(0.0, 3.0, 1e-3)
    assert t.shape == (3001,) and q.shape == v.shape == a.shape == (3001, 2)
    assert t[0] == 0.0 and abs(t[-1] - 3.0) < 1e-9
    inner = (t > 0.01) & (t < 2.49) & (np.abs(t - 1.0) > 0.01)
    assert np.allclose(np.gradient(q, t, axis=0)[inner], v[inner], atol=1e-5)
    assert np.allclose(np.gradient(v, t, axis=0)[inner], a[inner], atol=1e-2)
    assert np.allclose(q[t >= 2.5], [0.0, 1.0]) and np.all(v[t >= 2.5] == 0.0)


def test_pickup_at_next_update_from_the_state_then_newest_pending_wins():
    """A message received between updates waits for the next update; that update samples
    it from the state at that moment (not at receipt); of two pending, only the newer runs."""
    model = JtcModel(RULES, (0.0, 0.0), update_rate=100.0)
    model.update(0.0)
    assert model.receive(traj(P((1.0, 1.0), time_from_start=1.0)), 0.004) == ""
    assert np.all(model.state(0.009)[0] == 0.0) and model.pending is not None
    model.update(0.01)  # picked up: its start (stamp 0) is this update, not the receipt
    assert model.pending is None and model.pickups[-1][0] == 0.01
    assert np.allclose(model.state(0.51)[0], 0.5) and np.allclose(model.state(1.01)[0], 1.0)
    q_half = model.state(0.51)[0]
    model.receive(traj(P((-5.0, -5.0), time_from_start=1.0)), 0.505)
    model.receive(traj(P((3.0, 3.0), (0.0, 0.0), time_from_start=2.0)), 0.507)
    model.update(0.51)
    assert model.accepted == 3 and len(model.pickups) == 2  # the -5 goal never ran
    assert np.allclose(model.state(0.51)[0], q_half)  # continuous at the pickup
    # a cubic from (0.5, v = 1.0) at 0.51 to 3 at rest at 2.51
    q_mid = 0.5 * (0.5 + 3.0) + 2.0 * (1.0 - 0.0) / 8.0
    assert np.allclose(model.state(1.51)[0], q_mid)
    assert np.allclose(model.state(2.51)[0], 3.0)


def test_a_stamp_in_the_future_starts_then():
    """A non-zero stamp is the start: the first segment runs from the pickup to
    stamp + time_from_start."""
    model = started(traj(P((1.0, 1.0), time_from_start=1.0), stamp=5.0), t=2.0)
    assert np.allclose(model.state(4.0)[0], 0.5)  # linear over [2, 6]
    assert np.allclose(model.state(6.0)[0], 1.0)


def test_first_point_at_zero_time_is_a_jump():
    """time_from_start 0 with a zero stamp: the first point is reached at the pickup."""
    model = started(traj(P((1.0, 1.0), time_from_start=0.0)), t=3.0)
    assert np.allclose(model.state(3.0)[0], 1.0)


def test_after_the_end_it_holds_the_last_point():
    model = started(traj(P((1.0, 2.0), time_from_start=1.0)))
    for t in (1.0, 2.0, 100.0):
        q, v, a = model.state(t)
        assert np.all(q == [1.0, 2.0]) and np.all(v == 0.0) and np.all(a == 0.0)
    moving = started(traj(P((1.0, 2.0), (0.5, 0.0), (0.1, 0.0), (), 1.0)), rules=replace(
        RULES, allow_nonzero_velocity_at_trajectory_end=True))
    q, v, a = moving.state(50.0)  # JTC reports the last point's velocity, position frozen
    assert np.all(q == [1.0, 2.0]) and np.all(v == [0.5, 0.0]) and np.all(a == [0.1, 0.0])


def test_without_velocity_state_a_new_message_starts_from_zero_velocity():
    """set_point_before_trajectory_msg: no velocity state -> zeros where the first point has
    velocities; with velocity state, the segment starts at the measured velocity."""
    first = traj(P((2.0, 2.0), time_from_start=2.0))  # linear: 1 rad/s
    second = traj(P((2.0, 2.0), (0.0, 0.0), time_from_start=1.0))
    velocities = []
    for has_velocity_state in (True, False):
        model = started(first, has_velocity_state=has_velocity_state)
        model.receive(second, 1.0)
        model.update(1.0)
        velocities.append(model.state(1.0)[1])
        assert np.allclose(model.state(1.0)[0], 1.0)
    assert np.allclose(velocities[0], 1.0) and np.allclose(velocities[1], 0.0)


def test_partial_goal_is_filled_with_current_positions_and_sorted():
    rules = JtcRules(("a", "b", "c"), allow_partial_joints_goal=True)
    model = started(traj(P((30.0, 10.0), time_from_start=1.0), names=("c", "a")),
                    q0=(1.0, 2.0, 3.0), rules=rules)
    assert np.allclose(model.state(5.0)[0], [10.0, 2.0, 30.0])
    assert model.pickups[-1][1].joint_names == ("c", "a", "b")  # names keep the message order
    full = started(traj(P((3.0, 2.0, 1.0), time_from_start=1.0), names=("c", "b", "a")),
                   q0=(0.0, 0.0, 0.0), rules=JtcRules(("a", "b", "c")))
    assert np.allclose(full.state(1.0)[0], [1.0, 2.0, 3.0])


def test_repeated_name_is_accepted_and_the_hidden_joint_gets_a_stale_value():
    """JTC checks each name is a controller joint but not that each joint is named once;
    sort_to_local_joint_order writes through a static buffer, so the unnamed joint takes the
    value that buffer last held (here the previous message's)."""
    model = started(traj(P((7.0, 8.0), time_from_start=1.0)))
    repeated = traj(P((1.0, 2.0), time_from_start=1.0), names=("a", "a"))
    assert model.receive(repeated, 2.0) == ""
    model.update(2.0)
    assert np.allclose(model.state(3.0)[0], [2.0, 8.0])


def test_rejections_are_counted_and_do_not_disturb_the_motion():
    model = started(traj(P((1.0, 1.0), time_from_start=1.0)))
    error = model.receive(traj(P((0.0, 0.0), (1.0, 0.0), time_from_start=1.0)), 0.5)
    model.update(0.5)
    assert error.startswith("Velocity of last trajectory point of joint a is not zero")
    assert model.rejections == [error] and model.accepted == 1 and len(model.pickups) == 1
    assert np.allclose(model.state(1.0)[0], 1.0)


def test_forward_command_size_check_order_and_drops():
    """forward_command_controller: values in the order of its joints, written at the next
    update; a size mismatch is found by update() (its ERROR text, the arm stays), a
    non-finite value is dropped in the callback, an empty command is silently ignored."""
    model = ForwardCommandModel(("a", "b", "c"), (0.0, 0.0, 0.0))
    assert model.receive([1.0, 2.0, 3.0], 0.0) == ""
    assert np.all(model.state(0.0)[0] == 0.0)
    assert model.update(0.01) == ""
    assert np.all(model.state(0.01)[0] == [1.0, 2.0, 3.0])
    assert model.receive([5.0, 5.0], 0.015) == ""
    error = "command size (2) does not match number of interfaces (3)"
    assert model.update(0.02) == error and model.update(0.03) == error
    assert model.rejections == [error] and np.all(model.state(0.03)[0] == [1.0, 2.0, 3.0])
    nonfinite = model.receive([1.0, float("nan"), 1.0], 0.035)
    assert nonfinite == "Non-finite value received. Dropping message"
    assert model.update(0.04) == error  # the bad-sized command is still the stored one
    assert model.receive([], 0.045) == "" and model.update(0.05) == ""
    assert model.receive([2.0, 3.0, 4.0], 0.055) == "" and model.update(0.06) == ""
    q, v, _ = model.state(0.06)
    assert np.all(q == [2.0, 3.0, 4.0]) and np.allclose(v, [20.0, 20.0, 20.0])
    model.update(0.07)  # the same command again: at rest
    assert model.accepted == 2 and np.all(model.state(0.07)[1] == 0.0)
    assert len(model.rejections) == 2


def test_joint_state_model_takes_whole_named_setpoints():
    model = JointStateModel(("a", "b"), (0.0, 0.0))
    assert model.receive(("b", "a"), (2.0, 1.0), 1.0) == ""
    assert np.all(model.state(1.0)[0] == [1.0, 2.0])
    assert "unknown joints ['x']" in model.receive(("a", "x"), (0.0, 0.0), 1.1)
    assert "lacks joints ['b']" in model.receive(("a",), (0.0,), 1.1)
    assert "twice" in model.receive(("a", "a"), (0.0, 0.0), 1.1)
    assert "2 names but 1 positions" in model.receive(("a", "b"), (0.0,), 1.1)
    assert "non-finite" in model.receive(("a", "b"), (0.0, float("inf")), 1.1)
    assert len(model.rejections) == 5 and model.accepted == 1
    assert model.receive(("a", "b"), (1.5, 2.0), 1.5) == ""
    q, v, _ = model.state(1.5)
    assert np.all(q == [1.5, 2.0]) and np.allclose(v, [1.0, 0.0])


def test_continuous_joint_takes_the_short_way_round():
    """wraparound_joint: from 3.0 to -3.0 rad a wrapping joint moves +0.283 rad through pi
    (the state before is shifted by a turn), a plain joint moves -6 rad through 0."""
    msg = traj(P((-3.0, -3.0), time_from_start=1.0))
    model = started(msg, q0=(3.0, 3.0), angle_wraparound=(True, False))
    q, v, _ = model.state(0.5)
    assert np.allclose(q, [-np.pi, 0.0]) and np.allclose(v, [2 * np.pi - 6.0, -6.0])
    assert np.allclose(model.state(1.0)[0], [-3.0, -3.0])
