"""Revolute joints with more than a whole turn of range end within pi of the seed,
wherever their limits allow (``far.turn_joints``, ``far.nearest_turn`` and its compiled
twin ``fast_solve.nearest_turn``).

The fixture is a 3-joint arm built here as inline URDF: j1 (z axis) in [-7, 4], j2 (y)
in [-2, 2], j3 (z) in [-2 pi, 2 pi]; and a copy with a mimic that follows j1 by a
multiplier 1.5 (a turn of j1 then moves the pose). FK references are yourdfpy's own.
Every solve is bounded by iterations (UNTIMED).
"""

import io

import numpy as np
import pytest
import yourdfpy

from blind_search_ik import BlindSearchSolver, load_chain
from blind_search_ik.core.search import far as far_module
from core_helpers import assert_within_limits, robot, untimed

TWO_PI = 2.0 * np.pi
LO1, HI1 = -7.0, 4.0


def arm(mimic=""):
    """The 3-joint arm; ``mimic``: a multiplier for a mimic of j1 on the tip (none if "")."""
    follower = "" if not mimic else f"""
  <joint name="m1" type="revolute"><parent link="l3"/><child link="m"/><axis xyz="1 0 0"/>
    <limit lower="-100" upper="100" effort="1" velocity="2"/>
    <mimic joint="j1" multiplier="{mimic}"/></joint>"""
    last = "m" if mimic else "l3"
    return f"""<robot name="wide">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="m"/>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="{LO1}" upper="{HI1}" effort="1" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="2"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.25 0 0"/><axis xyz="0 0 1"/>
    <limit lower="{-TWO_PI!r}" upper="{TWO_PI!r}" effort="1" velocity="2"/></joint>{follower}
  <joint name="tool" type="fixed"><parent link="{last}"/><child link="tip"/>
    <origin xyz="0.1 0.05 0"/></joint>
</robot>"""


def yourdfpy_T(urdf, q):
    """``T_base_tip`` by yourdfpy at ``q = (j1, j2, j3)``."""
    model = yourdfpy.URDF.load(io.BytesIO(urdf.encode()), build_scene_graph=True,
                               load_meshes=False)
    model.update_cfg(dict(zip(("j1", "j2", "j3"), q)))
    return model.get_transform("tip", "base")


def test_turn_joints_are_the_rotary_ones_with_more_than_a_turn_of_range():
    assert far_module.turn_joints(load_chain(arm(), "base", "tip")).tolist() == [True, False,
                                                                                 True]
    # a mimic multiplier of 1.5: a turn of j1 turns m1 by 1.5 turns, the pose changes
    assert far_module.turn_joints(load_chain(arm("1.5"), "base", "tip")).tolist() == [
        False, False, True]
    assert far_module.turn_joints(load_chain(arm("2"), "base", "tip")).tolist() == [
        True, False, True]
    # ur5: +-2 pi everywhere but the elbow (+-pi: exactly a turn, not more); the others none
    assert far_module.turn_joints(robot("ur5")).tolist() == [True, True, False, True, True,
                                                             True]
    for name in ("panda", "gantry", "snake12", "paper_leg"):
        assert not far_module.turn_joints(robot(name)).any(), name


def test_nearest_turn_closed_forms():
    nt = far_module.nearest_turn
    assert nt(-6.0, 3.5, LO1, HI1) == -6.0 + TWO_PI  # 6.566 (nearer) is above 4: 0.283
    assert nt(-6.0, -1.0, LO1, HI1) == -6.0 + TWO_PI
    assert nt(3.9, -6.5, LO1, HI1) == 3.9 - TWO_PI
    assert nt(0.5, 0.4, LO1, HI1) == 0.5
    assert nt(3.0, -3.0, -3.5, 3.5) == 3.0 - TWO_PI  # in the limits: -3.28
    assert nt(3.0, -3.0, -np.pi, np.pi) == 3.0  # -3.28 is below -pi
    assert nt(-3.0, 3.0, -3.1, 3.1) == -3.0  # 3.28 is above 3.1
    assert nt(5.0, 0.0, 4.0, 6.0) == 5.0  # a range under a turn: q itself


