"""Outcome codes (app.outcomes) and IK questions (app.query), without ROS; the codes equal the
interface package's constants."""

import math

import numpy as np
import pytest

from blind_search_ik import SearchConfig, load_robot
from blind_search_ik.app import outcomes as oc
from blind_search_ik.app.controller import IkController
from blind_search_ik.app.query import IkQuery, QueryAnswerer, seed_joints
from blind_search_ik.app.robot_setup import load_robot_setup
from blind_search_ik.app.settings import NodeSettings
from blind_search_ik.app.targets import pose_matrix
from blind_search_ik.core.kinematics import make_transform, matrix_to_quat_xyzw
from blind_search_ik.core.pose_error import orientation_error
from blind_search_ik.core.robots import TOOL_DOWN
from blind_search_ik.core.search import BlindSearchSolver
from core_helpers import UR5_HOME, require_interfaces

DOWN = tuple(matrix_to_quat_xyzw(TOOL_DOWN))


def test_codes_equal_the_interface_constants():
    """The plain ints of app.outcomes are IkResult's constants (MoveIt's values)."""
    require_interfaces()
    from blind_search_ik_interfaces.msg import IkResult
    for code, name in oc.CODE_NAMES.items():
        assert getattr(IkResult, name) == code, name
    consts = {k for k in dir(IkResult) if k.isupper() and isinstance(getattr(IkResult, k), int)}
    assert consts == set(oc.CODE_NAMES.values())
    assert (oc.SUCCESS, oc.NO_IK_SOLUTION, oc.TIMED_OUT, oc.PREEMPTED) == (1, -31, -6, -7)
    assert (oc.INVALID_GOAL_CONSTRAINTS, oc.INVALID_ROBOT_STATE, oc.FRAME_TRANSFORM_FAILURE,
            oc.FAILURE) == (-16, -17, -21, 99999)


@pytest.mark.parametrize("ok, reason, code", [
    (True, "converged", oc.SUCCESS),
    (False, "not converged: time budget spent after 812 iterations", oc.TIMED_OUT),
    (False, "not converged: time budget spent after 9 iterations; held at the joint limits: "
            "elbow_joint", oc.TIMED_OUT),
    (False, "not converged: iteration budget spent after 20000 iterations", oc.NO_IK_SOLUTION),
    (False, "not converged: cmax reached from the seed and 40 restarts after 6150 iterations",
     oc.NO_IK_SOLUTION),
    (False, "not converged: cmax reached from the seed and 0 restarts after 150 iterations; "
            "held at the joint limits: a, b", oc.NO_IK_SOLUTION),
    (False, "held at the joint limits: a", oc.NO_IK_SOLUTION),
    (False, "out of reach: the target is 2 m from the first joint, the chain reaches 1.24 m",
     oc.NO_IK_SOLUTION),
    (False, "invalid target: the matrix contains NaN or inf", oc.INVALID_GOAL_CONSTRAINTS),
    (False, "setpoint failed the checks", oc.FAILURE),
    (False, "waypoint solution refused: joints ['a'] are outside their limits", oc.FAILURE),
])
def test_reason_to_code(ok, reason, code):
    assert oc.outcome_code(ok, reason) == code


def test_make_outcome_reports_the_forward_kinematics_errors():
    chain = load_robot("ur5")[0]
    q = chain.mid + 0.3
    T = make_transform(TOOL_DOWN, [0.4, 0.1, 0.3])
    out = oc.make_outcome(chain, oc.NO_IK_SOLUTION, "x", q, T)
    T_tip = chain.fk(q)
    assert out.position_error == pytest.approx(np.linalg.norm(T_tip[:3, 3] - T[:3, 3]))
    assert out.orientation_error == pytest.approx(orientation_error(T_tip[None], T)[0])
    assert out.joint_names == tuple(chain.joint_names) and out.code_name == "NO_IK_SOLUTION"
    none = oc.make_outcome(chain, oc.INVALID_GOAL_CONSTRAINTS, "y", chain.mid)
    assert math.isnan(none.position_error) and math.isnan(none.orientation_error)


