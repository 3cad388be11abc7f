"""Property tests on random serial chains: FK against yourdfpy, solve invariants
(joints within limits, honest success flag), determinism, batched FK and Table 1."""

import io
import itertools

import numpy as np
import pytest
import yourdfpy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from blind_search_ik import BlindSearchSolver, Chain, SearchConfig, combination_table, load_chain
from blind_search_ik.core.search.grid import BlockGrid
from blind_search_ik.core.kinematics import make_transform, rotvec_to_matrix
from blind_search_ik.core.pose_error import orientation_error, total_error
from blind_search_ik.core.urdf import RobotModel
from core_helpers import assert_within_limits, sample_q
from urdf_strategies import serial_chains


def props(n):
    """Deterministic hypothesis settings with ``n`` examples and no deadline."""
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


seeds = st.integers(0, 2 ** 32 - 1)


def yourdfpy_model(xml):
    """yourdfpy's model of the URDF text, with a scene graph for FK."""
    return yourdfpy.URDF.load(io.BytesIO(xml.encode()), build_scene_graph=True,
                              load_meshes=False)


def yourdfpy_fk(model, base, tip):
    """yourdfpy's FK from ``base`` to ``tip`` at the model's current configuration.

    The product of yourdfpy's own joint matrices along the path. ``get_transform``
    is not used: its trimesh scene graph keeps an edge unchanged when the new
    matrix is within about 1e-8 of the old one, so a joint moved by 5e-9 rad
    from its start value was read as not moved (found by this test).
    """
    by_child = {j.child: j for j in model.robot.joints}
    T, link = np.eye(4), tip
    while link != base:
        joint = by_child[link]
        T = model._forward_kinematics_joint(joint)[0] @ T
        link = joint.parent
    return T


def q_in_limits(chain, rng, margin=0.0):
    """Random joints within the limits; with ``margin == 0`` some sit exactly on a limit."""
    q = sample_q(chain, rng, margin=margin)
    if margin == 0.0:
        for bound in (chain.lower, chain.upper):
            pick = (rng.uniform(size=chain.n) < 0.15) & np.isfinite(bound)
            q[pick] = bound[pick]
    return q


def check_result(chain, xml, cfg, T, r):
    """The hard invariants of a result: finite in-limit joints (mimic joints too),
    honest error fields and ``success`` iff FK(q) meets the tolerances."""
    assert_within_limits(chain, r.q)
    model = RobotModel.load(xml)
    values = chain.element_values(np.asarray(r.q)[None])[0]
    for name, v in zip(chain.element_names, values):
        lim = model.joints[name].limit
        if model.joints[name].mimic is not None and lim is not None and lim.lower is not None:
            assert lim.lower - 1e-9 <= v <= lim.upper + 1e-9, (name, v, lim)
    T_tip = chain.fk(r.q)
    p_err = float(np.linalg.norm(T_tip[:3, 3] - T[:3, 3]))
    o_err = float(orientation_error(T_tip[None], T)[0])
    assert r.position_error == pytest.approx(p_err, abs=1e-9)
    if not cfg.position_only:
        assert r.orientation_error == pytest.approx(o_err, abs=1e-7)

    def meets(scale):
        return p_err <= cfg.etol * scale and (cfg.position_only
                                              or o_err <= cfg.orientation_tolerance * scale)
    if r.success:  # a 1e-9 relative band around the tolerance is left undecided
        assert meets(1 + 1e-9), (r, p_err, o_err)
    else:
        assert not meets(1 - 1e-9), (r, p_err, o_err)


# ---------------------------------------------------------------------- FK vs yourdfpy
@props(150)
@given(serial_chains(), seeds)
def test_fk_equals_yourdfpy_on_random_chains(rc, seed):
    """Chain FK of a random URDF chain equals yourdfpy's FK to 1e-9 at random in-limit q."""
    chain = load_chain(rc.xml, rc.base, rc.tip)
    assert chain.joint_names == rc.independent
    model = yourdfpy_model(rc.xml)
    rng = np.random.default_rng(seed)
    for _ in range(3):
        q = q_in_limits(chain, rng)
        model.update_cfg(dict(zip(chain.joint_names, q)))  # actuated joints only
        np.testing.assert_allclose(chain.fk(q), yourdfpy_fk(model, rc.base, rc.tip),
                                   rtol=0, atol=1e-9)


