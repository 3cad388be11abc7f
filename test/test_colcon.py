"""colcon builds both packages (blind_search_ik, interfaces/) in a scratch workspace; under
`colcon test` pytest collects exactly the suite that pytest collects from the source tree,
and the path-sensitive test files pass (the ones that find the package, package.xml and the
test tree by path); blind_search_ik_interfaces (no tests) passes `colcon test` too.

The WHOLE suite under `colcon test` is scripts/colcon_test.sh (.ci/run runs it after the
suite): here it would double the suite's time.

The repository is copied into tmp/ws/src/blind_search_ik, so colcon's build/ install/ log/
(and anything the tests write) stay out of the repository. colcon does not descend into a
folder that is itself a package, hence `--base-paths src src/blind_search_ik/interfaces`.
"""

import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest
from core_helpers import skip_or_fail

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
COLCON = os.path.join(sys.prefix, "bin", "colcon")
# The test files that find things by path (the imported package, package.xml, test/), run
# under colcon test here; "not blocked" leaves out test_layout's fresh interpreter, which
# would compile the numba kernels afresh in the copy (minutes; scripts/colcon_test.sh runs it).
PATH_TESTS = ["test/test_layout.py", "test/test_package.py", "-k", "not blocked"]
BASE_PATHS = ["--base-paths", "src", "src/blind_search_ik/interfaces"]
_ANYWHERE = shutil.ignore_patterns("__pycache__", ".pytest_cache", ".hypothesis", "*.egg-info")
_AT_ROOT = shutil.ignore_patterns(".git", ".venv*", "build", "install", "log")


def _ignore(folder, names):
    """Skip caches, and the repository's venvs and build output (its own build/ included)."""
    skipped = set(_ANYWHERE(folder, names))
    if os.path.samefile(folder, REPO):
        skipped |= set(_AT_ROOT(folder, names))
    elif os.path.samefile(folder, os.path.join(REPO, "bench")):
        skipped |= {"out"} & set(names)
    return skipped


def _env(tmp_path):
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("COLCON_", "AMENT_", "CMAKE_PREFIX_PATH", "PYTHONPATH"))}
    env.update(PATH=os.pathsep.join([os.path.join(sys.prefix, "bin"), os.environ.get("PATH", "")]),
               AMENT_PREFIX_PATH=sys.prefix,
               COLCON_HOME=str(tmp_path / "colcon_home"),  # no user defaults (~/.colcon)
               ROS_LOG_DIR=str(tmp_path / "ros_log"), HOME=os.environ.get("HOME", str(tmp_path)),
               # colcon otherwise adds `-j2 -l2`, and a busy machine's load serialises make.
               MAKEFLAGS="-j2")
    return env


def _run(args, cwd, env, timeout):
    proc = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    return proc, f"$ {' '.join(args)}\n--- stdout\n{proc.stdout[-4000:]}\n--- stderr\n{proc.stderr[-4000:]}"


def _collected(text: str) -> int:
    found = re.search(r"^(\d+)(?:/\d+)? tests? collected", text, re.M)  # "6/7": deselected
    assert found, text[-4000:]
    return int(found.group(1))


def test_colcon_builds_both_packages_and_tests_them(tmp_path):
    if not os.path.exists(COLCON):
        message = (f"colcon is not installed in {sys.prefix}: "
                   f"{sys.executable} -m pip install -r {REPO}/requirements-build.txt")
        skip_or_fail("colcon must be there", message)
    for path in PATH_TESTS[:2]:
        if not os.path.exists(os.path.join(REPO, path)):
            pytest.fail(f"{path} is gone: update PATH_TESTS")

    ws = tmp_path / "ws"
    src = ws / "src" / "blind_search_ik"
    shutil.copytree(REPO, src, ignore=_ignore)
    env = _env(tmp_path)

    proc, out = _run([COLCON, "build", *BASE_PATHS], ws, env, timeout=240)
    assert proc.returncode == 0, out
    for pkg in ("blind_search_ik_interfaces", "blind_search_ik"):
        assert (ws / "install" / pkg).is_dir(), f"install/{pkg} missing\n{out}"
        assert f"Finished <<< {pkg}" in proc.stdout, out

    # colcon test collects the whole suite: the count pytest collects from the source tree.
    proc, out = _run([COLCON, "test", "--packages-select", "blind_search_ik",
                      "--return-code-on-test-failure", "--pytest-args", "--collect-only", "-q",
                      "-n", "0"],
                     ws, env, timeout=180)
    assert proc.returncode == 0, out
    under_colcon = _collected(
        (ws / "log" / "latest_test" / "blind_search_ik" / "stdout.log").read_text())
    proc, out = _run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-n", "0",
                      "-p", "no:cacheprovider"], src, env, timeout=180)
    assert proc.returncode == 0, out
    assert under_colcon == _collected(proc.stdout) > 400, out

    # The path-sensitive files pass under colcon test, and the interface package's (empty)
    # colcon test passes.
    proc, out = _run([COLCON, "test", *BASE_PATHS, "--return-code-on-test-failure",
                      "--pytest-args", *PATH_TESTS], ws, env, timeout=300)
    assert proc.returncode == 0, out
    for pkg in ("blind_search_ik_interfaces", "blind_search_ik"):
        assert f"Finished <<< {pkg}" in proc.stdout, out

    suite = ET.parse(ws / "build" / "blind_search_ik" / "pytest.xml").getroot()
    if suite.tag == "testsuites":
        suite = suite.find("testsuite")
    ran = int(suite.get("tests"))
    bad = {k: int(suite.get(k, 0)) for k in ("failures", "errors", "skipped")}
    assert ran > 0 and not any(bad.values()), (ran, bad, out)

    # colcon's own summary agrees.
    proc, out = _run([COLCON, "test-result", "--all"], ws, env, timeout=60)
    assert proc.returncode == 0, out
    assert re.search(rf"^Summary: {ran} tests, 0 errors, 0 failures, 0 skipped$", proc.stdout,
                     re.M), out

    # And every selected test ran: the count pytest collects from those files.
    proc, out = _run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-n", "0",
                      "-p", "no:cacheprovider", *PATH_TESTS], src, env, timeout=60)
    assert proc.returncode == 0, out
    assert _collected(proc.stdout) == ran, out