def test_seed_joints_by_name():
    chain = load_robot("ur5")[0]
    names = list(chain.joint_names)
    q = np.linspace(-1.0, 1.0, chain.n)
    got, problem, clamped = seed_joints(chain, names[::-1] + ["other"], list(q[::-1]) + [9.0],
                                        chain.mid)
    assert problem == "" and clamped == [] and np.array_equal(got, q)
    assert np.array_equal(seed_joints(chain, [], [], q)[0], q)
    for bad_names, bad_q, why in ((names[1:], q[1:], "lacks chain joints ['shoulder_pan_joint']"),
                                  (names, q[1:], "lengths must match"),
                                  (names + names[:1], list(q) + [0.0], "duplicate"),
                                  (names, [math.nan] + list(q[1:]), "NaN or inf")):
        got, problem, _ = seed_joints(chain, bad_names, bad_q, chain.mid)
        assert got is None and why in problem
    high = q.copy()
    high[2] = 10.0  # elbow_joint: limits +-pi
    got, problem, clamped = seed_joints(chain, names, high, chain.mid)
    assert problem == "" and clamped == ["elbow_joint"] and got[2] == pytest.approx(math.pi)


def _controller(**config):
    results = []
    ctl = IkController(load_robot_setup(robot="ur5"), NodeSettings(), SearchConfig(**config),
                       lambda *a: None, lambda *a: None, lambda *a: None,
                       lambda tag, outcome: results.append((tag, outcome)))
    return ctl, results


def test_answerer_solves_from_the_seed_and_moves_nothing():
    """The answer is the solver's from the named seed, its errors are FK's, and the
    controller's joints are unchanged."""
    ctl, results = _controller()
    chain = ctl.setup.chain
    q_before = ctl.q.copy()
    T = make_transform(TOOL_DOWN, [0.4, 0.15, 0.3])
    seed = chain.mid + 0.2
    out = QueryAnswerer().answer(ctl.snapshot(), IkQuery(tuple(T[:3, 3]), DOWN, "",
                                                         tuple(chain.joint_names)[::-1],
                                                         tuple(seed[::-1])))
    T = pose_matrix(T[:3, 3], DOWN)  # what the answerer solves for, to the last bit
    ref = BlindSearchSolver(chain, SearchConfig()).solve(T, seed)
    assert out.code == oc.SUCCESS and np.array_equal(out.positions, ref.q)
    assert out.iterations == ref.iterations
    assert out.position_error == pytest.approx(np.linalg.norm(chain.fk(ref.q)[:3, 3] - T[:3, 3]),
                                               rel=1e-12, abs=1e-15)
    assert np.array_equal(ctl.q, q_before) and results == []


@pytest.mark.parametrize("query, code, why", [
    (IkQuery((0.4, 0.1, math.nan), DOWN), oc.INVALID_GOAL_CONSTRAINTS, "NaN"),
    (IkQuery((0.4, 0.1, 0.3), (0.0, 0.0, 0.0, 0.0)), oc.INVALID_GOAL_CONSTRAINTS, "zero quat"),
    (IkQuery((0.4, 0.1, 0.3), (0.0, 0.0, 0.0, 1.1)), oc.INVALID_GOAL_CONSTRAINTS, "unit quat"),
    (IkQuery((0.4, 0.1, 0.3), DOWN, "world"), oc.FRAME_TRANSFORM_FAILURE, "unknown frame"),
    (IkQuery((0.4, 0.1, 0.3), DOWN, "", ("elbow_joint",), (0.0,)), oc.INVALID_ROBOT_STATE,
     "lacks chain joints"),
    (IkQuery((0.4, 0.1, 0.3), DOWN, timeout=-1.0), oc.FAILURE, "invalid timeout"),
    (IkQuery((2.0, 0.0, 0.0), DOWN), oc.NO_IK_SOLUTION, "out of reach"),
    (IkQuery((0.0, 0.0, 0.0), DOWN, timeout=0.05), oc.TIMED_OUT, "time budget spent"),
], ids=["nan", "zero-quaternion", "non-unit", "frame", "seed", "timeout", "reach", "time"])
def test_answerer_failure_codes(query, code, why):
    ctl, _ = _controller()
    out = QueryAnswerer().answer(ctl.snapshot(), query)
    assert out.code == code and why in out.message
    chain = ctl.setup.chain
    assert np.all(np.isfinite(out.positions))
    assert np.all(out.positions >= chain.lower) and np.all(out.positions <= chain.upper)


