"""Goals beyond a pose on the node: GoalTerm terms on compute_ik, the goal parameters of
target_pose, the target_point topic, and every bad field refused with its reason.

The answers are checked with yourdfpy's forward kinematics of the returned joints (not the
node's chain nor the terms' own code): the geometry each kind asks for, within its tolerance.
"""

import math

import numpy as np
import pytest
import yourdfpy
from geometry_msgs.msg import Point, PointStamped, Vector3

from blind_search_ik.app import outcomes as oc
from blind_search_ik.core.kinematics import make_transform, rpy_to_matrix
from blind_search_ik.core.robots import TOOL_DOWN, robot_path
from blind_search_ik.ros.conversions import pose_stamped
from core_helpers import ETOL, OTOL, require_interfaces

GOOD = [0.45, 0.1, 0.35]
T_GOOD = make_transform(TOOL_DOWN, GOOD)
# The tool-down target turned 1 rad about its own z axis: for a free z axis the same goal.
T_TURNED = T_GOOD @ make_transform(rpy_to_matrix([0.0, 0.0, 1.0]), [0.0, 0.0, 0.0])
UR5_LINKS = ("shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link",
             "wrist_2_link", "wrist_3_link", "tool0")
NAN = math.nan
# The node's kernel: the default (auto: numba when it imports, compiled goal search).
KERNEL = {}


@pytest.fixture(autouse=True)
def _interfaces(ros):
    require_interfaces()


@pytest.fixture(scope="module", autouse=True)
def _goal_kernels_compiled():
    """One goal solve of each hard kind in this process first, so that the node's solves
    (in process too) find the compiled goal search ready: a first compilation inside a
    request would outlast the harness's wait for its answer."""
    from blind_search_ik import BlindSearchSolver, SearchConfig, load_robot
    from blind_search_ik.core.goals import Goal, build_term

    chain, _ = load_robot("ur5")
    solver = BlindSearchSolver(chain, SearchConfig(max_iterations=50, restarts=0))
    p = T_GOOD[:3, 3]
    for terms in ([build_term("free_axis", target=T_TURNED, axis=[0, 0, 1])],
                  [build_term("axis_bounds", target=T_GOOD, position_bounds=[0.01] * 3,
                              rotation_bounds=[0.01, 0.01, math.inf], link="wrist_3_link")],
                  [build_term("look_at", point=p, axis=[0, 0, 1])],
                  [build_term("pose", target=T_GOOD),
                   build_term("plane", point=p, normal=[0, 0, 1], link="forearm_link")],
                  [build_term("line", point=p, direction=[0, 0, 1]),
                   build_term("posture", weight=0.1)]):
        solver.solve(Goal(terms), chain.mid)


@pytest.fixture(scope="module")
def ur5_fk():
    """``fk(q, link) -> (4, 4)``: yourdfpy's transform of a UR5 link in base_link."""
    robot = yourdfpy.URDF.load(robot_path("ur5"), build_scene_graph=True, load_meshes=False)

    def fk(names, q, link="tool0"):
        robot.update_cfg(dict(zip(names, q)))
        return robot.get_transform(link, "base_link")
    return fk


def term(kind, **fields):
    """A GoalTerm: ``target`` a (4, 4) pose, ``point`` and the vectors (3,) sequences."""
    from blind_search_ik_interfaces.msg import GoalTerm

    msg = GoalTerm(kind=kind)
    for name, value in fields.items():
        if name == "target":
            msg.target = pose_stamped(np.asarray(value, float)).pose
        elif name == "point":
            msg.point = Point(x=float(value[0]), y=float(value[1]), z=float(value[2]))
        elif name in ("axis", "normal", "direction", "position_bounds", "rotation_bounds"):
            setattr(msg, name, Vector3(x=float(value[0]), y=float(value[1]),
                                       z=float(value[2])))
        else:
            setattr(msg, name, value)
    return msg


def point_msg(xyz, frame=""):
    msg = PointStamped()
    msg.header.frame_id = frame
    msg.point.x, msg.point.y, msg.point.z = (float(v) for v in xyz)
    return msg


def angle(u, v):
    u, v = np.asarray(u, float), np.asarray(v, float)
    return float(np.arccos(np.clip(u @ v / np.linalg.norm(u) / np.linalg.norm(v), -1, 1)))


def errors_of(answer) -> dict:
    assert len(answer.term_names) == len(answer.term_errors)
    return dict(zip(answer.term_names, answer.term_errors))


def code_name(code):
    return oc.CODE_NAMES.get(code, str(code))


