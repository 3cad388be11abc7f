"""SearchConfig validation and the paper's error terms (eqs 12-16)."""

import dataclasses

import numpy as np
import pytest

from blind_search_ik import SearchConfig
from blind_search_ik.core.config import SPEC
from blind_search_ik.core.kinematics import make_transform, rpy_to_matrix
from blind_search_ik.core.pose_error import (axis_errors, orientation_error, position_error,
                                        total_error)


def test_defaults_meet_the_papers_tolerances():
    """Default tolerances are at most 0.02 mm and 1e-4 rad, and every field has a SPEC entry."""
    cfg = SearchConfig()
    assert cfg.etol <= 2e-5 and cfg.orientation_tolerance <= 1e-4
    assert {f.name for f in dataclasses.fields(cfg)} == set(SPEC)


@pytest.mark.parametrize("field,value", [
    ("etol", 0.0), ("etol", -1.0), ("etol", float("nan")), ("Kp", -1.0), ("Ka", float("inf")),
    ("cmax", 0), ("cmax", 2.5), ("step_reduction", 1.0), ("rotary_step", 0.0),
    ("block_size", 12), ("metric", "cubic"), ("step_mode", "fast"), ("position_only", "yes"),
    ("timeout", "1"), ("restarts", -1), ("max_step", 0.0)])
def test_invalid_values_name_the_field_and_its_range(field, value):
    """Each invalid value raises ValueError naming the field and what is allowed."""
    with pytest.raises(ValueError, match=f"SearchConfig.{field}"):
        SearchConfig(**{field: value})


def test_replace_validates_and_rejects_unknown_fields():
    """replace() returns a validated copy and lists the known fields for a typo."""
    assert SearchConfig().replace(etol=1e-4).etol == 1e-4
    with pytest.raises(ValueError, match="known:.*etol"):
        SearchConfig().replace(etoll=1e-4)
    with pytest.raises(ValueError, match="SearchConfig.cmax"):
        SearchConfig().replace(cmax=-3)


def test_config_is_frozen():
    """A SearchConfig cannot be changed in place."""
    with pytest.raises(dataclasses.FrozenInstanceError):
        SearchConfig().etol = 1.0


def test_axis_errors_are_one_minus_cosine():
    """e_ax = 1 - cos(alpha) and e_ay = 1 - cos(beta) for a rotation about z (eqs 12-13)."""
    T_target = np.eye(4)
    T_tip = make_transform(R=rpy_to_matrix([0, 0, 0.3]))[None]
    e_ax, e_ay = axis_errors(T_tip, T_target)
    assert e_ax[0] == pytest.approx(1 - np.cos(0.3)) and e_ay[0] == pytest.approx(1 - np.cos(0.3))
    T_tip = make_transform(R=rpy_to_matrix([0.4, 0, 0]))[None]  # about x: x axes aligned
    e_ax, e_ay = axis_errors(T_tip, T_target)
    assert e_ax[0] == pytest.approx(0.0) and e_ay[0] == pytest.approx(1 - np.cos(0.4))


def test_total_error_paper_form_is_eq_16():
    """metric='paper' gives Kp |e| + Ka (e_ax + e_ay) exactly."""
    T_target = make_transform(R=rpy_to_matrix([0.1, -0.2, 0.3]), xyz=[0.3, 0.1, 0.2])
    T_tip = make_transform(R=rpy_to_matrix([0.0, 0.1, 0.2]), xyz=[0.1, 0.0, 0.4])[None]
    e_ax, e_ay = axis_errors(T_tip, T_target)
    dist = np.linalg.norm([0.2, 0.1, -0.2])
    assert total_error(T_tip, T_target, 2.0, 3.0, "paper")[0] == pytest.approx(
        2.0 * dist + 3.0 * (e_ax[0] + e_ay[0]))
    assert total_error(T_tip, T_target, 2.0, 3.0, "squared", length=0.5)[0] == pytest.approx(
        2.0 * (dist / 0.5) ** 2 + 3.0 * (e_ax[0] + e_ay[0]))
    assert total_error(T_tip, T_target, 2.0, 3.0, "paper", position_only=True)[0] == \
        pytest.approx(2.0 * dist)


def test_position_and_orientation_errors():
    """Position error is the origin distance and orientation error the rotation angle."""
    T_target = make_transform(xyz=[1.0, 2.0, 3.0])
    T_tip = make_transform(R=rpy_to_matrix([0, 0.7, 0]), xyz=[1.0, 2.0, 3.5])[None]
    assert position_error(T_tip, T_target)[0] == pytest.approx(0.5)
    assert orientation_error(T_tip, T_target)[0] == pytest.approx(0.7)
    assert orientation_error(make_transform(R=rpy_to_matrix([np.pi, 0, 0]))[None],
                             np.eye(4))[0] == pytest.approx(np.pi)


def test_error_functions_check_shapes():
    """Error functions say which shape they expected."""
    with pytest.raises(ValueError, match=r"expected \(\.\.\., 4, 4\), got \(3, 3\)"):
        position_error(np.eye(3), np.eye(4))
    with pytest.raises(ValueError, match="metric must be one of"):
        total_error(np.eye(4)[None], np.eye(4), metric="l1")
