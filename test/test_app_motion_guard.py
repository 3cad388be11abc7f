"""The slow-down and the stop of streamed motions near obstacles (app.motion_guard), on the
probe fixture: a sphere (radius 0.05) whose centre is the joints q, and a pillar sphere
(radius 0.1) at (-0.5, 0, 0), so every distance has a closed form."""

import re

import numpy as np
import pytest

from blind_search_ik.app.collision_setup import collision_checker
from blind_search_ik.app.commands import BrakeRun
from blind_search_ik.app.motion_guard import (MIN_SCALE, brake_end, cap_scale, floor_of,
                                              slowdown_scale, step_refusal)
from blind_search_ik.app.profile import braking_tail, point_state
from blind_search_ik.app.robot_setup import load_robot_setup
from collision_helpers import ARM4 as ARM4_PATH
from collision_helpers import PROBE

MARGIN, SLOWDOWN = 0.02, 0.1
PILLAR = np.array([-0.5, 0.0, 0.0])


def gap(q) -> float:
    """The closed-form distance [m] of the probe from the pillar."""
    return float(np.linalg.norm(np.asarray(q) - PILLAR)) - 0.15


@pytest.fixture(scope="module")
def checker():
    setup = load_robot_setup(urdf_path=PROBE, base_link="base", tip_link="probe")
    checker, _ = collision_checker(setup, {"collision_margin": MARGIN,
                                           "collision_slowdown_distance": SLOWDOWN})
    assert checker.slowdown_distance == SLOWDOWN and floor_of(checker) == 0.5 * MARGIN
    return checker


def test_the_scale_is_linear_from_the_slowdown_distance_to_the_floor():
    assert slowdown_scale(0.2, 0.01, 0.1) == 1.0
    assert slowdown_scale(0.1, 0.01, 0.1) == 1.0
    assert slowdown_scale(0.055, 0.01, 0.1) == pytest.approx(0.5, abs=1e-15)
    assert slowdown_scale(0.01, 0.01, 0.1) == 0.0 and slowdown_scale(-0.1, 0.01, 0.1) == 0.0
    assert slowdown_scale(0.02, 0.01, 0.0) == 1.0  # off: only the floor


def test_brake_end_is_where_brake_run_and_the_braking_tail_come_to_rest():
    rng = np.random.default_rng(3)
    for _ in range(50):
        q, dq = rng.uniform(-1, 1, 3), rng.uniform(-0.02, 0.02, 3)
        acc = rng.uniform(1e-4, 4e-3, 3)
        run = BrakeRun(q, dq, acc)
        while not run.step().done:
            pass
        np.testing.assert_allclose(brake_end(q, dq, acc), run.q, rtol=0, atol=1e-12)
        dt = 0.02  # the trajectory's tail of the same step, from its point
        P, W = point_state(q, dq, dt)
        tail, _ = braking_tail(P, W, acc / dt ** 2, dt)
        # it stops on the same line, no further than BrakeRun
        s = (tail[-1] - q) @ (run.q - q) / max((run.q - q) @ (run.q - q), 1e-300)
        assert -1e-9 <= s <= 1 + 1e-9
        np.testing.assert_allclose(tail[-1], q + s * (run.q - q), atol=1e-12)
    assert np.array_equal(brake_end(q, dq, None), q)


def test_cap_scale_follows_the_distance_and_brakes_within_the_acceleration_cap(checker):
    caps, acc = np.full(3, 0.02), np.full(3, 0.002)  # one acceleration step: 0.1 of the cap
    far = PILLAR + [0.35, 0.0, 0.0]  # 0.2 m away
    assert cap_scale(checker, far, np.zeros(3), caps, acc) == 1.0
    for d in (0.08, 0.055, 0.03, 0.012):
        q = PILLAR + [0.15 + d, 0.0, 0.0]
        s = max(MIN_SCALE, (d - 0.01) / (SLOWDOWN - 0.01))
        assert cap_scale(checker, q, np.zeros(3), caps, acc) == pytest.approx(s, abs=1e-9)
        fast = np.array([-0.02, 0.0, 0.0])  # at the cap: lowered by one acceleration step
        assert cap_scale(checker, q, fast, caps, acc) == pytest.approx(max(s, 0.9), abs=1e-9)