def assert_free_axis_met(fk, answer, T, axis=(0.0, 0.0, 1.0)):
    """The tip at T's origin, its axis along T's same axis (yourdfpy FK)."""
    T_tip = fk(answer.solution.name, answer.solution.position)
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    assert np.linalg.norm(T_tip[:3, 3] - T[:3, 3]) <= ETOL
    assert angle(T_tip[:3, :3] @ a, T[:3, :3] @ a) <= OTOL
    return T_tip


# ------------------------------------------------------------------ compute_ik with terms
def test_service_free_axis_term(rig, ur5_fk):
    """A free z axis: the turned target is met up to its turn (the tip's z axis along the
    target's, the tip at its origin), and the answer's term errors are those of the joints;
    the pose errors are NaN (no single pose target)."""
    r = rig(**KERNEL)
    a = r.ask(terms=[term("free_axis", target=T_TURNED, axis=(0.0, 0.0, 2.0))])
    assert code_name(a.error_code) == "SUCCESS", a.message
    T_tip = assert_free_axis_met(ur5_fk, a, T_TURNED)
    errors = errors_of(a)
    assert list(errors) == ["free_axis.position", "free_axis.orientation"]
    assert errors["free_axis.position"] == pytest.approx(
        np.linalg.norm(T_tip[:3, 3] - T_TURNED[:3, 3]), abs=1e-9)
    assert errors["free_axis.orientation"] == pytest.approx(
        angle(T_tip[:3, 2], T_TURNED[:3, 2]), abs=1e-6)
    assert math.isnan(a.position_error) and math.isnan(a.orientation_error)
    assert r.commands_sent == 0 and r.results == []  # the service moves nothing


def test_service_plane_on_another_link(rig, ur5_fk):
    """A plane term on forearm_link (the elbow), in a frame that is not the base (resolved at
    the node's joints): the link's origin ends on the plane, as yourdfpy places it."""
    r = rig(**KERNEL)
    a = r.ask(terms=[term("plane", link="forearm_link", frame_id="shoulder_link",
                          point=(0.0, 0.0, 0.2), normal=(0.0, 0.0, 1.0),
                          position_tolerance=1e-4)])
    assert code_name(a.error_code) == "SUCCESS", a.message
    names, q = a.solution.name, a.solution.position
    # the frame where it was when the request came: at the node's joints
    T_shoulder = ur5_fk(names, r.node.ik.current_q(), "shoulder_link")
    p_elbow = ur5_fk(names, q, "forearm_link")[:3, 3]
    normal, point = T_shoulder[:3, 2], T_shoulder[:3, :3] @ [0.0, 0.0, 0.2] + T_shoulder[:3, 3]
    assert abs(float(normal @ (p_elbow - point))) <= 1e-4
    assert list(errors_of(a)) == ["plane"]


def test_service_combined_pose_and_elbow_plane(rig, ur5_fk):
    """The tip pose and the elbow in a plane, both met: the plane passes through the elbow of
    another solution of the same pose than the plain pose answer's, 0.1 m away or more, so
    only the other branch meets both."""
    r = rig(**KERNEL)
    plain = r.ask(T_GOOD)
    assert code_name(plain.error_code) == "SUCCESS", plain.message
    names = plain.solution.name
    elbow_a = ur5_fk(names, plain.solution.position, "forearm_link")[:3, 3]
    # another solution of the pose: the same joints with the elbow flipped, found by asking
    # from seeds until one answer's elbow is elsewhere
    rng = np.random.default_rng(3)
    chain = r.node.ik.setup.chain
    for _ in range(30):
        seed = rng.uniform(chain.lower, chain.upper)
        other = r.ask(T_GOOD, seed=(chain.joint_names, seed))
        elbow_b = ur5_fk(names, other.solution.position, "forearm_link")[:3, 3]
        if other.error_code == oc.SUCCESS and np.linalg.norm(elbow_b - elbow_a) > 0.1:
            break
    else:
        pytest.fail("no second solution of the pose found")
    normal = (elbow_b - elbow_a) / np.linalg.norm(elbow_b - elbow_a)
    a = r.ask(terms=[term("pose", target=T_GOOD),
                     term("plane", name="elbow", link="forearm_link", point=elbow_b,
                          normal=normal)])
    assert code_name(a.error_code) == "SUCCESS", a.message
    q = a.solution.position
    T_tip = ur5_fk(names, q)
    assert np.linalg.norm(T_tip[:3, 3] - T_GOOD[:3, 3]) <= ETOL
    assert angle(T_tip[:3, 2], T_GOOD[:3, 2]) <= OTOL and \
        angle(T_tip[:3, 0], T_GOOD[:3, 0]) <= OTOL
    assert abs(float(normal @ (ur5_fk(names, q, "forearm_link")[:3, 3] - elbow_b))) <= ETOL
    assert list(errors_of(a)) == ["pose.position", "pose.orientation", "elbow"]