def test_nearest_turn_has_a_bit_identical_compiled_twin():
    """Random limits (some unbounded), seeds and joints in the limits, on them, or outside:
    the Python rule and the numba one agree bit for bit, and stay in the limits."""
    fast_solve = pytest.importorskip("blind_search_ik.core.search.fast_solve")
    rng = np.random.default_rng(0)
    for i in range(20000):
        if i % 5 == 0:
            lo, hi = -np.inf, np.inf
            q, seed = rng.uniform(-40.0, 40.0, 2)
        else:
            lo = rng.uniform(-20.0, 5.0)
            hi = lo + rng.uniform(0.0, 25.0)
            q, seed = rng.uniform(lo, hi, 2)
            q = (q, lo, hi, hi + 1.0)[i % 4]
        a = far_module.nearest_turn(q, seed, lo, hi)
        b = fast_solve.nearest_turn(q, seed, lo, hi)
        assert np.float64(a).tobytes() == np.float64(b).tobytes(), (q, seed, lo, hi)
        if lo <= q <= hi:
            assert lo <= a <= hi
            if lo == -np.inf or (lo + np.pi <= seed <= hi - np.pi):
                assert abs(a - seed) <= np.pi * (1 + 1e-12), (q, seed, lo, hi, a)


@pytest.mark.parametrize("kernel", ["numba", "numpy"])
@pytest.mark.parametrize("seed1, raw1, want1", [
    (-0.5, 3.5, 3.5 - TWO_PI),  # the nearest turn, within pi of the seed
    (3.5, -6.0, -6.0 + TWO_PI),  # the nearest (6.566) leaves the limits: the in-limit one
])
def test_an_answer_a_turn_away_from_the_seed_is_turned_back(kernel, seed1, raw1, want1):
    """The extra seed ``raw`` meets the target but is more than pi from the seed on j1 and
    j3: not the answer as it is (it would spin them), but the start of a search that ends
    at once there (0 iterations); the answer is it turned by whole turns to the seed."""
    urdf = arm()
    chain = load_chain(urdf, "base", "tip")
    solver = BlindSearchSolver(chain, untimed(kernel=kernel, max_iterations=500))
    seed = np.array([seed1, 0.3, -1.0])
    raw = np.array([raw1, 0.5, -1.0 - 4.5])
    T = yourdfpy_T(urdf, raw)
    r = solver.solve(T, seed, extra_seeds=raw[None])
    assert r.success and r.iterations == 0, r
    assert_within_limits(chain, r.q)
    np.testing.assert_array_equal(r.q, [want1, 0.5, -1.0 - 4.5 + TWO_PI])
    assert abs(r.q[2] - seed[2]) <= np.pi
    np.testing.assert_allclose(yourdfpy_T(urdf, r.q), T, rtol=0, atol=1e-12)


@pytest.mark.parametrize("kernel", ["numba", "numpy"])
def test_ur5_answers_are_the_raw_ones_turned_to_the_seed(kernel, monkeypatch):
    """ur5 (+-2 pi joints) from random seeds in [-pi, pi]: every answer is the one of a
    solver that turns only continuous joints (the raw answer: ur5 has none), with each turn
    joint turned by ``far.nearest_turn``, bit for bit; so within pi of the seed, in the
    limits, the same pose (yourdfpy FK); and some raw answers were more than pi away."""
    chain = robot("ur5")
    cfg = untimed(kernel=kernel, max_iterations=3000)
    solver = BlindSearchSolver(chain, cfg)
    with monkeypatch.context() as m:
        m.setattr("blind_search_ik.core.search.solver.turn_joints", far_module.continuous_joints)
        raw_solver = BlindSearchSolver(chain, cfg)
    assert not raw_solver._turns.any()
    from blind_search_ik.core.robots import robot_urdf
    model = yourdfpy.URDF.load(io.BytesIO(robot_urdf("ur5").encode()), build_scene_graph=True,
                               load_meshes=False)
    rng = np.random.default_rng(11)
    turns = far_module.turn_joints(chain)
    far_raw = 0
    for _ in range(12 if kernel == "numba" else 4):
        T = chain.fk(rng.uniform(chain.lower, chain.upper))
        seed = rng.uniform(-np.pi, np.pi, chain.n)
        r, r_raw = solver.solve(T, seed), raw_solver.solve(T, seed)
        assert (r.success, r.iterations) == (r_raw.success, r_raw.iterations)
        want = np.array([far_module.nearest_turn(r_raw.q[j], seed[j], chain.lower[j],
                                                 chain.upper[j]) if turns[j] else r_raw.q[j]
                         for j in range(chain.n)])
        np.testing.assert_array_equal(r.q, want)
        assert_within_limits(chain, r.q)
        assert np.all(np.abs(r.q - seed)[turns] <= np.pi)
        far_raw += np.any(np.abs(r_raw.q - seed)[turns] > np.pi)
        T_q, T_raw = [], []
        for q, out in ((r.q, T_q), (r_raw.q, T_raw)):
            model.update_cfg(dict(zip(chain.joint_names, q)))
            out.append(model.get_transform(chain.tip_link, chain.base_link))
        np.testing.assert_allclose(T_q[0], T_raw[0], rtol=0, atol=1e-12)
    assert far_raw >= 1