def test_controller_emits_one_result_per_target_in_finishing_order():
    """Rejected, superseded (PREEMPTED, no flag) and solved targets each get one outcome with
    their tag; the error flag sink sees only the finished ones."""
    flags, results = [], []
    ctl = IkController(load_robot_setup(robot="ur5"), NodeSettings(max_joint_displacement=0.0),
                       SearchConfig(), lambda *a: None, lambda ok, *a: flags.append(ok),
                       lambda *a: None, lambda tag, outcome: results.append((tag, outcome.code)))
    T = make_transform(TOOL_DOWN, [0.4, 0.1, 0.3])
    assert ctl.submit(T, "", {}, tag="a")
    assert not ctl.submit(None, "", {}, "the position contains NaN", tag="b")
    assert not ctl.submit(T, "world", {}, tag="c")
    assert ctl.submit(T, "", {}, tag="d")  # supersedes a
    ctl.work()  # direct mode with the caps on: the solution may go out as capped steps
    while ctl.tick():
        pass
    assert results == [("b", oc.INVALID_GOAL_CONSTRAINTS), ("c", oc.FRAME_TRANSFORM_FAILURE),
                       ("a", oc.PREEMPTED), ("d", oc.SUCCESS)]
    assert flags == [False, False, True]  # ok of b, c (rejected) and d (solved)
    assert ctl.stats["dropped"] == 1


# ------------------------------------------------------------------ merged with the safety work
HOME6 = np.array(UR5_HOME)


def _recording(setup, clock=None, **values):
    """A controller whose flags, results (tag, code, message) and commands are recorded."""
    out = {"flags": [], "results": [], "commands": []}
    ctl = IkController(setup, NodeSettings(**values), SearchConfig(), out["commands"].append,
                       lambda ok, rejected, reason, vals: out["flags"].append((ok, reason)),
                       lambda *a: None,
                       lambda tag, o: out["results"].append((tag, o.code, o.message)),
                       clock=clock)
    return ctl, out


def test_refusals_before_a_robot_or_joint_states_have_their_codes():
    """"no robot model yet" is FAILURE (no joints in the outcome) and "no joint_states yet" is
    INVALID_ROBOT_STATE, each with the flag raised and exactly one result."""
    ctl, out = _recording(None)
    T = make_transform(TOOL_DOWN, [0.4, 0.1, 0.3])
    assert not ctl.submit(T, "", {}, tag="a")
    assert out["results"] == [("a", oc.FAILURE, oc.NO_MODEL)]
    assert out["flags"] == [(False, oc.NO_MODEL)]
    ctl, out = _recording(load_robot_setup(robot="ur5"), use_joint_states=True)
    assert not ctl.submit(T, "", {}, tag="b")
    assert out["results"] == [("b", oc.INVALID_ROBOT_STATE, oc.NO_JOINT_STATES)]
    assert out["flags"] == [(False, oc.NO_JOINT_STATES)]
    assert oc.kind_code("rejected", oc.NO_MODEL) == oc.FAILURE
    assert oc.kind_code("rejected", oc.NO_JOINT_STATES) == oc.INVALID_ROBOT_STATE
    assert oc.kind_code("stopped", "stopped") == oc.PREEMPTED
    assert oc.kind_code("rejected", "invalid target: NaN") == oc.INVALID_GOAL_CONSTRAINTS


