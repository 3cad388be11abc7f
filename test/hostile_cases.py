"""The hostile inputs and the servo run they meet, in one place: the tests in
test_ros_hostile.py check that each is refused with its reason (an outcome), and
bench/timing_marks.py measures how soon (a speed, with its pass mark of 1 s).

``REFUSALS`` names every input that the node must refuse with a log line: for each, the extra
node parameters of its run, and ``build(run, tmp_dir) -> (send, words)``, which makes the
input beforehand and returns the call that hands it over and the words of the log line.
"""

import gc
import os
import time

import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.core.robots import TOOL_DOWN, robot_urdf
from blind_search_ik.core.urdf import MAX_LINKS, MAX_URDF_CHARS
from blind_search_ik.testing.harness import pose_msg
from setpoint_checks import assert_reaches

HOME = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0]
UR5 = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
       "wrist_2_joint", "wrist_3_joint")
RSS_BOUND = 50 * 1024  # [KiB]
ETOL, OTOL = 2e-5, 1e-4


def rss_kib() -> int:
    with open("/proc/self/status", encoding="ascii") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))


class RunInProgress:
    """A servo run of about 2 s toward a target, started before the hostile input."""

    def __init__(self, rig, ros, **params):
        # The robot comes from the robot_description topic, so that hostile descriptions on
        # that topic reach the node (a robot named by a parameter closes the topic).
        self.r = rig(mode="servo", servo_linear_speed=0.05, initial_positions=HOME, robot="",
                     **params)
        self.r.description_pub.publish(String(data=robot_urdf("ur5")))
        assert self.r.spin_until(lambda: self.r.node.ik.setup is not None), "no robot"
        self.chain = self.r.node.ik.setup.chain  # the topic's ur5, cut where the URDF branches
        assert self.chain.joint_names == UR5
        start = self.chain.fk(np.array(HOME))  # the tip's pose at HOME, moved 0.1 m along -y
        self.T = make_transform(start[:3, :3], start[:3, 3] + [0.0, -0.1, 0.0])
        self.label = self.r.node.ik.setup.label
        if params.get("use_joint_states"):  # targets wait for the first complete joint_states
            assert self.r.spin_until(lambda: self.r.joint_pub.get_subscription_count() > 0)
            self.r.joint_pub.publish(JointState(name=list(UR5), position=list(HOME)))
            assert self.r.spin_until(lambda: self.r.node.ik.measured is not None)
        self.stamp = self.r.send(self.T)
        assert self.r.spin_until(lambda: len(self.r.setpoints) >= 3), "the run did not start"
        self.refusal_delays = []  # [s] per refused input: handed over -> its log line
        gc.collect()
        self.rss0 = rss_kib()

    def running(self) -> bool:
        return self.stamp not in self.r.diags

    def refused(self, send, *words) -> str:
        """``send()`` the input (made beforehand); returns the node's log line that holds
        ``words`` (a positive barrier), which must come while the run is still going.

        How soon it came is recorded in ``refusal_delays`` (asserted by no test; the pass mark
        is bench/timing_marks.py's): from when ``publish`` has returned (in process the
        middleware has then delivered it; the publisher's own conversion and serialization,
        50 MB of it in one case, are not the node's time) to the log line's own stamp (the
        node's clock, the system clock, when it logged), so this client's delay in reading
        /rosout does not count either."""
        start = len(self.r.logs)
        send()
        t0 = time.time()
        _, line, stamp = self.r.wait_for_log_entry(*words, start=start)
        self.refusal_delays.append(stamp - t0)
        assert self.running(), "the run ended before the input was refused: make it longer"
        return line

    def survived(self) -> None:
        """The run ends solved on its target, on the same robot, and RSS stayed bounded."""
        r = self.r
        assert r.spin_until(lambda: not self.running()), "the run did not end"
        d = r.diags[self.stamp]
        assert d["outcome"] == "solved", d
        # the outcome is seen in process at once; its last command comes over the topic
        assert r.spin_until(lambda: reaches(self.chain, r.setpoints[-1].position, self.T))
        assert r.node.ik.setup.label == self.label
        assert_reaches(self.chain, r.setpoints[-1].position, self.T, ETOL, OTOL)
        gc.collect()
        grew = rss_kib() - self.rss0
        assert grew <= RSS_BOUND, f"RSS grew by {grew / 1024:.0f} MB"


def reaches(chain, q, T) -> bool:
    try:
        assert_reaches(chain, q, T, ETOL, OTOL)
    except AssertionError:
        return False
    return True


def pose(x, y, z, q=(1.0, 0.0, 0.0, 0.0)):
    return pose_msg(x, y, z, q)


# ---------------------------------------------------------------------- robot_description
def urdf(joints=None, links=("a", "b", "c"), head=""):
    """A 2-joint arm (or the given joints) as URDF text."""
    lim = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    if joints is None:
        joints = [("j1", "a", "b", '<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>' + lim),
                  ("j2", "b", "c", '<origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>' + lim)]
    return (f'{head}<robot name="r">' + "".join(f'<link name="{n}"/>' for n in links)
            + "".join(f'<joint name="{n}" type="revolute"><parent link="{p}"/>'
                      f'<child link="{c}"/>{body}</joint>' for n, p, c, body in joints)
            + "</robot>")


def billion_laughs():
    decl = '<!ENTITY a "aaaaaaaaaa">' + "".join(
        f'<!ENTITY {chr(98 + i)} "{("&" + chr(97 + i) + ";") * 10}">' for i in range(9))
    return urdf(head=f'<?xml version="1.0"?><!DOCTYPE robot [{decl}]>').replace(
        '<robot name="r">', '<robot name="&j;">')


