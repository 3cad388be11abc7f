"""Shared set-up of the node's collision tests: the 4-joint fixture arm over a table, an
independent exact check (coal, through a CollisionChecker built here from the same URDF and
scene, not the node's), messages, and the fixtures (import them into a test module)."""

import numpy as np
import pytest
from geometry_msgs.msg import Point, PointStamped
from visualization_msgs.msg import Marker

from blind_search_ik.core.collision.checker import CollisionChecker
from blind_search_ik.core.collision.geometry import load_geometry
from blind_search_ik.core.collision.scene import load_obstacles
from blind_search_ik.core.goals import Goal, build_term
from blind_search_ik.core.search.solver import BlindSearchSolver
from collision_helpers import ARM4
from core_helpers import require_interfaces, untimed

MARGIN = 0.02
TABLE_YAML = "table: {type: box, size: [0.5, 1.2, 0.04], xyz: [0.55, 0.0, 0.30]}"
POINT = np.array([0.55, 0.0, 0.40])  # 8 cm above the table top
IN_TABLE = np.array([0.55, 0.0, 0.30])  # the table's middle: no clear answer reaches it
SEED = [-0.67, 1.56, -1.36, 0.49]
SCENE = dict(urdf_path=ARM4, base_link="base_link", tip_link="tool", initial_positions=SEED,
             collision_margin=MARGIN, collision_obstacles=TABLE_YAML, max_iterations=1500)


def arm_chain():
    return load_geometry(ARM4).model.chain("base_link", "tool")


@pytest.fixture(autouse=True)
def _interfaces(ros):
    require_interfaces()
    chain = arm_chain()
    ros.chains.setdefault(tuple(chain.joint_names), chain)  # the harness checks its commands


@pytest.fixture(scope="module")
def coal_check():
    """``check(q, extra=None, table=True) -> Verdict``: the exact check of the table scene
    (``extra``: more obstacles, YAML)."""
    geometry = load_geometry(ARM4)
    chain = geometry.model.chain("base_link", "tool")

    def check(q, extra=None, table=True):
        scene = (load_obstacles(TABLE_YAML) if table else []) + (
            load_obstacles(extra) if extra else [])
        return CollisionChecker(geometry, chain, MARGIN, scene).verify(np.asarray(q, float))
    return check


@pytest.fixture(scope="module", autouse=True)
def _clearance_kernels_compiled():
    """One clearance goal solve in this process first (the node's solves run in process):
    a first compilation inside a request would outlast the harness's wait."""
    geometry = load_geometry(ARM4)
    chain = geometry.model.chain("base_link", "tool")
    checker = CollisionChecker(geometry, chain, MARGIN, load_obstacles(TABLE_YAML))
    solver = BlindSearchSolver(chain, untimed(max_iterations=20))
    solver.solve(Goal([build_term("position", point=POINT),
                       build_term("clearance", checker=checker)]), chain.mid)


def point_msg(p) -> PointStamped:
    msg = PointStamped()
    msg.point = Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))
    return msg


def tip_of(q) -> np.ndarray:
    return arm_chain().fk(np.asarray(q, float))[:3, 3]


def marker(action, ns="live", id_=0, xyz=(0.0, 0.0, 0.0), radius=0.0, size=None) -> Marker:
    """A SPHERE marker of ``radius`` [m], or with ``size`` (3 edges [m]) a CUBE, in base_link."""
    m = Marker(ns=ns, id=id_, type=Marker.SPHERE if size is None else Marker.CUBE,
               action=action)
    m.header.frame_id = "base_link"
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in xyz)
    m.pose.orientation.w = 1.0
    if size is None:
        m.scale.x = m.scale.y = m.scale.z = 2.0 * radius
    else:
        m.scale.x, m.scale.y, m.scale.z = (float(v) for v in size)
    return m


def position_term(p):
    from blind_search_ik_interfaces.msg import GoalTerm

    return GoalTerm(kind="position", point=Point(x=float(p[0]), y=float(p[1]), z=float(p[2])))
