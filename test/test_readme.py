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
    """The block runs on its own; its solve, batch, path and D-H chain all succeed, and the
    single solve's joints reach the target within the default tolerances."""
    ns = {"__name__": "readme_example"}
    exec(compile(api_example(), "README.md (Python API)", "exec"), ns)  # noqa: S102
    result, chain = ns["result"], ns["chain"]
    assert result.success, result.reason
    T = ns["T_base_target"]
    assert np.linalg.norm(chain.fk(result.q)[:3, 3] - T[:3, 3]) <= 2e-5
    assert bool(np.all(ns["batch"].success)) and ns["batch"].q.shape == (5, chain.n)
    assert ns["step"].success and ns["reached"].success
    assert ns["scara"].joint_names == ("joint1", "elbow", "joint3")
