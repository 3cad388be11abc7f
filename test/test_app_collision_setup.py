"""The node's collision parameters onto a checker (no ROS): check_collisions, margin,
mesh_path, srdf, obstacles; an answer in collision refused."""

import numpy as np
import pytest

from blind_search_ik.app.collision_setup import answer_refusal, collision_checker
from blind_search_ik.app.robot_setup import load_robot_setup
from collision_helpers import ARM4

SCENE = "table: {type: box, size: [0.5, 1.2, 0.04], xyz: [0.55, 0, 0.3]}"
IN_TABLE = np.array([0.0, 2.0, -1.48, 1.73])


@pytest.fixture(scope="module")
def arm():
    return load_robot_setup(urdf_path=ARM4, base_link="base_link", tip_link="tool")


def test_auto_checks_a_model_with_geometry_and_refuses_an_answer_in_the_table(arm):
    checker, warnings = collision_checker(arm, {"collision_obstacles": SCENE,
                                                "collision_margin": 0.02, "urdf_path": ARM4})
    assert warnings == [] and checker.margin == 0.02
    assert [o.name for o in checker.static] == ["table"]
    assert answer_refusal(checker, IN_TABLE).startswith(
        "answer refused: collision: link3 and table at -0.")
    assert answer_refusal(checker, IN_TABLE).endswith("(collision_margin 0.0200 m); nothing moves")
    assert answer_refusal(checker, np.array([0.0, 0.3, 0.3, 0.3])) == ""


def test_off_and_models_without_geometry(arm):
    assert collision_checker(arm, {"check_collisions": "false"}) == (None, [])
    ur5 = load_robot_setup(robot="ur5")
    assert collision_checker(ur5, {}) == (None, [])
    with pytest.raises(ValueError, match="check_collisions is true, but no link of the chain "
                       "ur5 .* has collision geometry"):
        collision_checker(ur5, {"check_collisions": "true"})
    assert answer_refusal(None, IN_TABLE) == ""


@pytest.mark.parametrize("values, message", [
    ({"check_collisions": "maybe"}, "check_collisions: 'maybe'; expected one of auto, true, "
                                    "false"),
    ({"collision_margin": -0.1}, r"collision_margin must be in \[0.0, 1.0\] m, got -0.1"),
    ({"collision_obstacles": "t: {type: box, size: [1, 1]}"},
     "collision_obstacles: obstacle 't' field 'size'"),
    ({"srdf_path": "/nonexistent.srdf"}, "srdf_path: .*No such file"),
])
def test_bad_values_are_refused_naming_the_parameter(arm, values, message):
    with pytest.raises(ValueError, match=message):
        collision_checker(arm, values)


def test_the_semantic_description_wins_over_srdf_path(arm):
    srdf = ('<robot name="arm4_collision"><disable_collisions link1="link2" link2="post" '
            'reason="User"/></robot>')
    checker, _ = collision_checker(arm, {"srdf_path": "/nonexistent.srdf"}, srdf_text=srdf)
    assert checker.pairs.reasons() == {"adjacent": 9, "srdf": 1}