def test_stop_and_supersede_are_preempted_once_and_only_stop_raises_the_flag():
    """A servo motion superseded by a newer target is PREEMPTED with no flag; ~/stop of the
    newer motion and of a pending target are PREEMPTED with the flag raised ("stopped"); every
    target has exactly one result."""
    ctl, out = _recording(load_robot_setup(robot="ur5"), mode="servo",
                          velocity_limit_scale=0.1, initial_positions=list(HOME6))
    start = ctl.setup.chain.fk(HOME6)[:3, 3]
    assert ctl.submit(make_transform(TOOL_DOWN, start + [0.0, -0.2, 0.0]), "", {}, tag="a")
    assert ctl.work() and ctl.tick() and ctl.tick()
    assert ctl.submit(make_transform(TOOL_DOWN, start + [0.0, 0.2, 0.0]), "", {}, tag="b")
    assert ctl.work() and ctl.tick()
    assert out["results"] == [("a", oc.PREEMPTED,
                               "superseded by a newer target during the servo motion")]
    assert out["flags"] == []
    assert ctl.submit(make_transform(TOOL_DOWN, start + [0.0, 0.1, 0.0]), "", {}, tag="c")
    n = len(out["commands"])
    assert ctl.stop() == ("stopped the motion in progress and the pending target and the arm "
                          "(braking to rest); targets are refused until ~/start")
    while ctl.tick():  # the commands brake to rest, each step smaller, then stop
        pass
    steps = np.abs(np.diff([c.positions for c in out["commands"][n - 1:]], axis=0)).max(axis=1)
    assert len(steps) > 1 and np.all(np.diff(steps) <= 1e-15)
    assert not ctl.tick()
    assert out["results"][1:] == [("b", oc.PREEMPTED, "stopped"), ("c", oc.PREEMPTED, "stopped")]
    assert out["flags"] == [(False, "stopped"), (False, "stopped")]
    assert ctl.stats["stopped"] == 2 and ctl.stats["dropped"] == 1


def test_a_pause_on_stale_joint_states_is_not_a_result():
    """Stale joint states pause the motion and raise the flag, but the target is not finished:
    no result until its motion ends (then exactly one, SUCCESS)."""
    now = [0.0]
    ctl, out = _recording(load_robot_setup(robot="ur5"), clock=lambda: now[0], mode="servo",
                          use_joint_states=True, velocity_limit_scale=0.2,
                          joint_states_timeout=0.5)
    chain = ctl.setup.chain
    ctl.set_measured(dict(zip(chain.joint_names, HOME6)))
    assert ctl.submit(make_transform(TOOL_DOWN, chain.fk(HOME6)[:3, 3] + [0.0, -0.03, 0.0]),
                      "", {}, tag="a") and ctl.work()
    assert ctl.tick()
    now[0] += 0.6
    assert ctl.tick()
    assert len(out["flags"]) == 1 and "stale" in out["flags"][0][1] and out["results"] == []
    while True:
        ctl.set_measured(dict(zip(chain.joint_names, out["commands"][-1].positions)))
        if not ctl.tick():
            break
    assert [(tag, code) for tag, code, _ in out["results"]] == [("a", oc.SUCCESS)]


def test_stop_during_a_direct_solve_runs_outside_the_lock():
    """The direct solve runs outside the controller's lock: ~/stop from another thread
    completes during it, finishes the target ("stopped", PREEMPTED), and the solve's answer
    is not published."""
    import threading

    ctl, out = _recording(load_robot_setup(robot="ur5"))
    direct, local = ctl._get_solvers()
    answered = []

    class StoppedMidway:
        def solve(self, T, q_seed=None):
            worker = threading.Thread(target=lambda: answered.append(ctl.stop()))
            worker.start()
            worker.join(timeout=10.0)  # would time out if the solve held the lock
            return direct.solve(T, q_seed)

    ctl._solvers = (StoppedMidway(), local)
    assert ctl.submit(make_transform(TOOL_DOWN, [0.4, 0.1, 0.3]), "", {}, tag="a")
    assert not ctl.work()
    assert answered == ["stopped the solve in progress; targets are refused until ~/start"]
    assert out["results"] == [("a", oc.PREEMPTED, "stopped")]
    assert out["flags"] == [(False, "stopped")] and out["commands"] == []