@props(60)
@given(serial_chains(), seeds, st.integers(1, 6))
def test_fk_batch_equals_loop_of_fk_on_random_chains(rc, seed, batch):
    """``fk_batch`` of a stack of configurations equals ``fk`` of each one."""
    chain = load_chain(rc.xml, rc.base, rc.tip)
    qs = sample_q(chain, np.random.default_rng(seed), size=batch)
    np.testing.assert_allclose(chain.fk_batch(qs), np.array([chain.fk(q) for q in qs]),
                               rtol=0, atol=1e-12)


# ---------------------------------------------------------------------- solving
# Bounded by iterations, not by the clock, so that success does not depend on the
# machine's load; cmax is the default.
TRACK = SearchConfig(timeout=120.0, max_iterations=4000)


@props(60)
@given(serial_chains(6, 7, 12), seeds)
def test_tracking_targets_on_random_chains_are_solved(rc, seed):
    """A reachable pose seeded 0.01 rad/m from a true solution is solved, within limits."""
    chain = load_chain(rc.xml, rc.base, rc.tip)
    rng = np.random.default_rng(seed)
    q_true = sample_q(chain, rng, margin=0.2)
    T = chain.fk(q_true)
    r = BlindSearchSolver(chain, TRACK).solve(T, q_true + rng.normal(0, 0.01, chain.n))
    check_result(chain, rc.xml, TRACK, T, r)
    assert r.success, r


@props(60)
@given(serial_chains(1, 5, 10), seeds)
def test_position_only_tracking_targets_on_short_random_chains_are_solved(rc, seed):
    """With fewer than 6 joints a nearby reachable tip position is solved (position only)."""
    chain = load_chain(rc.xml, rc.base, rc.tip)
    cfg = TRACK.replace(position_only=True)
    rng = np.random.default_rng(seed)
    q_true = sample_q(chain, rng, margin=0.2)
    T = chain.fk(q_true)
    r = BlindSearchSolver(chain, cfg).solve(T, q_true + rng.normal(0, 0.01, chain.n))
    check_result(chain, rc.xml, cfg, T, r)
    assert r.success, r


@props(60)
@given(serial_chains(1, 7, 12), seeds, st.sampled_from(["mid", "perturbed", "outside"]))
def test_far_targets_keep_joints_in_limits_and_report_success_honestly(rc, seed, start):
    """Far reachable targets from mid-limits or a perturbed (even out-of-limit) seed give
    in-limit joints and an honest success flag; success itself is not required."""
    chain = load_chain(rc.xml, rc.base, rc.tip)
    cfg = SearchConfig(timeout=0.15, position_only=chain.n < 6)
    rng = np.random.default_rng(seed)
    q_true = sample_q(chain, rng, margin=0.1)
    T = chain.fk(q_true)
    noise = {"mid": 0.0, "perturbed": 0.5, "outside": 5.0}[start]
    q_seed = chain.mid if start == "mid" else q_true + rng.normal(0, noise, chain.n)
    r = BlindSearchSolver(chain, cfg).solve(T, q_seed)
    check_result(chain, rc.xml, cfg, T, r)
    assert r.seed_clamped == bool(np.any(chain.clamp(q_seed) != q_seed))


# ---------------------------------------------------------------------- determinism
def same(a, b):
    """Two results are the same answer: bit-identical q and the same counters."""
    assert np.array_equal(a.q, b.q), (a, b)
    assert (a.iterations, a.restarts, a.success, a.reason) == \
        (b.iterations, b.restarts, b.success, b.reason)


# A huge timeout so that only the iteration budget ends a solve (the clock is not
# deterministic); no increments (one piece per attempt), so each attempt spends at
# most cmax iterations and a failing first attempt always leaves budget to restart.
HARD = SearchConfig(timeout=120.0, max_iterations=100, cmax=15, restarts=4, max_step=100.0,
                    max_rotation_step=3.2)