def test_a_step_or_a_braking_path_below_the_floor_is_refused(checker):
    acc = np.full(3, 0.002)
    start = PILLAR + [0.15 + 0.03, 0.0, 0.0]  # 3 cm from the pillar
    slow = np.array([-0.002, 0.0, 0.0])
    assert step_refusal(checker, start, start + slow, slow, acc) == ""
    into = np.array([-0.019, 0.0, 0.0])  # ends 1.1 cm away: its braking path crosses 1 cm
    assert gap(start + into) > 0.01 and gap(brake_end(start + into, into, acc)) < 0.01
    why = step_refusal(checker, start, start + into, into, acc)
    match = re.fullmatch(r"answer refused: collision: pillar and probe would be (-?\d\.\d{4}) m "
                         r"apart on its braking path \(the motion keeps 0\.0100 m, "
                         r"collision_margin 0\.0200 m\); the motion slowed and stops before it",
                         why)
    assert match, why
    assert float(match[1]) < 0.01
    over = np.array([-0.025, 0.0, 0.0])  # the step itself ends 0.5 cm away
    assert "0.0050 m apart on the step" in step_refusal(checker, start, start + over, over,
                                                         None)
    end = PILLAR + [0.15 + 0.015, 0.0, 0.0]  # 1.5 cm: keeps the floor, not the margin
    assert step_refusal(checker, end + [0.001, 0, 0], end, np.zeros(3), acc) == ""
    assert step_refusal(checker, end + [0.001, 0, 0], end, np.zeros(3), acc, end=True) == (
        "answer refused: collision: pillar and probe at 0.0150 m (collision_margin 0.0200 m) "
        "at the end of the motion; the motion slowed and stops before it")
    close = PILLAR + [0.155, 0.0, 0.0]  # 5 mm: already below the floor (an obstacle came)
    away, nearer = np.array([0.001, 0, 0]), np.array([-0.001, 0, 0])
    assert step_refusal(checker, close, close + away, away, acc) == ""
    assert "0.00" in step_refusal(checker, close, close + nearer, nearer, acc)


@pytest.mark.parametrize("value", [0.01, 0.02, -0.1, 11.0])
def test_a_slowdown_distance_neither_off_nor_above_the_margin_is_refused(value):
    setup = load_robot_setup(urdf_path=PROBE, base_link="base", tip_link="probe")
    with pytest.raises(ValueError, match=r"collision_slowdown_distance must be 0 \(off\) or "
                       r"in \(collision_margin 0.02, 10.0\] m"):
        collision_checker(setup, {"collision_margin": 0.02,
                                  "collision_slowdown_distance": value})


def test_a_collision_check_that_raises_stops_the_motion_before_any_command():
    """A checker whose distances raise: the servo run ends at its first step with the error
    as its reason (flag raised) and no command goes out."""
    from blind_search_ik.app.controller import IkController
    from blind_search_ik.app.settings import NodeSettings
    from blind_search_ik.core.config import SearchConfig
    from blind_search_ik.core.kinematics import make_transform
    from blind_search_ik.core.robots import TOOL_DOWN, robot_urdf
    from core_helpers import UNTIMED, UR5_HOME

    class Broken:
        margin, slowdown_distance = 0.02, 0.1

        def clearance(self, q):
            raise RuntimeError("no distance today")

        verify = clearance

    commands, flags = [], []
    setup = load_robot_setup(robot_description=robot_urdf("ur5"), tip_link="wrist_3_link")
    ctl = IkController(setup, NodeSettings(mode="servo", initial_positions=UR5_HOME),
                       SearchConfig(timeout=UNTIMED), commands.append,
                       lambda ok, rejected, reason, values: flags.append((ok, reason)),
                       lambda level, text: None)
    ctl.set_checker(Broken())
    T = make_transform(TOOL_DOWN, setup.chain.fk(np.array(UR5_HOME))[:3, 3] + [0.05, 0, 0])
    assert ctl.submit(T, "", {"frame_id": "", "target_stamp": "0"})
    ctl.work()
    for _ in range(100):  # it ends at its first step; a bound, not a wait
        if ctl.motion is None:
            break
        ctl.tick()
    assert ctl.motion is None and commands == []
    assert flags == [(False, "collision check error: RuntimeError: no distance today; the "
                             "motion stops before the step")]