def test_service_without_terms_is_the_pose_request(rig):
    """No terms: the pose target as before, no term errors, the real pose errors."""
    a = rig().ask(T_GOOD)
    assert code_name(a.error_code) == "SUCCESS" and a.message == "converged"
    assert list(a.term_names) == [] and list(a.term_errors) == []
    assert a.position_error <= ETOL and a.orientation_error <= OTOL


BAD_TERMS = [
    ([term("pose", target=T_GOOD, link="nowhere")], "INVALID_GOAL_CONSTRAINTS",
     "terms[0] (pose): pose.link: unknown link 'nowhere'; the chain's links are: "
     + ", ".join(UR5_LINKS)),
    ([term("free_axis", target=T_GOOD)], "INVALID_GOAL_CONSTRAINTS",
     "terms[0] (free_axis): free_axis.axis: zero vector"),
    ([term("pose", target=T_GOOD, position_tolerance=-0.001)], "INVALID_GOAL_CONSTRAINTS",
     "terms[0] (pose): pose.position_tolerance: must be >= 0, got -0.001"),
    ([term("pose", target=T_GOOD, orientation_tolerance=NAN)], "INVALID_GOAL_CONSTRAINTS",
     "pose.orientation_tolerance: must be >= 0, got nan"),
    ([term("pose", target=T_GOOD), term("plane", point=(0.0, NAN, 0.0),
                                        normal=(0.0, 0.0, 1.0))],
     "INVALID_GOAL_CONSTRAINTS", "terms[1] (plane): plane.point: contains NaN or inf"),
    ([term("line", point=(0.4, 0.0, 0.3), direction=(0.0, 0.0, 0.0))],
     "INVALID_GOAL_CONSTRAINTS", "terms[0] (line): line.direction: zero vector"),
    ([term("axis_bounds", target=T_GOOD, position_bounds=(0.01, -0.01, 0.01))],
     "INVALID_GOAL_CONSTRAINTS", "axis_bounds.position_bounds: expected 3 numbers >= 0"),
    ([term("posture", weight=-1.0)], "INVALID_GOAL_CONSTRAINTS",
     "terms[0] (posture): posture.weight: must be >= 0 and finite"),
    ([term("posture", q_ref=[0.0, 0.0])], "INVALID_GOAL_CONSTRAINTS",
     "posture.q_ref: expected shape (6,)"),
    ([term("elbow_up")], "INVALID_GOAL_CONSTRAINTS",
     "terms[0] (elbow_up): kind: unknown goal kind 'elbow_up'; kinds: pose, position, "
     "free_axis, axis_bounds, look_at, plane, line, posture, displacement, limit_margin, "
     "manipulability"),
    ([term("user")], "INVALID_GOAL_CONSTRAINTS", "Python API only"),
    ([term("pose", target=T_GOOD), term("pose", target=T_GOOD)], "INVALID_GOAL_CONSTRAINTS",
     "term names must be unique, repeated: ['pose']"),
    ([term("plane", frame_id="world", point=(0.0, 0.0, 0.3), normal=(0.0, 0.0, 1.0))],
     "FRAME_TRANSFORM_FAILURE", "terms[0] (plane): unknown frame 'world'"),
]


@pytest.mark.parametrize("terms, code, why", BAD_TERMS, ids=[
    "unknown-link", "zero-axis", "negative-tolerance", "nan-tolerance", "nan-point",
    "zero-direction", "negative-bound", "negative-weight", "q-ref-length", "unknown-kind",
    "user-kind", "repeated-name", "unknown-frame"])
def test_service_refuses_each_bad_field(rig, ros, terms, code, why):
    """Each bad field: refused with its code and a message naming the term and the field;
    the joints reported are the node's own (nothing solved), and nothing moves."""
    r = rig(**KERNEL)
    a = r.ask(terms=terms)
    assert code_name(a.error_code) == code, a.message
    assert a.message.startswith("invalid goal: ") and why in a.message, a.message
    assert a.iterations == 0
    assert r.commands_sent == 0


def test_service_nan_target_quaternion_is_named(rig):
    """A term's target with a zero quaternion: refused, naming the term and its target."""
    msg = term("free_axis", axis=(0.0, 0.0, 1.0))
    msg.target.orientation.w = 0.0
    a = rig().ask(terms=[msg])
    assert code_name(a.error_code) == "INVALID_GOAL_CONSTRAINTS"
    assert a.message == ("invalid goal: terms[0] (free_axis): free_axis.target: the orientation "
                         "is a zero quaternion (x = y = z = w = 0)")


