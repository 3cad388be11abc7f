"""Which test files are ROS-free: they import no ROS module, no blind_search_ik.ros or .tools
(directly or through the suite's helper modules) and ask for no ROS fixture. These run on
any CPython with numpy, yourdfpy and lxml (scripts/core_py312.sh runs them on 3.12, which
the ROS wheels do not support).

    python -c "import sys; sys.path.insert(0, 'test'); import ros_free; ros_free.main()"
    (from the repository: prints their paths, relative to it)
"""

import ast
import functools
import importlib.util
import os

HERE = os.path.dirname(os.path.abspath(__file__))
# The top-level ROS modules (test_layout.py keeps the core and app free of them).
ROS_MODULES = ("rclpy", "std_msgs", "sensor_msgs", "geometry_msgs", "diagnostic_msgs",
               "rcl_interfaces", "trajectory_msgs", "std_srvs", "builtin_interfaces",
               "visualization_msgs",
               "blind_search_ik_interfaces")
# Test dependencies the ROS-free venv lacks.
NOT_THERE = ("yaml",)
# The fixtures that start rclpy: conftest.py's
ROS_FIXTURES = {"ros", "rig", "ik_ros", "ik_rig"}  # (and the test kit's, testing/plugin.py)
# The package that imports here (found, not imported: its modules are read, not run).
PKG = os.path.dirname(importlib.util.find_spec("blind_search_ik").origin)
# ROS-free by their imports, but not core or app: they run the installed console scripts,
# colcon with the ROS wheels, a user's pytest of the installed ROS test kit, and the node
# in a subprocess (`blind-search-ik load`). Imports cannot show a subprocess's ROS: a new
# file like these fails in scripts/core_py312.sh (no rclpy there), and belongs here.
EXCLUDED = {"test_docs.py", "test_colcon.py", "test_testing_kit.py", "test_tools_load.py"}


@functools.lru_cache(maxsize=None)  # each file is read once per process
def _tree(path: str) -> ast.AST:
    with open(path, encoding="utf-8") as f:
        return ast.parse(f.read())


@functools.lru_cache(maxsize=None)
def _imports(path: str, anywhere: bool) -> frozenset:
    """Absolute names ``path`` imports: anywhere in the file (a test module: its tests run
    their lazy imports) or at module level only (a helper or package module, whose functions
    may import ROS lazily for callers the ROS-free tests are not)."""
    tree = _tree(path)
    if anywhere:
        nodes = ast.walk(tree)
    else:  # module level, including inside top-level if/try blocks
        nodes, todo = [], list(tree.body)
        while todo:
            node = todo.pop()
            nodes.append(node)
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                todo.extend(ast.iter_child_nodes(node))
    package = os.path.relpath(os.path.dirname(path), os.path.dirname(PKG)).replace(os.sep, ".")
    out = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:  # relative: only inside the package
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([module] if module else []))
            out.add(module)
            out.update(f"{module}.{a.name}" for a in node.names)
    return frozenset(out)


def _local_file(name: str):
    """The file of a test helper module or of a package module (or package), else None."""
    parts = name.split(".")
    if len(parts) == 1 and os.path.exists(os.path.join(HERE, name + ".py")):
        return os.path.join(HERE, name + ".py")
    if parts[0] != "blind_search_ik":
        return None
    base = os.path.join(os.path.dirname(PKG), *parts)
    for candidate in (base + ".py", os.path.join(base, "__init__.py")):
        if os.path.exists(candidate):
            return candidate
    return None


def _asks_for_ros(path: str) -> bool:
    """A test or fixture function with a ROS fixture among its arguments."""
    return any(ROS_FIXTURES & {a.arg for a in node.args.args} for node in ast.walk(_tree(path))
               if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)))


def needs_ros(path: str, seen=None, test=True) -> bool:
    """True if the test module ``path`` (or a test helper or package module it imports, at
    their module level, through any chain) imports ROS or asks for a ROS fixture."""
    seen = set() if seen is None else seen
    if path in seen:
        return False
    seen.add(path)
    if test and _asks_for_ros(path):
        return True
    for name in _imports(path, anywhere=test):
        if name.split(".")[0] in ROS_MODULES + NOT_THERE:
            return True
        parts = name.split(".")
        # a package module runs its parent packages' __init__ too
        for i in range(1, len(parts) + 1):
            local = _local_file(".".join(parts[:i]))
            if local and needs_ros(local, seen, test=False):
                return True
    return False


def ros_free_test_files() -> list:
    """The ROS-free test files, as paths relative to the repository (test/test_x.py)."""
    names = sorted(n for n in os.listdir(HERE) if n.startswith("test_") and n.endswith(".py"))
    return [f"test/{n}" for n in names
            if n not in EXCLUDED and not needs_ros(os.path.join(HERE, n))]


def main():
    print("\n".join(ros_free_test_files()))