@props(30)
@given(serial_chains(1, 7, 10), seeds, st.sampled_from([TRACK, HARD]))
def test_same_inputs_give_the_same_answer(rc, seed, cfg):
    """One solver twice, and a second solver on a re-parsed chain, give bit-identical answers."""
    chain = load_chain(rc.xml, rc.base, rc.tip)
    rng = np.random.default_rng(seed)
    T = chain.fk(sample_q(chain, rng))
    solver = BlindSearchSolver(chain, cfg)
    a, b = solver.solve(T, chain.mid), solver.solve(T, chain.mid)
    c = BlindSearchSolver(load_chain(rc.xml, rc.base, rc.tip), cfg).solve(T, chain.mid)
    same(a, b)
    same(a, c)


@props(25)
@given(serial_chains(1, 5, 10), seeds)
def test_restarted_solves_are_deterministic(rc, seed):
    """A full pose that a chain of < 6 joints cannot reach uses restarts, deterministically."""
    chain = load_chain(rc.xml, rc.base, rc.tip)
    rng = np.random.default_rng(seed)
    T = chain.fk(sample_q(chain, rng))
    T = make_transform(T[:3, :3] @ rotvec_to_matrix([0.0, 1.2, 0.0]), T[:3, 3])
    a = BlindSearchSolver(chain, HARD).solve(T, chain.mid)
    b = BlindSearchSolver(chain, HARD).solve(T, chain.mid)
    same(a, b)
    assert a.success or a.restarts > 0, a
    check_result(chain, rc.xml, HARD, T, a)


# ---------------------------------------------------------------------- grid
@props(80)
@given(serial_chains(1, 20, 20), seeds, st.data())
def test_block_grid_equals_brute_force_on_random_chains(rc, seed, data):
    """The split grid's best combination of a random block (up to 6 joints) of a random
    chain, mimic joints inside and outside the block, matches brute force over FK."""
    chain = load_chain(rc.xml, rc.base, rc.tip)
    a = data.draw(st.integers(0, chain.n - 1))
    b = data.draw(st.integers(a + 1, min(chain.n, a + 6)))
    rng = np.random.default_rng(seed)
    q, T = sample_q(chain, rng), chain.fk(sample_q(chain, rng))
    step = rng.uniform(0.01, 0.4, chain.n)
    q_best, e_best = BlockGrid(chain, range(a, b)).search_numpy(q, step, T, 2.0, 1.0, False, None)
    combos = np.zeros((3 ** (b - a), chain.n))
    combos[:, a:b] = np.vstack([np.zeros(b - a), combination_table(b - a)])
    E = total_error(chain.fk_batch(chain.clamp(q + combos * step)), T, 2.0, 1.0)
    assert e_best == pytest.approx(E.min(), abs=1e-9)
    assert total_error(chain.fk(q_best)[None], T, 2.0, 1.0)[0] == pytest.approx(E.min(), abs=1e-9)
    assert np.array_equal(q_best[:a], q[:a]) and np.array_equal(q_best[b:], q[b:])


# ---------------------------------------------------------------------- Table 1
@pytest.mark.parametrize("n", range(1, 9))
def test_combination_table_is_every_nonzero_step_pattern(n):
    """Table 1 for n joints is {-1, 0, 1}^n minus 'no change', closed under negation,
    balanced per column, and its rows with a last 0 are the table for n - 1."""
    table = combination_table(n)
    rows = {tuple(r) for r in table.tolist()}
    assert len(rows) == len(table) == 3 ** n - 1
    assert rows == set(itertools.product([-1.0, 0.0, 1.0], repeat=n)) - {(0.0,) * n}
    assert rows == {tuple(-x for x in r) for r in rows}
    for value, count in ((-1, 3 ** (n - 1)), (1, 3 ** (n - 1)), (0, 3 ** (n - 1) - 1)):
        np.testing.assert_array_equal((table == value).sum(0), count)
    if n > 1:
        sub = {r[:-1] for r in rows if r[-1] == 0}
        assert sub == {tuple(r) for r in combination_table(n - 1).tolist()}