# ------------------------------------------------------------------ target_pose's goal
def test_parameter_goal_free_axis_on_target_pose(rig, ur5_fk):
    """goal free_axis, goal_axis [0, 0, 1]: a turned target_pose is reached up to its turn,
    the command is the answer, and ik_result carries the term errors and the FK errors
    against the pose sent (its orientation error the turn, 1 rad)."""
    r = rig(goal="free_axis", goal_axis=[0.0, 0.0, 1.0], **KERNEL)
    out = r.solve(T_TURNED)
    assert out.flag is False, out.diag["message"]
    result = r.results[-1]
    assert code_name(result.error_code) == "SUCCESS"
    assert_free_axis_met(ur5_fk, result, T_TURNED)
    np.testing.assert_array_equal(out.setpoints[-1].position, result.solution.position)
    assert list(errors_of(result)) == ["free_axis.position", "free_axis.orientation"]
    assert result.position_error <= ETOL
    assert result.orientation_error > 0.5  # the turn the goal leaves free


def test_parameter_goal_pose_is_the_plain_pose_solve(rig):
    """The default goal (pose, no goal_link): the answers are today's, no term errors."""
    r = rig()
    out = r.solve(T_GOOD)
    assert out.flag is False and list(r.results[-1].term_names) == []


@pytest.mark.parametrize("values, why", [
    (dict(goal_axis=[0.0, 0.0, 0.0]), "goal free_axis (goal_axis [0, 0, 0]): free_axis.axis: "
     "zero vector"),
    (dict(goal_axis=[0.0, 1.0]), "free_axis.axis: expected shape (3,), got (2,)"),
    (dict(goal_axis=[0.0, NAN, 1.0]), "free_axis.axis: contains NaN or inf"),
    (dict(goal_link="nowhere"), "goal free_axis (goal_link 'nowhere'"),
    (dict(mode="servo"), "goal free_axis needs mode direct"),
    (dict(goal="axis_bounds"), "goal axis_bounds: goal_position_bounds is unset"),
    (dict(goal_rotation_bounds=[0.1, -0.1, math.inf]),
     "axis_bounds.rotation_bounds: expected 3 numbers >= 0 (inf: free), got [0.1, -0.1, inf]"),
    (dict(goal="sideways"), "goal must be one of"),
    (dict(target_point_goal="pose"), "target_point_goal must be one of"),
], ids=["zero-axis", "short-axis", "nan-axis", "unknown-link", "servo", "bounds-unset",
        "negative-bound", "unknown-goal", "unknown-point-goal"])
def test_bad_goal_parameter_is_refused_with_its_reason(rig, values, why):
    """A bad goal parameter is refused when it is set, with the reason; the goal in force
    stays, and a target after it is still solved with it."""
    r = rig(goal="free_axis", **KERNEL)
    results = r.set_params(**values)
    assert not all(res.successful for res in results)
    assert why in results[0].reason, results[0].reason
    assert r.node.ik.settings.goal == "free_axis" and r.node.ik.settings.mode == "direct"
    assert r.solve(T_TURNED).flag is False


def test_bad_goal_parameter_at_start_is_a_configuration_error(ros):
    """A node started with a goal the chain refuses does not start; the error names it."""
    from rclpy.parameter import Parameter
    from blind_search_ik.ros.node import BlindSearchIkNode

    with pytest.raises(ValueError, match="goal_link 'nowhere'.*the chain's links are"):
        BlindSearchIkNode(context=ros.context, namespace=ros.namespace(),
                          parameter_overrides=[Parameter("robot", value="ur5"),
                                               Parameter("goal", value="position"),
                                               Parameter("goal_link", value="nowhere")])


def test_parameter_goal_axis_bounds_and_link(rig, ur5_fk):
    """goal axis_bounds on wrist_3_link: its origin within the box about the target and its
    rotation within the bounds (z free), in the target frame, by yourdfpy's FK."""
    bounds, rot = [0.002, 0.002, 0.002], [0.01, 0.01, math.inf]
    r = rig(goal="axis_bounds", goal_link="wrist_3_link", goal_position_bounds=bounds,
            goal_rotation_bounds=rot, **KERNEL)
    T = T_TURNED
    out = r.solve(T)
    assert out.flag is False, out.diag["message"]
    result = r.results[-1]
    T_link = ur5_fk(result.solution.name, result.solution.position, "wrist_3_link")
    d = T[:3, :3].T @ (T_link[:3, 3] - T[:3, 3])
    assert np.all(np.abs(d) <= np.array(bounds) + 1e-12)
    R = T[:3, :3].T @ T_link[:3, :3]  # a rotation within x and y bounds of 0.01 rad
    assert angle(R[:, 2], [0.0, 0.0, 1.0]) <= 0.02


