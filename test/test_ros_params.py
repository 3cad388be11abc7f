"""Node parameters: descriptors from SPEC, the YAML file, live tuning, rejection, MoveIt names."""

import os

import numpy as np
import pytest
import yaml
from rcl_interfaces.msg import ParameterType

from blind_search_ik.app.settings import DOUBLE_ARRAY, NODE_SPEC
from blind_search_ik.core.config import SPEC, SearchConfig
from blind_search_ik.ros.params import LIST_PARAMS
from blind_search_ik.core.kinematics import make_transform
from blind_search_ik.ros.node import BlindSearchIkNode
from setpoint_checks import assert_reaches

HERE = os.path.dirname(os.path.abspath(__file__))
YAML_PATH = os.path.join(HERE, "..", "config", "blind_search_ik.yaml")
LEG = ("theta1", "theta2", "theta3")
REGENERATE = ("config/blind_search_ik.yaml is out of date; regenerate it with: python -c \"from "
              "blind_search_ik.ros.params import default_yaml as y; print(y(), end='')\" > "
              "config/blind_search_ik.yaml")
MARKDOWN_PATH = os.path.join(HERE, "..", "docs", "parameters.md")
REGENERATE_MD = ("docs/parameters.md is out of date; regenerate it with: python -c \"from "
                 "blind_search_ik.ros.params import parameters_markdown as m; print(m(), end='')\" "
                 "> docs/parameters.md")
from blind_search_ik.core.robots import TOOL_DOWN  # noqa: E402


def test_yaml_file_is_the_generated_text():
    """config/blind_search_ik.yaml is exactly default_yaml()'s text."""
    from blind_search_ik.ros.params import default_yaml
    with open(YAML_PATH, encoding="utf-8") as f:
        assert f.read() == default_yaml(), REGENERATE


def test_parameters_markdown_is_current():
    """docs/parameters.md is exactly parameters_markdown()'s text (the same table as the YAML),
    and it names every parameter of the YAML file."""
    from blind_search_ik.ros.params import parameters_markdown
    with open(MARKDOWN_PATH, encoding="utf-8") as f:
        text = f.read()
    assert text == parameters_markdown(), REGENERATE_MD
    for name in _yaml_params():
        assert f"| `{name}` |" in text, name


def _yaml_params():
    with open(YAML_PATH, encoding="utf-8") as f:
        return yaml.safe_load(f)["/**"]["ros__parameters"]


def test_every_search_config_field_has_a_descriptor_from_spec(rig):
    """Each SearchConfig field is a parameter whose descriptor has the SPEC unit and range."""
    node = rig(untimed=False).node
    for name, (lo, hi, unit, _) in SPEC.items():
        d = node.describe_parameter(name)
        assert f"[{unit}]" in d.description, name
        default = getattr(SearchConfig(), name)
        assert node.get_parameter(name).value == default, name
        if isinstance(default, bool) or isinstance(default, str):
            continue
        rng = d.integer_range if isinstance(default, int) else d.floating_point_range
        assert len(rng) == 1, name
        assert (rng[0].from_value, rng[0].to_value) == pytest.approx((lo, hi)), name


def test_yaml_lists_every_parameter_at_its_default(rig, ros):
    """config/blind_search_ik.yaml (key /**) holds every declared parameter but the MoveIt alias
    names, each with the node's default value (the node runs with robot:=ur5; the file has
    robot: "")."""
    node = rig(untimed=False).node
    plain = ros.plain_node("plain", ros.namespace())  # rclpy's own parameters, to leave out
    builtin = set(plain.list_parameters([], 0).names)
    declared = {n for n in set(node.list_parameters([], 0).names) - builtin
                if not n.startswith("qos_overrides.")}  # rclpy's own, per topic
    params = _yaml_params()
    assert set(params) == declared - {"kinematics_solver_timeout", "position_only_ik"}, REGENERATE
    for name, value in params.items():
        if name in LIST_PARAMS:
            kind = "DOUBLE" if NODE_SPEC[name][0] == DOUBLE_ARRAY else "STRING"
            assert value == [] and node.describe_parameter(name).type == \
                getattr(ParameterType, f"PARAMETER_{kind}_ARRAY")
            continue
        if name == "robot":
            assert value == "" and node.get_parameter(name).value == "ur5"
            continue
        assert node.get_parameter(name).value == value, f"{name}: {REGENERATE}"


def test_params_file_is_loaded_with_ros_args(ros, tmp_path):
    """--ros-args --params-file applies the YAML values, and a MoveIt name sets its field too."""
    params = _yaml_params()
    params.update(etol=1e-3, mode="servo", kinematics_solver_timeout=0.5, position_only_ik=True)
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump({"blind_search_ik": {"ros__parameters": params}}))
    # The file's key is the plain node name, which matches /blind_search_ik (no namespace).
    node = BlindSearchIkNode(context=ros.context,
                             cli_args=["--ros-args", "--params-file", str(path)])
    try:
        get = lambda name: node.get_parameter(name).value  # noqa: E731
        assert (get("etol"), get("mode"), get("timeout"), get("position_only")) == \
            (1e-3, "servo", 0.5, True)
        assert get("kinematics_solver_timeout") == 0.5 and get("position_only_ik") is True
    finally:
        node.destroy_node()


