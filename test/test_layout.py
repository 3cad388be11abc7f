"""The package's layers are real: core and app import no ROS, layers import only downward,
and no two modules import each other (directly or around a circle)."""

import ast
import pathlib
import subprocess
import sys

import blind_search_ik

# The IMPORTED package (the source tree, a pip install or a colcon install/), never a path
# taken relative to this file: under `colcon test` or from an installed tree that can be
# another copy, or nothing.
PKG = pathlib.Path(blind_search_ik.__file__).resolve().parent
TESTS = pathlib.Path(__file__).resolve().parent
ROS_MODULES = ("rclpy", "std_msgs", "sensor_msgs", "geometry_msgs", "diagnostic_msgs",
               "rcl_interfaces", "trajectory_msgs", "std_srvs", "builtin_interfaces",
               "blind_search_ik_interfaces", "visualization_msgs")
# Each layer may import itself and the layers after it in this list, never those before.
LAYERS = ("testing", "tools", "ros", "app", "core")
# The layers that may import rclpy and the message packages (testing: the users' test kit).
ROS_LAYERS = ("testing", "tools", "ros")


def _module_name(path: pathlib.Path) -> str:
    parts = path.relative_to(PKG.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: pathlib.Path) -> set:
    """Absolute names of every module ``path`` imports, at any depth of the file."""
    name, out = _module_name(path), set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")
            if node.level:
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            out.add(mod)
            out.update(f"{mod}.{a.name}" for a in node.names)
    return out


def _sources() -> list:
    """Every module of the imported package; a walk that finds (nearly) none is a broken
    walk, not a clean package."""
    found = sorted(PKG.rglob("*.py"))
    assert len(found) >= 30, f"only {len(found)} modules under {PKG}"
    return found


def _graph() -> dict:
    modules = {_module_name(p): p for p in _sources()}
    return {name: {m for m in _imports(path) if m in modules and m != name}
            for name, path in modules.items()}


def test_no_import_circles():
    """Depth-first search over the package's own imports finds no cycle (package
    ``__init__`` re-exports excluded: they only face outward)."""
    graph = {k: {m for m in v if not _is_package(m)} for k, v in _graph().items()}
    state, cycles = {}, []

    def visit(node, stack):
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, stack + [nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    assert cycles == []
    assert len(graph) >= 30  # the walk saw the whole package


def _is_package(name: str) -> bool:
    return (PKG.parent / name.replace(".", "/") / "__init__.py").exists()


def test_layers_import_only_downward_and_only_ros_tools_import_ros():
    """core imports no app/ros/tools/testing, app no ros/tools/testing, ros no tools/testing;
    only ros, tools and testing import rclpy or a message package."""
    bad = []
    for path in _sources():
        name = _module_name(path)
        layer = name.split(".")[1] if name.count(".") else ""
        imports = _imports(path)
        if layer in LAYERS:
            below = LAYERS[LAYERS.index(layer):]
            bad += [(name, m) for m in imports if m.startswith("blind_search_ik.")
                    and m.split(".")[1] in LAYERS and m.split(".")[1] not in below]
        if layer not in ROS_LAYERS:
            bad += [(name, m) for m in imports if m.split(".")[0] in ROS_MODULES]
    assert bad == []


def test_core_and_app_run_with_every_ros_module_blocked():
    """In a fresh interpreter where importing rclpy or any message package fails, the core,
    the search and the node's logic import, and the controller solves a target."""
    code = f"""
import sys
for name in {ROS_MODULES!r}:
    sys.modules[name] = None
import numpy as np
import blind_search_ik, blind_search_ik.core, blind_search_ik.core.search, blind_search_ik.app
from blind_search_ik.app import IkController, NodeSettings, load_robot_setup
from blind_search_ik import SearchConfig
from blind_search_ik.core.robots import TOOL_DOWN
from blind_search_ik.core.kinematics import make_transform
out = []
ctl = IkController(load_robot_setup(robot="ur5"), NodeSettings(max_joint_displacement=0.0),
                   SearchConfig(timeout=60.0),
                   lambda cmd: out.append(cmd), lambda *a: out.append(a), lambda *a: None)
T = make_transform(TOOL_DOWN, [0.4, 0.1, 0.3])
assert ctl.submit(T, "", {{}})
moving = ctl.work()
while moving:  # a far solution goes out in capped steps
    moving = ctl.tick()
assert out[-1][0] is True and len(out) > 2, out
try:
    import rclpy
except ImportError:
    print("blocked")
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, cwd=str(PKG.parent))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "blocked"


# Names the tests give to their own location (and __file__ itself).
_HERE_NAMES = {"REPO", "ROOT", "HERE", "TESTS", "__file__"}


def _names(node: ast.AST) -> set:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


def _package_paths_from_the_test_tree(tree: ast.AST) -> list:
    """Places where a test module builds a path to the package out of its own location: a
    path join (os.path.join, pathlib's ``/``) of a name for the test tree's location and a
    "blind_search_ik..." component, or a
    PYTHONPATH set to the repository (REPO, ROOT, HERE...) instead of the imported package."""
    out = []
    for node in ast.walk(tree):
        parts = []
        if isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "join":
            parts = node.args
        elif isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):
            parts = [node.left, node.right]
        if any(isinstance(p, ast.Constant) and isinstance(p.value, str)
               and p.value.split("/")[0] == "blind_search_ik" for p in parts) \
                and _names(node) & _HERE_NAMES:
            out.append(node.lineno)
        if isinstance(node, ast.keyword) and node.arg == "PYTHONPATH" \
                and _names(node.value) & _HERE_NAMES:
            out.append(node.value.lineno)
    return out


def test_tests_find_the_imported_package_not_the_source_tree():
    """No test finds the package's code relative to the test files (that works only from a
    source tree): they use ``blind_search_ik.__file__`` (core_helpers.PACKAGE_DIR,
    IMPORT_ROOT, package_env). A planted offender is caught, so the check itself works."""
    bad = {path.name: lines for path in sorted(TESTS.glob("*.py"))
           if (lines := _package_paths_from_the_test_tree(
               ast.parse(path.read_text(encoding="utf-8"))))}
    assert bad == {}
    planted = ast.parse('PKG = pathlib.Path(__file__).parent.parent / "blind_search_ik"\n'
                        'p = os.path.join(REPO, "blind_search_ik", "core")\n'
                        'env = dict(os.environ, PYTHONPATH=REPO)\n')
    assert _package_paths_from_the_test_tree(planted) == [1, 2, 3]


def test_ros_free_selection_for_other_pythons():
    """test/ros_free.py (scripts/core_py312.sh's selection) keeps the core and app tests and
    leaves out every file that imports ROS, directly, through a helper or a ros/ module, or
    asks for a ROS fixture."""
    import ros_free

    files = {f.split("/")[-1] for f in ros_free.ros_free_test_files()}
    assert {"test_core_search.py", "test_core_grid.py", "test_core_chain.py",
            "test_core_properties.py", "test_app_motion_limits.py",
            "test_core_fast_kernels.py"} <= files
    assert not files & {"test_ros_node.py", "test_ros_process.py", "test_app_commands.py",
                        "test_ros_mock_controller.py", "test_colcon.py", "test_docs.py",
                        "test_testing_kit.py"}
    assert pathlib.Path(ros_free.PKG).resolve() == PKG
    assert len(files) >= 20