# ------------------------------------------------------------------ target_point
def test_target_point_position_goal(rig, ur5_fk):
    """target_point (default target_point_goal position): the tip's origin at the point
    (yourdfpy FK), one ik_result with the message's header, its orientation error NaN."""
    r = rig(**KERNEL)
    out = r.solve(msg=point_msg([0.4, -0.2, 0.3]))
    assert out.flag is False, out.diag["message"]
    result = r.results[-1]
    assert code_name(result.error_code) == "SUCCESS" and len(r.results) == 1
    T_tip = ur5_fk(result.solution.name, result.solution.position)
    assert np.linalg.norm(T_tip[:3, 3] - [0.4, -0.2, 0.3]) <= ETOL
    assert result.position_error == pytest.approx(
        np.linalg.norm(T_tip[:3, 3] - [0.4, -0.2, 0.3]), abs=1e-9)
    assert math.isnan(result.orientation_error) and list(errors_of(result)) == ["position"]
    np.testing.assert_array_equal(out.setpoints[-1].position, result.solution.position)


def test_target_point_look_at_on_a_link_frame(rig, ur5_fk):
    """target_point_goal look_at, goal_axis [0, 0, 1]: the tool's z axis points at the point,
    given in another link's frame (resolved at the current joints)."""
    r = rig(target_point_goal="look_at", goal_axis=[0.0, 0.0, 1.0], **KERNEL)
    chain = r.node.ik.setup.chain
    p_link = [0.3, 0.2, -0.1]
    T_frame = ur5_fk(chain.joint_names, r.node.ik.current_q(), "upper_arm_link")
    p_base = T_frame[:3, :3] @ p_link + T_frame[:3, 3]
    out = r.solve(msg=point_msg(p_link, frame="upper_arm_link"))
    assert out.flag is False, out.diag["message"]
    result = r.results[-1]
    T_tip = ur5_fk(result.solution.name, result.solution.position)
    assert angle(T_tip[:3, 2], p_base - T_tip[:3, 3]) <= OTOL
    assert list(errors_of(result)) == ["look_at"]


def test_a_burst_of_points_gets_one_result_each(rig):
    """Five target_point messages at once: five ik_result messages, one per stamp; the
    newest is solved, those waiting behind it are superseded."""
    from builtin_interfaces.msg import Time

    r = rig(**KERNEL)
    stamps = [r.send(msg=point_msg([0.4, 0.1 * i - 0.2, 0.3]), stamp=Time(sec=1000 + i))
              for i in range(5)]
    assert r.spin_until(lambda: len(r.results) >= 5), len(r.results)
    r.h.spin_briefly()
    got = sorted(f"{m.header.stamp.sec}.{m.header.stamp.nanosec:09d}" for m in r.results)
    assert got == sorted(stamps) and len(r.results) == 5
    codes = {f"{m.header.stamp.sec}.{m.header.stamp.nanosec:09d}": code_name(m.error_code)
             for m in r.results}
    assert codes[stamps[-1]] == "SUCCESS"
    assert set(codes.values()) <= {"SUCCESS", "PREEMPTED"}


@pytest.mark.parametrize("params, msg, code, why", [
    (dict(), point_msg([0.4, NAN, 0.3]), "INVALID_GOAL_CONSTRAINTS",
     "invalid target: the position contains NaN or inf"),
    (dict(), point_msg([0.4, 0.1, 0.3], frame="world"), "FRAME_TRANSFORM_FAILURE",
     "invalid target: unknown frame 'world'"),
    (dict(mode="servo"), point_msg([0.4, 0.1, 0.3]), "INVALID_GOAL_CONSTRAINTS",
     "invalid target: mode servo streams a straight line to a pose; target_point (position) "
     "needs mode direct"),
], ids=["nan", "unknown-frame", "servo"])
def test_bad_target_point_is_refused_and_nothing_moves(rig, params, msg, code, why):
    """A bad target_point: the flag, its ik_result with the code and reason, no command."""
    r = rig(**KERNEL, **params)
    out = r.solve(msg=msg)
    assert out.flag is True and out.setpoints == [] and r.commands_sent == 0
    result = r.results[-1]
    assert code_name(result.error_code) == code and result.message.startswith(why), \
        result.message