def test_position_only_update_changes_behaviour(rig, ros):
    """Setting position_only_ik at runtime (also setting position_only) turns a failed target into
    a solved one."""
    r = rig(robot="paper_leg", restarts=3)
    chain = ros.chains[LEG]
    q = np.array([0.3, -0.4, -1.0])
    T_fk = chain.fk(q)
    T = make_transform(T_fk[:3, :3] @ np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]),
                       T_fk[:3, 3])  # reachable position, orientation turned 90 deg about x
    out = r.solve(T)
    assert out.flag is True and out.setpoints == []
    results = r.set_params(position_only_ik=True)
    assert all(res.successful for res in results), results
    assert r.node.get_parameter("position_only").value is True
    out = r.solve(T)
    assert out.flag is False
    assert_reaches(chain, out.setpoints[-1].position, T, 2e-5)


def test_timeout_and_its_moveit_name_stay_equal(rig):
    """Setting timeout sets kinematics_solver_timeout and the other way round."""
    r = rig()
    get = lambda name: r.node.get_parameter(name).value  # noqa: E731
    assert all(res.successful for res in r.set_params(kinematics_solver_timeout=0.75))
    assert get("timeout") == 0.75 and get("kinematics_solver_timeout") == 0.75
    assert all(res.successful for res in r.set_params(timeout=1.25))
    assert get("timeout") == 1.25 and get("kinematics_solver_timeout") == 1.25


def test_mode_update_switches_to_servo(rig, ros):
    """Switching mode to servo at runtime makes the next target stream several setpoints."""
    r = rig(initial_positions=[0.0, -1.57, 1.57, -1.57, -1.57, 0.0])
    chain = ros.chains[tuple(r.node.ik.setup.chain.joint_names)]
    T1 = make_transform(TOOL_DOWN, [0.45, 0.1, 0.35])
    assert r.solve(T1).flag is False
    assert all(res.successful for res in r.set_params(mode="servo"))
    n0 = len(r.setpoints)
    T2 = make_transform(TOOL_DOWN, [0.45, 0.1, 0.30])
    out = r.solve(T2)
    assert out.flag is False
    assert r.spin_until(lambda: np.allclose(chain.fk(np.array(r.setpoints[-1].position))[:3, 3],
                                            T2[:3, 3], atol=2e-5))
    assert len(r.setpoints) - n0 > 3


@pytest.mark.parametrize("name, value, words", [
    ("etol", -1.0, ["etol"]),
    ("etol", float("nan"), ["etol"]),
    ("metric", "bogus", ["metric", "squared"]),
    ("step_mode", "fast", ["step_mode"]),
    ("cmax", 0, ["cmax"]),
    ("timeout", 0.0, ["timeout"]),
    ("kinematics_solver_timeout", -2.0, ["timeout"]),
    ("mode", "fast", ["mode", "servo"]),
    ("control_rate", 0.0, ["control_rate"]),
    ("velocity_limit_scale", 1.5, ["velocity_limit_scale"]),
    ("robot", "r2d2", ["robot", "ur5"]),
    ("initial_positions", [0.0, 1.0], ["initial_positions"]),
    ("robot_description", "<robot name='x'><link", ["malformed"]),
])
def test_invalid_parameter_is_rejected_with_its_reason(rig, ros, name, value, words):
    """A bad value is refused with a reason naming the parameter; the old value stays and the node
    still solves."""
    r = rig()
    before = r.node.get_parameter(name).value if name != "initial_positions" else None
    results = r.set_params(**{name: value})
    assert len(results) == 1 and results[0].successful is False
    for word in words:
        assert word in results[0].reason, results[0].reason
    if before is not None:
        assert r.node.get_parameter(name).value == before
    T = make_transform(TOOL_DOWN, [0.45, 0.1, 0.35])
    assert r.solve(T).flag is False


def test_chain_end_of_an_explicit_robot_is_checked(rig):
    """With robot set, an unknown tip_link is refused with the URDF's reason; the chain is kept."""
    r = rig(robot="ur5")
    results = r.set_params(tip_link="no_such_link")
    assert results[0].successful is False and "no_such_link" in results[0].reason
    assert r.node.ik.setup.chain.tip_link == "tool0"
    assert r.set_params(tip_link="wrist_3_link")[0].successful
    assert r.node.ik.setup.chain.tip_link == "wrist_3_link"


def test_etol_update_applies_before_the_next_solve(rig, ros):
    """After etol is loosened to 5 cm a target 2 cm away is already met (no move); tightened again,
    it is reached."""
    r = rig()
    chain = ros.chains[tuple(r.node.ik.setup.chain.joint_names)]
    T1 = make_transform(TOOL_DOWN, [0.45, 0.1, 0.35])
    q1 = np.array(r.solve(T1).setpoints[-1].position)
    T2 = make_transform(TOOL_DOWN, [0.45, 0.12, 0.35])
    assert all(res.successful for res in r.set_params(etol=0.05))
    out = r.solve(T2)
    assert out.flag is False and int(out.diag["iterations"]) == 0
    assert np.allclose(out.setpoints[-1].position, q1)
    assert 0.019 < float(out.diag["position_error"]) < 0.021
    assert all(res.successful for res in r.set_params(etol=2e-5))
    out = r.solve(T2)
    assert out.flag is False
    assert_reaches(chain, out.setpoints[-1].position, T2, 2e-5, 1e-4)
