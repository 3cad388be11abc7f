"""The README's Python API example runs as written (so it cannot rot): the first ```python
block of the section "Python API and command line", executed in a fresh namespace."""

import os
import re

import numpy as np

README = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "README.md")


def api_example() -> str:
    """The first python block after the heading "## Python API and command line"."""
    with open(README, encoding="utf-8") as f:
        text = f.read()
    section = text.split("\n## Python API and command line\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert blocks, "no python block in the README's Python API section"
    return blocks[0]


def test_readme_python_api_example_runs():
    """The block runs on its own: the pose solve reaches the target within the default
    tolerances, and every goal's answer meets it, checked by FK here (not by the terms)."""
    ns = {"__name__": "readme_example"}
    exec(compile(api_example(), "README.md (Python API)", "exec"), ns)  # noqa: S102
    result, chain, answers = ns["result"], ns["chain"], ns["answers"]
    assert result.success, result.reason
    T = ns["T_base_target"]
    assert np.linalg.norm(chain.fk(result.q)[:3, 3] - T[:3, 3]) <= 2e-5
    assert [name for name, a in answers.items() if not a.success] == []
    tip = {name: chain.fk(a.q) for name, a in answers.items()}
    for name in ("position", "free_axis", "axis_bounds", "look_at", "soft"):
        assert np.linalg.norm(tip[name][:3, 3] - T[:3, 3]) <= 2e-5, name
    for name in ("free_axis", "soft"):  # the tool's z axis down, as the target's
        assert tip[name][:3, 2] @ T[:3, 2] >= np.cos(1e-4), name
    z = tip["axis_bounds"][:3, :3].T @ T[:3, :3]  # free about z only: z axes aligned
    assert z[2, 2] >= np.cos(1e-4)
    view = np.array([0.6, 0.1, 0.0]) - tip["look_at"][:3, 3]
    assert tip["look_at"][:3, 2] @ view / np.linalg.norm(view) >= np.cos(1e-4)
    assert abs(tip["plane"][2, 3] - 0.3) <= 2e-5
    assert np.linalg.norm(tip["line"][[0, 2], 3] - [0.4, 0.3]) <= 2e-5


def python_api_doc() -> str:
    """The python block of docs/python_api.md."""
    path = os.path.join(os.path.dirname(README), "docs", "python_api.md")
    with open(path, encoding="utf-8") as f:
        return re.findall(r"```python\n(.*?)```", f.read(), re.S)[0]


def test_python_api_doc_example_runs():
    """docs/python_api.md's block: its solve, batch, path and D-H chain all succeed, and the
    single solve's joints reach the target within the default tolerances."""
    ns = {"__name__": "python_api_doc"}
    exec(compile(python_api_doc(), "docs/python_api.md", "exec"), ns)  # noqa: S102
    result, chain = ns["result"], ns["chain"]
    assert result.success, result.reason
    T = ns["T_base_target"]
    assert np.linalg.norm(chain.fk(result.q)[:3, 3] - T[:3, 3]) <= 2e-5
    assert bool(np.all(ns["batch"].success)) and ns["batch"].q.shape == (5, chain.n)
    assert ns["step"].success and ns["reached"].success
    assert ns["scara"].joint_names == ("joint1", "elbow", "joint3")


def test_readme_table_top_scene_is_a_parameter_file_the_checker_takes():
    """The README's YAML block: a parameter file whose collision parameters build a checker
    with the table (on the collision fixture arm)."""
    import yaml

    from blind_search_ik.app.collision_setup import collision_checker
    from blind_search_ik.app.robot_setup import load_robot_setup

    with open(README, encoding="utf-8") as f:
        (block,) = re.findall(r"```yaml\n(.*?)```", f.read(), re.S)
    values = yaml.safe_load(block)["/**"]["ros__parameters"]
    assert sorted(values) == ["collision_margin", "collision_obstacles"]
    arm = os.path.join(os.path.dirname(__file__), "urdf", "collision", "arm4_collision.urdf")
    setup = load_robot_setup(urdf_path=arm, base_link="base_link", tip_link="tool")
    checker, _ = collision_checker(setup, dict(values, urdf_path=arm))
    assert checker.margin == 0.02 and [o.name for o in checker.static] == ["table"]
    assert checker.static[0].shape.kind == "box"
    np.testing.assert_allclose(checker.static[0].shape.size, [1.0, 0.8, 0.04])
