"""Commands as a stock Jazzy controller takes and executes them (app layer, simulated clock).

The node's logic drives the mock controllers of ``blind_search_ik.app.jtc`` (JTC with
Jazzy's defaults; forward_command_controller), which apply the real acceptance rules and
execute what they accept from the state at each pickup. Every check is on what the
controller did: no message rejected, the executed spline within velocity_limit_scale x
the URDF limits and the acceleration cap, the end at rest and FK-true.
"""

import numpy as np
import pytest

from blind_search_ik.app.controller import STOPPED
from blind_search_ik.app.outcomes import NO_JOINT_STATES
from controller_rig import ControllerRig

SLACK = 1e-9
HOMES = {"ur5": np.array([0.0, -1.57, 1.57, -1.57, -1.57, 0.0]),
         "panda": np.array([0.0, -0.6, 0.0, -2.2, 0.0, 1.7, 0.8])}


def _targets(robot: str, count: int, spread: float, seed: int = 1) -> list:
    """Reachable targets: FK of joints near home (mid-size moves), each from the last."""
    rig = ControllerRig(robot)
    rng, q, out = np.random.default_rng(seed), HOMES[robot].copy(), []
    for _ in range(count):
        q = rig.chain.clamp(q + rng.uniform(-spread, spread, rig.chain.n))
        out.append(rig.chain.fk(q))
    return out


def _assert_reached(rig: ControllerRig, T) -> None:
    T_tip = rig.chain.fk(rig.q_now())
    cfg = rig.ctl.config
    assert np.linalg.norm(T_tip[:3, 3] - T[:3, 3]) <= cfg.etol * (1 + 1e-6)
    _, v, _ = rig.model.state(rig.now)
    assert np.all(v == 0.0)


@pytest.mark.parametrize("robot", ["ur5", "panda"])
@pytest.mark.parametrize("mode", ["direct", "servo"])
def test_jtc_takes_every_message_and_executes_within_the_caps(robot, mode):
    """6- and 7-joint arms, servo and direct, JTC with Jazzy's defaults: not one message is
    rejected, the spline JTC samples from its state stays within the velocity and
    acceleration caps, and each target ends FK-true at rest."""
    rig = ControllerRig(robot, "trajectory", q0=HOMES[robot], mode=mode,
                        velocity_limit_scale=0.5)
    for T in _targets(robot, 3, 0.3):
        assert rig.submit(T)
        rig.run_until_idle()
        _assert_reached(rig, T)
    assert [ok for ok, _ in rig.outcomes] == [True, True, True]
    assert rig.model.rejections == [] and rig.model.accepted == len(rig.commands) > 0
    v_ratio, a_ratio = rig.excess()
    assert v_ratio <= 1 + SLACK and a_ratio <= 1 + SLACK
    assert v_ratio > 0.3  # it moved at a real fraction of the cap
    for command in rig.commands:  # every message ends at rest, times strictly increasing
        assert np.all(command.velocities[-1] == 0.0) and np.all(np.diff(command.times) > 0)
        assert command.names == tuple(rig.chain.joint_names)


@pytest.mark.parametrize("robot", ["ur5", "panda"])
@pytest.mark.parametrize("mode", ["direct", "servo"])
def test_forward_position_controller_gets_its_joints_in_order_within_the_caps(robot, mode):
    """forward_position_controller: exactly its joints, in its order (reversed here), no
    rejection, each command one period's cap from the last, the end FK-true."""
    names = tuple(reversed(ControllerRig(robot).chain.joint_names))
    rig = ControllerRig(robot, "multi_array", q0=HOMES[robot], mode=mode,
                        velocity_limit_scale=0.5, command_joints=names)
    for T in _targets(robot, 2, 0.3, seed=2):
        assert rig.submit(T)
        rig.run_until_idle()
    assert [ok for ok, _ in rig.outcomes] == [True, True] and rig.model.rejections == []
    vcaps, _ = rig.caps()
    prev = HOMES[robot]
    for command in rig.commands:
        q = np.asarray(command.positions)[::-1]
        assert command.names == names
        assert np.all(np.abs(q - prev) <= vcaps / rig.ctl.settings.control_rate * (1 + SLACK))
        prev = q


