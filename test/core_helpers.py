"""Shared helpers for the core (ROS-free) tests."""

import os
import subprocess
import sys

import numpy as np
import pytest

import blind_search_ik
from blind_search_ik import SearchConfig, chain_from_dh, load_robot
from blind_search_ik.core.config import UNTIMED  # noqa: F401 (the tests import it from here)

# The bundled ur5's joints, its home pose (elbow up, tool down: away from the stretched-out
# singular mid-limits) and the node's default tolerances, for every test that names them.
UR5_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
              "wrist_2_joint", "wrist_3_joint")
UR5_HOME = (0.0, -1.57, 1.57, -1.57, -1.57, 0.0)
ETOL, OTOL = SearchConfig().etol, SearchConfig().orientation_tolerance  # [m], [rad]
from blind_search_ik.core.kinematics import make_transform

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
# The package these tests exercise is the one that IMPORTED, wherever it came from (the source
# tree, a pip install, a colcon install/): tests that look at the package's files, or start
# a subprocess that must run the same code, go through these, never through this file's
# location (test_layout.py checks that no test builds a path to the package itself).
PACKAGE_DIR = os.path.dirname(os.path.abspath(blind_search_ik.__file__))
IMPORT_ROOT = os.path.dirname(PACKAGE_DIR)  # the sys.path entry the package came from


def package_env(**extra) -> dict:
    """os.environ for a subprocess that must import the same blind_search_ik as this one:
    PYTHONPATH starts with IMPORT_ROOT (run it with ``cwd=IMPORT_ROOT`` too, so that
    ``python -c``/``-m`` do not put another tree first)."""
    path = [IMPORT_ROOT] + [p for p in [os.environ.get("PYTHONPATH")] if p]
    return dict(os.environ, PYTHONPATH=os.pathsep.join(path), **extra)
MIMIC_ARM = os.path.join(HERE, "urdf", "mimic_arm.urdf")
POS_TOL, ORI_TOL = 2e-5, 1e-4


def untimed(**fields) -> SearchConfig:
    """SearchConfig(**fields) with the UNTIMED time budget."""
    return SearchConfig(**dict({"timeout": UNTIMED}, **fields))


def robot(name):
    """The chain of a bundled robot."""
    return load_robot(name)[0]


def sample_q(chain, rng, size=None, margin=0.0):
    """Random joint values within the limits (unbounded joints in [-pi, pi])."""
    lo, hi = chain.finite_box()
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * (1.0 - margin)
    shape = (chain.n,) if size is None else (size, chain.n)
    return rng.uniform(mid - half, mid + half, shape)


def assert_within_limits(chain, q):
    """Every joint value is finite and inside its limits."""
    q = np.asarray(q)
    assert np.all(np.isfinite(q)), q
    assert np.all(q >= chain.lower) and np.all(q <= chain.upper), (q, chain.lower, chain.upper)


def snake(n, link=0.08):
    """An ``n``-joint snake from D-H rows with alternating twists."""
    rows = [{"a": link, "alpha": (np.pi / 2 if i % 2 else -np.pi / 2), "d": 0.0, "theta": 0.0,
             "type": "rotary", "lower": -1.5, "upper": 1.5} for i in range(n)]
    return chain_from_dh(rows)


def two_link_arm(l1: float = 0.4, l2: float = 0.3):
    """A planar 2R chain (D-H, links ``l1``, ``l2`` [m]) for closed-form checks."""
    rows = [{"name": f"j{i}", "type": "rotary", "a": a, "alpha": 0.0, "d": 0.0, "theta": 0.0,
             "lower": -3.0, "upper": 3.0, "velocity": 1.0} for i, a in enumerate((l1, l2))]
    return chain_from_dh(rows)