def ten_thousand_links():
    n = 10_000
    lim = '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
    return urdf([(f"j{i}", f"l{i}", f"l{i + 1}", lim) for i in range(n - 1)],
                [f"l{i}" for i in range(n)])


def with_limits(lower, upper, origin='<origin xyz="0 0 0.1"/>'):
    body = (f'{origin}<axis xyz="0 0 1"/><limit lower="{lower}" upper="{upper}" effort="1" '
            'velocity="1"/>')
    lim = '<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
    return urdf([("j1", "a", "b", body), ("j2", "b", "c", lim)])


def external_entity(path) -> str:
    """A URDF whose external entity names the local file ``path``, used in a link's comment
    and in the robot's name."""
    xml = urdf(head=f'<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY s SYSTEM '
                    f'"file://{path}">]>').replace('<link name="a"/>',
                                                   '<link name="a"><!-- &s; --></link>')
    return xml.replace('name="r"', 'name="&s;"')


# 50 MB as 50,000,000 characters. The middleware (Fast DDS) keeps one buffer of the largest
# message it has carried, once per process (measured: the first 50 MB message adds its size to
# the RSS, and later ones add nothing), so a message of this size uses most of RSS_BOUND by
# itself; test_repeated_huge_description_does_not_grow_rss checks that nothing accumulates.
FIFTY_MB = 50_000_000
# the topic's ur5 is cut from its root to where its tree branches (default_tip)
KEPT = "robot_description message ignored, keeping robot ur5 (base_link -> wrist_3_link): "
ENTITIES = "entity declarations are not accepted"
DESCRIPTIONS = {
    "billion-laughs": (billion_laughs, ENTITIES),
    "50MB-string": (lambda: urdf().replace("<robot name=\"r\">", "<robot name=\"r\"><!--"
                                           + "x" * FIFTY_MB + "-->"),
                    f"at most {MAX_URDF_CHARS} are accepted"),
    "10000-links": (ten_thousand_links, f"URDF has 10000 links; at most {MAX_LINKS}"),
    "cycle": (lambda: urdf([("j1", "a", "b", ""), ("j2", "b", "c", ""), ("j3", "c", "a", "")]),
              "exactly one root link, found []"),
    "nan-origin": (lambda: with_limits(-1, 1, '<origin xyz="nan 0 0.1"/>'),
                   "joint 'j1' has a NaN or inf in its <origin>"),
    "inf-origin": (lambda: with_limits(-1, 1, '<origin rpy="0 inf 0"/>'),
                   "joint 'j1' has a NaN or inf in its <origin>"),
    "nan-limit": (lambda: with_limits("nan", 1), "limits must be finite, got lower nan"),
    "inf-limits": (lambda: with_limits("-inf", "inf"), "limits must be finite, got lower -inf"),
    "lower-above-upper": (lambda: with_limits(1, -1),
                          "joint 'j1': lower limit 1.0 is above upper limit -1.0"),
    "duplicate-joint-names": (lambda: urdf().replace('name="j2"', 'name="j1"'),
                              "duplicate joint names ['j1']"),
}
NO_LINKS = ("<robot name='x'/>", "URDF has no links")  # a small refused description

# ---------------------------------------------------------------------- target_pose
MEGABYTE_FRAME = "f" * 2 ** 20
MEGABYTE_FRAME_WORDS = ("invalid target: unknown frame", "(1048576 characters)")
MEGABYTE_FRAME_TARGET = make_transform(TOOL_DOWN, [0.4, 0.1, 0.3])
HUGE_QUATERNION = (0.0, 0.0, 1e308, 1.0)
HUGE_QUATERNION_WORDS = ("invalid target: the orientation quaternion has norm inf",)

# ---------------------------------------------------------------------- joint_states
JOINT_STATES_PARAMS = dict(use_joint_states=True, joint_states_timeout=0.0)
MANY_NAMES = [f"extra_{i}" for i in range(100_000)]
MANY_NAMES_WORDS = ("joint_states message ignored: missing joints", "... (100000 in all)")


# ---------------------------------------------------------------------- the table
def _description(text, *words):
    def build(run, tmp_dir):
        msg = String(data=text() if callable(text) else text)
        return (lambda: run.r.description_pub.publish(msg)), (KEPT,) + words
    return build


def _external_entity(run, tmp_dir):
    path = os.path.join(tmp_dir, "secret")
    with open(path, "w", encoding="ascii") as f:
        f.write("SECRET")
    return _description(external_entity(path), ENTITIES)(run, tmp_dir)


def _megabyte_frame(run, tmp_dir):
    return (lambda: run.r.send(MEGABYTE_FRAME_TARGET, frame_id=MEGABYTE_FRAME)), \
        MEGABYTE_FRAME_WORDS


def _huge_quaternion(run, tmp_dir):
    return (lambda: run.r.send(msg=pose(0.4, 0.1, 0.3, HUGE_QUATERNION))), HUGE_QUATERNION_WORDS


def _many_names(run, tmp_dir):
    msg = JointState(name=MANY_NAMES, position=[0.0] * len(MANY_NAMES))
    return (lambda: run.r.joint_pub.publish(msg)), MANY_NAMES_WORDS


REFUSALS = {
    **{f"robot_description {name}": ({}, _description(make, reason))
       for name, (make, reason) in DESCRIPTIONS.items()},
    "robot_description no-links": ({}, _description(*NO_LINKS)),
    "robot_description external-entity": ({}, _external_entity),
    "target_pose 1MB-frame_id": ({}, _megabyte_frame),
    "target_pose 1e308-quaternion": ({}, _huge_quaternion),
    "joint_states 100000-names": (JOINT_STATES_PARAMS, _many_names),
}