@pytest.mark.parametrize("mode", ["direct", "servo"])
def test_a_jittery_control_timer_does_not_change_the_executed_curve(mode):
    """The node's timer late or early by up to 6 ms each 20 ms period: the points are timed in
    the node's clock and each message repeats the committed ones, so JTC (taking each message
    at its next update) still executes a curve within the velocity and acceleration caps."""
    rig = ControllerRig("ur5", "trajectory", q0=HOMES["ur5"], mode=mode, tick_jitter=3)
    for T in _targets("ur5", 2, 0.3, seed=5):
        assert rig.submit(T)
        rig.run_until_idle()
        _assert_reached(rig, T)
    assert rig.model.rejections == []
    v_ratio, a_ratio = rig.excess()
    assert v_ratio <= 1 + SLACK and a_ratio <= 1 + SLACK and v_ratio > 0.1  # it moved


@pytest.mark.parametrize("rate", [30.0, 50.0, 100.0])
def test_a_target_stream_hands_over_without_a_sawtooth(rate):
    """Targets streamed at 30-100 Hz along a line (servo): each new target goes on from the
    curve JTC follows, so the executed velocity never jumps (the acceleration cap holds
    through every hand-over) and the tip never steps back along the line (beyond the
    position tolerance)."""
    rig = ControllerRig("ur5", "trajectory", q0=HOMES["ur5"], mode="servo",
                        servo_linear_speed=0.1)
    T0 = rig.chain.fk(HOMES["ur5"])
    direction = np.array([0.0, 1.0, 0.0])
    steps_per_target = int(round(500.0 / rate))
    for i in range(1, 31):
        T = T0.copy()
        T[:3, 3] += direction * 0.1 / rate * i  # the stream moves at 0.1 m/s
        assert rig.submit(T)
        for _ in range(steps_per_target):
            rig.step()
    rig.run_until_idle()
    assert rig.model.rejections == []
    v_ratio, a_ratio = rig.excess()
    assert v_ratio <= 1 + SLACK and a_ratio <= 1 + SLACK
    t, q, _, _ = rig.executed()
    progress = np.array([rig.chain.fk(row)[:3, 3] @ direction for row in q[::5]])
    # never back along the line by more than the position tolerance (the waypoint answers
    # meet the line within it); a hand-over from a lagging measurement stepped back by mm
    assert np.max(np.maximum.accumulate(progress) - progress) <= rig.ctl.config.etol
    assert progress[-1] - progress[0] == pytest.approx(0.1 * 30 / rate, abs=1e-4)


@pytest.mark.parametrize("kind", ["trajectory", "multi_array"])
def test_controller_outputs_wait_for_measured_joints(kind):
    """With use_joint_states auto, trajectory and multi_array outputs refuse targets until
    the joints are measured; joint_state output runs open loop."""
    rig = ControllerRig("ur5", kind, q0=HOMES["ur5"], measured=False)
    T = _targets("ur5", 1, 0.1)[0]
    assert not rig.submit(T)
    assert rig.outcomes == [(False, NO_JOINT_STATES)] and rig.commands == []
    rig.measured = True
    rig.step()
    assert rig.submit(T)
    open_loop = ControllerRig("ur5", "joint_state", q0=HOMES["ur5"], measured=False)
    assert open_loop.ctl.submit(T, "", {})


