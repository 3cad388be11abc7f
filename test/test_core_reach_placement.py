"""Base placement on toy cases whose best placement is known in closed form."""

import numpy as np
import pytest

from blind_search_ik.core.reach import ReachStudy, Targets, study_config
from blind_search_ik.core.reach.placement import optimise_base

from reach_helpers import planar_2r, ring_poses


def test_the_base_goes_to_the_centre_of_a_ring_of_targets():
    """8 targets on a circle of radius 0.45 about (0.35, 0.4): the 2R arm (reach 0.5)
    reaches all of them only from within 0.05 of the centre. The first grid (cells of
    0.5 m) misses it, the first refinement finds it: (0.35, 0.4), fitness 1."""
    study = ReachStudy(planar_2r(), study_config(position_only=True), weights={})
    targets = Targets(ring_poses((0.45,), 8, centre=(0.35, 0.4)))
    best = optimise_base(study, targets, [[-0.9, 1.1], [-0.6, 1.4], [0.0, 0.0]],
                         counts=(5, 5, 1), refine=2, workers=1)
    np.testing.assert_allclose(best.xyyaw, [0.35, 0.4, 0.0], atol=1e-12)
    assert best.fitness == 1.0 and best.reached == 1.0 and best.result.reached.all()
    level0 = best.history[:25]
    assert level0[:, 3].max() < 1.0  # the first grid alone does not find it
    np.testing.assert_allclose(best.result.T_world_base[:2, 3], [0.35, 0.4], atol=1e-12)
    # the study at the best placement has the targets in the moved base frame
    np.testing.assert_allclose(best.result.points[:, :2] + [0.35, 0.4], targets.points[:, :2],
                               atol=1e-12)


def test_the_base_turns_so_that_joint_1_sits_at_mid_limits():
    """Joint 1 in [-0.3, 0.3], joint 2 in [0.3, 2.0] (mid 1.15): a target at 90 degrees and
    the radius where q2 = 1.15 has the best joint margin (fitness 1 - |q1| / 0.3) at
    yaw = pi/2 - atan2(L2 sin 1.15, L1 + L2 cos 1.15); found within 1e-3 rad."""
    arm = planar_2r(0.3, 2.0, lower1=-0.3, upper1=0.3)
    r = np.sqrt(0.3 ** 2 + 0.2 ** 2 + 2 * 0.3 * 0.2 * np.cos(1.15))
    T = np.eye(4)[None].copy()
    T[0, :3, 3] = [0.0, r, 0.0]
    study = ReachStudy(arm, study_config(position_only=True), weights={"joint_margin": 1.0})
    best = optimise_base(study, Targets(T), [[0, 0], [0, 0], [-np.pi, np.pi]],
                         counts=(1, 1, 25), refine=2, workers=1)
    yaw = np.pi / 2 - np.arctan2(0.2 * np.sin(1.15), 0.3 + 0.2 * np.cos(1.15))
    assert abs(best.xyyaw[2] - yaw) < 1e-3 and best.xyyaw[:2].tolist() == [0.0, 0.0]
    assert best.fitness > 0.99 and best.reached == 1.0


def test_bad_bounds_are_refused():
    study = ReachStudy(planar_2r())
    t = Targets(ring_poses((0.3,), 2))
    with pytest.raises(ValueError, match=r"bounds: expected finite rows \[lo, hi\]"):
        optimise_base(study, t, [[1, 0], [0, 0], [0, 0]])
    with pytest.raises(ValueError, match="counts: expected three integers >= 1"):
        optimise_base(study, t, [[0, 1], [0, 0], [0, 0]], counts=(0, 1, 1))
