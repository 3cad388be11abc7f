"""package.xml as rosdep and catkin_pkg read it, and the LICENSE that matches it."""

import ast
import pathlib
import re
import sys
import xml.etree.ElementTree as ET

import pytest

import blind_search_ik

# package.xml and LICENSE are the repository's (what rosdep and colcon read), beside test/;
# the code whose imports they must cover is the IMPORTED package.
ROOT = pathlib.Path(__file__).resolve().parent.parent
PKG = pathlib.Path(blind_search_ik.__file__).resolve().parent
# Python modules the package imports, and the rosdep key that installs each.
PYTHON_KEYS = {"numpy": "python3-numpy", "yourdfpy": "python3-yourdfpy-pip",
               "lxml": "python3-lxml", "yaml": "python3-yaml", "numba": "python3-numba",
               "coal": "coal", "trimesh": "python3-trimesh-pip",
               "matplotlib": "python3-matplotlib"}
# Imported (lazily, by an optional feature) with no rosdep key at all: installed with pip
# (requirements.txt), and named in the feature's docs.
PIP_ONLY = {"distributed": "reach studies on a Dask cluster (--scheduler), docs/reach.md"}
# rosdep's own definitions of those keys (an excerpt of ros/rosdistro's rosdep/python.yaml).
ROSDEP_KEYS = pathlib.Path(__file__).resolve().parent / "rosdep_python_keys.yaml"
# Imported only by the test kit (testing/), which pytest itself loads: a test_depend.
TEST_KEYS = {"pytest": "python3-pytest"}
# The layers that import ROS packages (test_layout.py's ROS_LAYERS).
ROS_LAYERS = ("ros", "tools", "testing")
# catkin_pkg's test of a maintainer email (an address like a@b.c makes it reject package.xml)
EMAIL = re.compile(r"^[-a-zA-Z0-9_%+]+(\.[-a-zA-Z0-9_%+]+)*@[-a-zA-Z0-9%]+"
                   r"(\.[-a-zA-Z0-9%]+)*\.[a-zA-Z]{2,}$")


def test_package_xml_declares_what_the_code_and_tests_use():
    """package.xml: the yourdfpy rosdep key, the message packages the node imports, PyYAML for
    the tests, a maintainer with a valid email, and an Apache-2.0 LICENSE file with the full
    text."""
    root = ET.parse(ROOT / "package.xml").getroot()
    exec_deps = {e.text for e in root.iter("exec_depend")}
    test_deps = {e.text for e in root.iter("test_depend")}
    assert {"python3-yourdfpy-pip", "trajectory_msgs", "std_srvs", "diagnostic_msgs",
            "rclpy"} <= exec_deps
    assert {"python3-yaml", "python3-pytest", "python3-hypothesis"} <= test_deps
    maintainer = root.find("maintainer")
    assert maintainer.text.strip() and EMAIL.match(maintainer.get("email"))
    assert not maintainer.get("email").endswith("example.com")
    assert root.find("license").text == "Apache-2.0"
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert "Apache License" in text and "Version 2.0, January 2004" in text
    assert "END OF TERMS AND CONDITIONS" in text and len(text) > 10000


def _top_level_imports(folder: pathlib.Path) -> set:
    """Top-level names of every module the files under ``folder`` import (absolute imports,
    at any depth of a file), without the standard library and the package itself."""
    out = set()
    for path in folder.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                out.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and not node.level:
                out.add(node.module.split(".")[0])
    return out - set(sys.stdlib_module_names) - {"blind_search_ik"}


def _interface_package() -> str:
    """ros/service.py imports the interface package by name (importlib, so that the node
    runs without it): the INTERFACE_PACKAGE constant, read without importing rclpy."""
    tree = ast.parse((PKG / "ros" / "service.py").read_text(encoding="utf-8"))
    return next(node.value.value for node in ast.walk(tree) if isinstance(node, ast.Assign)
                and [getattr(t, "id", "") for t in node.targets] == ["INTERFACE_PACKAGE"])


def test_exec_depends_cover_every_import():
    """Every ROS package that ros/, tools/ and testing/ import (and the interface package ros/service
    loads by name) is an exec_depend of package.xml, and every third-party Python module the
    package imports has its rosdep key there, so that a rosdep install runs every feature."""
    root = ET.parse(ROOT / "package.xml").getroot()
    exec_deps = {e.text.strip() for e in root.iter("exec_depend")}
    test_deps = {e.text.strip() for e in root.iter("test_depend")}
    ros_side = set().union(*(_top_level_imports(PKG / layer) for layer in ROS_LAYERS))
    ros_packages = {m for m in ros_side if m not in PYTHON_KEYS and m not in TEST_KEYS}
    ros_packages.add(_interface_package())
    assert {"rclpy", "std_msgs", "blind_search_ik_interfaces"} <= ros_packages  # the walk works
    assert sorted(ros_packages - exec_deps) == []
    assert sorted({TEST_KEYS[m] for m in ros_side & set(TEST_KEYS)} - test_deps) == []
    python_modules = _top_level_imports(PKG) - ros_packages - set(TEST_KEYS) - set(PIP_ONLY)
    unknown = python_modules - set(PYTHON_KEYS)
    assert unknown == set(), f"add the rosdep key of {sorted(unknown)} to PYTHON_KEYS and package.xml"
    assert sorted({PYTHON_KEYS[m] for m in python_modules} - exec_deps) == []
    assert "numba" in python_modules  # the walk sees the optional import too


def _resolves_on_ubuntu_noble(rule) -> bool:
    """Whether one rosdep key's rules install something on Ubuntu 24.04 (noble): an apt
    package for every Ubuntu release or for noble, a pip package on Ubuntu, or a pip
    package for every platform."""
    if "ubuntu" in rule:
        ubuntu = rule["ubuntu"]
        if isinstance(ubuntu, dict) and "pip" in ubuntu:
            return bool(ubuntu["pip"].get("packages"))
        if isinstance(ubuntu, dict):
            ubuntu = ubuntu.get("noble", ubuntu.get("*"))
        return bool(ubuntu)
    return bool(rule.get("*", {}).get("pip", {}).get("packages"))


def test_every_python_key_is_one_rosdep_resolves_on_jazzy():
    """Each python3-* exec_depend and test_depend of package.xml is a key in rosdep's own list
    and installs something on Ubuntu 24.04, Jazzy's platform: `rosdep install
    --from-paths` then installs every dependency, numba and yourdfpy included."""
    yaml = pytest.importorskip("yaml")
    rules = yaml.safe_load(ROSDEP_KEYS.read_text(encoding="utf-8"))
    root = ET.parse(ROOT / "package.xml").getroot()
    keys = {e.text.strip() for tag in ("exec_depend", "test_depend") for e in root.iter(tag)
            if e.text.strip().startswith("python3-")}
    assert {"python3-numba", "python3-yourdfpy-pip", "python3-numpy"} <= keys
    assert sorted(keys - set(rules)) == [], "copy these keys' rules from rosdep/python.yaml"
    assert sorted(k for k in keys if not _resolves_on_ubuntu_noble(rules[k])) == []
    assert rules["python3-yourdfpy-pip"]["*"]["pip"]["packages"] == ["yourdfpy"]