@pytest.mark.parametrize("mode", ["direct", "servo"])
@pytest.mark.parametrize("kind", ["trajectory", "multi_array"])
def test_stale_joint_states_refuse_targets_brake_and_resume_from_rest(mode, kind):
    """Stale joint states: a target is refused (both modes); a motion in progress brakes to
    rest within the caps and holds, the flag raised; fresh ones resume it from rest, and it
    ends FK-true with no rejected message."""
    rig = ControllerRig("ur5", kind, q0=HOMES["ur5"], mode=mode, joint_states_timeout=0.1)
    far = rig.chain.fk(rig.chain.clamp(HOMES["ur5"] + 0.8))
    for _ in range(60):  # 0.12 s without joint states
        rig.step(measure=False)
    assert not rig.submit(far)
    assert "joint_states stale" in rig.outcomes[-1][1] and rig.commands == []
    rig.step()
    assert rig.submit(far)
    for _ in range(100):
        rig.step()
    moving_before = np.linalg.norm(rig.model.state(rig.now)[1])
    assert moving_before > 0.1
    n_flags = len(rig.outcomes)
    for _ in range(400):  # 0.8 s stale: brake, hold
        rig.step(measure=False)
    assert rig.outcomes[n_flags][0] is False and "braking to rest" in rig.outcomes[n_flags][1]
    assert np.all(rig.model.state(rig.now)[1] == 0.0)
    held = rig.q_now()
    for _ in range(10):
        rig.step(measure=False)
    assert np.array_equal(rig.q_now(), held)
    rig.run_until_idle()
    assert rig.outcomes[-1] == (True, "converged")
    assert np.linalg.norm(rig.chain.fk(rig.q_now())[:3, 3] - far[:3, 3]) <= 2e-5 * (1 + 1e-6)
    assert getattr(rig.model, "rejections", []) == []
    if kind == "trajectory":
        v_ratio, a_ratio = rig.excess()
        assert v_ratio <= 1 + SLACK and a_ratio <= 1 + SLACK


@pytest.mark.parametrize("mode", ["direct", "servo"])
@pytest.mark.parametrize("kind", ["trajectory", "multi_array"])
def test_stop_brakes_within_the_cap_and_latches_until_start(mode, kind):
    """~/stop mid-motion: the arm comes to rest no faster than the acceleration cap allows
    and holds; targets are refused ("stopped") until start(); then they are taken."""
    rig = ControllerRig("ur5", kind, q0=HOMES["ur5"], mode=mode)
    far = rig.chain.fk(rig.chain.clamp(HOMES["ur5"] + 0.8))
    assert rig.submit(far)
    for _ in range(150):
        rig.step()
    speed = rig.model.state(rig.now)[1] if kind == "trajectory" else (
        rig.ctl.dq * rig.ctl.settings.control_rate)  # the forward model's is per update
    assert np.linalg.norm(speed) > 0.1
    t_stop = rig.now
    said = rig.ctl.stop()
    assert said.endswith("targets are refused until ~/start")
    for _ in range(500):
        rig.step()
    assert np.all(rig.model.state(rig.now)[1] == 0.0)
    if kind == "trajectory":
        _, a_ratio = rig.excess(t_stop)
        assert a_ratio <= 1 + SLACK
    else:  # position steps shrink by at most the acceleration cap per period
        steps = np.diff([np.asarray(c.positions) for c in rig.commands], axis=0)
        _, acaps = rig.caps()
        dt = 1.0 / rig.ctl.settings.control_rate
        assert np.all(np.abs(np.diff(steps, axis=0)) <= acaps * dt * dt * (1 + 1e-6) + 1e-12)
    n = len(rig.commands)
    assert not rig.submit(far)
    assert rig.outcomes[-1] == (False, STOPPED) and len(rig.commands) == n
    assert rig.ctl.start() == "targets are taken again"
    assert rig.submit(far)
    rig.run_until_idle()
    assert rig.outcomes[-1] == (True, "converged")