def _arm4_servo(margin, obstacle):
    """An IkController on the 4-joint collision arm in mode servo (positions only), checking
    collisions with ``obstacle`` (YAML) at ``margin`` [m]; and its outcomes."""
    from blind_search_ik.app.controller import IkController
    from blind_search_ik.app.settings import NodeSettings
    from blind_search_ik.core.config import SearchConfig
    from core_helpers import UNTIMED

    setup = load_robot_setup(urdf_path=ARM4_PATH, base_link="base_link", tip_link="tool")
    checker, _ = collision_checker(setup, {"collision_margin": margin,
                                           "collision_obstacles": obstacle})
    commands, flags = [], []
    ctl = IkController(setup, NodeSettings(mode="servo", initial_positions=SEED4),
                       SearchConfig(timeout=UNTIMED, position_only=True), commands.append,
                       lambda ok, rejected, reason, values: flags.append((ok, reason)),
                       lambda level, text: None)
    ctl.set_checker(checker)
    return ctl, checker, commands, flags


SEED4 = [-0.67, 1.56, -1.36, 0.49]


def test_a_servo_line_ending_inside_the_margin_stops_before_its_end():
    """A ball 1.5 cm beyond the line's end (the tool's distance there): with collision_margin
    0.02 the end is refused (the way keeps the floor, 1 cm) and the arm stops short; with
    0.01 the line arrives."""
    from blind_search_ik.core.collision.scene import load_obstacles
    from blind_search_ik.core.kinematics import make_transform

    setup = load_robot_setup(urdf_path=ARM4_PATH, base_link="base_link", tip_link="tool")
    chain = setup.chain
    q_end = np.array(SEED4) + [0.15, 0.0, 0.0, 0.0]
    p_start, p_end = chain.fk(np.array(SEED4))[:3, 3], chain.fk(q_end)[:3, 3]
    centre = p_end + 0.1 * (p_end - p_start) / np.linalg.norm(p_end - p_start)
    probe = f"ball: {{type: sphere, radius: 0.001, xyz: {centre.tolist()}}}"
    _, probe_checker, _, _ = _arm4_servo(0.0, probe)
    radius = probe_checker.verify(q_end).distance + 0.001 - 0.015
    ball = f"ball: {{type: sphere, radius: {radius}, xyz: {centre.tolist()}}}"
    for margin, arrives in ((0.02, False), (0.01, True)):
        ctl, checker, commands, flags = _arm4_servo(margin, ball)
        assert [o.name for o in checker.static] == [o.name for o in load_obstacles(ball)]
        assert ctl.submit(make_transform(np.eye(3), p_end), "",
                          {"frame_id": "", "target_stamp": "0"})
        ctl.work()
        for _ in range(2000):  # a bound, not a wait: the line takes about 40 periods
            if ctl.motion is None:
                break
            ctl.tick()
        assert ctl.motion is None and len(commands) > 5
        (ok, reason), = flags
        q_last = np.asarray(commands[-1].positions)
        if arrives:
            assert ok, reason
            assert np.linalg.norm(chain.fk(q_last)[:3, 3] - p_end) <= 1e-3
        else:
            assert not ok and reason.startswith("answer refused: collision: ")
            assert reason.endswith("at the end of the motion; the motion slowed and stops "
                                   "before it") and "ball" in reason
            assert np.linalg.norm(chain.fk(q_last)[:3, 3] - p_end) > 0.0
        for c in commands:  # every command keeps the floor, by coal
            assert checker.verify(np.asarray(c.positions)).distance >= 0.5 * margin