def two_link_manipulability(l1: float, l2: float, q, length: float) -> float:
    """Yoshikawa's measure sqrt(det(J^T J)) of :func:`two_link_arm` at ``q`` (2,), from its
    analytic Jacobian (linear rows divided by ``length`` [m], the chain's length scale)."""
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    J = np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12],
                  [0, 0], [0, 0], [0, 0], [1, 1]], dtype=float)
    J[:3] /= length
    return float(np.sqrt(np.linalg.det(J.T @ J)))


def smooth_path(chain, rng, poses, max_move=1e-3, max_rot=np.radians(0.5)):
    """Joint-space random walk whose tip moves at most ``max_move`` [m] and ``max_rot`` [rad]
    per pose; returns ``(q_start, [T_base_tip, ...])``."""
    from blind_search_ik.core.pose_error import orientation_error

    q = sample_q(chain, rng, margin=0.2)
    q0, T_prev, out = q.copy(), chain.fk(q), []
    d = rng.normal(size=chain.n)
    for i in range(poses):
        if i % 50 == 0:
            d = rng.normal(size=chain.n)
            d *= 2e-3 / np.linalg.norm(d)
        for _ in range(30):
            q_next = chain.clamp(q + d)
            T = chain.fk(q_next)
            if np.linalg.norm(T[:3, 3] - T_prev[:3, 3]) <= max_move and \
                    orientation_error(T[None], T_prev)[0] <= max_rot:
                break
            d *= 0.5
        q, T_prev = q_next, T
        out.append(T)
    return q0, out


def translate(T, dxyz):
    """``T`` moved by ``dxyz`` [m] in the base frame."""
    return make_transform(T[:3, :3], T[:3, 3] + np.asarray(dxyz))


def skip_or_fail(requirement: str, message: str) -> None:
    """Something a test needs is missing: fail inside the venv that ``scripts/setup.sh``
    made (it installs everything, so its absence is a bug), skip anywhere else.

    Args:
        requirement: what set-up guarantees, e.g. ``"colcon must be there"``.
        message: what is missing and how to get it.
    """
    if os.path.realpath(sys.prefix) == os.path.realpath(os.path.join(REPO, ".venv")):
        pytest.fail(f"scripts/setup.sh made this venv, so {requirement}: {message}")
    pytest.skip(message)


def require_interfaces() -> None:
    """Skip (or, in the set-up venv, fail) unless blind_search_ik_interfaces imports."""
    try:
        import blind_search_ik_interfaces.msg  # noqa: F401
        import blind_search_ik_interfaces.srv  # noqa: F401
    except ImportError:
        skip_or_fail("blind_search_ik_interfaces must import",
                     "blind_search_ik_interfaces is not installed")


def ur5_controller(**values):
    """An IkController on the bundled ur5 with ``NodeSettings(**values)``, recording its
    commands and its outcomes ``(ok, reason)``; returns ``(controller, out)``."""
    from blind_search_ik.app.controller import IkController
    from blind_search_ik.app.robot_setup import load_robot_setup
    from blind_search_ik.app.settings import NodeSettings

    out = {"commands": [], "outcomes": []}
    values.setdefault("max_joint_displacement", 0.0)  # the tests move far from their starts
    ctl = IkController(load_robot_setup(robot="ur5"), NodeSettings(**values), SearchConfig(),
                       out["commands"].append,
                       lambda ok, rejected, reason, vals: out["outcomes"].append((ok, reason)),
                       lambda level, text: None)
    return ctl, out


def run_side_by_side(commands, env, timeout: float = 120.0) -> list:
    """Run every command of ``commands`` at once (processes of their own: their start-up
    and ROS discovery overlap), from IMPORT_ROOT with ``env``; return them done, as
    CompletedProcess with text stdout and stderr, in the order of ``commands``. Give it
    commands whose order does not matter."""
    procs = [subprocess.Popen(cmd, env=env, cwd=IMPORT_ROOT, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for cmd in commands]
    done = []
    for proc in procs:
        out, err = proc.communicate(timeout=timeout)
        done.append(subprocess.CompletedProcess(proc.args, proc.returncode, out, err))
    return done