def test_a_direct_answer_that_moves_a_joint_too_far_is_refused():
    """max_joint_displacement: a direct answer more than it from the measured joints is refused
    with the joint and the distance; nothing is published; a near target is taken."""
    rig = ControllerRig("ur5", "trajectory", q0=HOMES["ur5"], max_joint_displacement=0.5)
    far = rig.chain.fk(rig.chain.clamp(HOMES["ur5"] + np.array([1.2, 0, 0, 0, 0, 0])))
    assert rig.submit(far)
    ok, reason = rig.outcomes[-1]
    assert not ok and reason.startswith("answer refused: joint 'shoulder_pan_joint' would move")
    assert "more than max_joint_displacement 0.5" in reason and rig.commands == []
    near = rig.chain.fk(rig.chain.clamp(HOMES["ur5"] + 0.1))
    assert rig.submit(near)
    rig.run_until_idle()
    assert rig.outcomes[-1] == (True, "converged") and len(rig.commands) > 1


def test_a_solve_that_raises_is_answered_failure_and_the_next_target_works():
    """An exception in the solver ends its target with its text; the controller holds and
    takes the next target."""
    rig = ControllerRig("ur5", "trajectory", q0=HOMES["ur5"])
    T = _targets("ur5", 1, 0.2)[0]
    direct, local = rig.ctl._get_solvers()

    class Broken:
        def solve(self, T, seed):
            raise RuntimeError("injected")

    rig.ctl._solvers = (Broken(), local)
    assert rig.submit(T)
    assert rig.outcomes[-1] == (False, "solver error: RuntimeError: injected")
    rig.ctl._solvers = (direct, local)
    assert rig.submit(T)
    rig.run_until_idle()
    assert rig.outcomes[-1] == (True, "converged")


def test_a_stale_target_is_refused():
    """max_target_age: a stamped target older than it is refused; stamp 0 means now."""
    rig = ControllerRig("ur5", "trajectory", q0=HOMES["ur5"], max_target_age=0.5)
    for _ in range(1000):
        rig.step()
    T = _targets("ur5", 1, 0.1)[0]
    assert not rig.submit(T, stamp=rig.now - 0.6)
    assert rig.outcomes[-1][1].startswith("stale target: its stamp is 0.600 s old")
    assert rig.submit(T, stamp=rig.now - 0.4)
    assert rig.submit(T, stamp=0.0)


def test_a_target_is_refused_while_a_joint_is_measured_outside_its_limits():
    """A measured joint beyond its limits (a moved arm, a soft limit) refuses targets with its
    name and value: a motion from the clamped joints would start with a jump."""
    rig = ControllerRig("ur5", "trajectory", q0=HOMES["ur5"], measured=False)
    q = dict(zip(rig.chain.joint_names, HOMES["ur5"]))
    q["elbow_joint"] = float(rig.chain.upper[2]) + 0.01
    rig.ctl.set_measured(q)
    assert not rig.submit(_targets("ur5", 1, 0.1)[0])
    ok, reason = rig.outcomes[-1]
    assert not ok and reason.startswith("measured joints outside their limits: elbow_joint at")
    assert rig.commands == []
    q["elbow_joint"] = float(rig.chain.upper[2])
    rig.ctl.set_measured(q)
    assert rig.submit(_targets("ur5", 1, 0.1)[0])


def test_staleness_is_judged_from_the_header_stamp():
    """Joint states that arrive now but carry a stamp older than joint_states_timeout are
    stale (targets refused); a zero stamp counts as arrival time."""
    rig = ControllerRig("ur5", "trajectory", q0=HOMES["ur5"], measured=False,
                        joint_states_timeout=0.5)
    for _ in range(1000):  # 2 s of simulated time
        rig.step()
    q = dict(zip(rig.chain.joint_names, HOMES["ur5"]))
    rig.ctl.set_measured(q, stamp=rig.now - 0.8)
    T = _targets("ur5", 1, 0.1)[0]
    assert not rig.submit(T) and rig.outcomes[-1][1].startswith("joint_states stale: the last "
                                                                "one is 0.80 s old")
    rig.ctl.set_measured(q, stamp=0.0)
    assert rig.submit(T)
