#!/usr/bin/env bash
# The ROS-free part of the package (core and app) on CPython 3.12, the Python of Ubuntu 24.04's
# Jazzy (the ROS wheels of scripts/setup.sh exist for 3.11 only). Makes .venv312 with
# numpy, yourdfpy, lxml, numba, coal, trimesh, PyYAML, matplotlib, pytest(-xdist) and hypothesis
# (requirements.txt's pins, no ROS) and runs the ROS-free test files (test/ros_free.py picks them from their imports).
# Usage: scripts/core_py312.sh [pytest args]     PYTHON312=/path/to/python3.12 to choose one
# Exits 2 if no CPython 3.12 is found (it does not pretend: nothing ran).
set -euo pipefail
cd "$(dirname "$0")/.."

is312() { "$1" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 12) or sys.implementation.name != "cpython")' 2>/dev/null; }
PY="${PYTHON312:-}"
if [ -z "$PY" ]; then
  for cand in python3.12 "${PYENV_ROOT:-$HOME/.pyenv}"/versions/3.12*/bin/python3.12 \
              /root/.pyenv/versions/3.12*/bin/python3.12 /usr/bin/python3.12 /usr/local/bin/python3.12; do
    c=$(command -v "$cand" 2>/dev/null) || continue
    if is312 "$c"; then PY="$c"; break; fi
  done
fi
if [ -z "$PY" ] || ! is312 "$PY"; then
  echo "core_py312.sh: no CPython 3.12 found (python3.12 on PATH, pyenv's versions/3.12*," \
       "/usr/bin); set PYTHON312=/path/to/python3.12. NOTHING WAS TESTED on 3.12." >&2
  exit 2
fi
echo "core_py312.sh: $PY: $("$PY" -c 'import sys, platform; print(platform.python_implementation(), sys.version.split()[0])')"

V=.venv312
[ -x "$V/bin/python" ] && is312 "$V/bin/python" || { rm -rf "$V"; "$PY" -m venv "$V"; }
# requirements.txt's pins of the ROS-free dependencies (no ros-jazzy-* wheel: 3.11 only);
# pytest-xdist for setup.cfg's addopts (-n 2).
pins=$(grep -E '^(numpy|yourdfpy|lxml|numba|coal|trimesh|PyYAML|matplotlib|pytest|pytest-xdist|execnet|hypothesis)==' requirements.txt)
# shellcheck disable=SC2086
"$V/bin/python" -m pip install -q --disable-pip-version-check $pins

mapfile -t files < <("$V/bin/python" -c "import sys; sys.path.insert(0, 'test'); import ros_free; ros_free.main()")
[ "${#files[@]}" -gt 0 ] || { echo "core_py312.sh: test/ros_free.py found no test files" >&2; exit 1; }
echo "core_py312.sh: ${#files[@]} ROS-free test files"
# No rclpy here: a file that needs it fails (that is a ros_free.py bug), it does not skip.
"$V/bin/python" -c 'import rclpy' 2>/dev/null && { echo "core_py312.sh: rclpy imports in $V" >&2; exit 1; }
# Set-up, not tests: compile the numba kernels once into the tree's cache (the tests import the
# tree), as scripts/setup.sh does for the installed package; both test workers then load them.
t0=$SECONDS
PYTHONPATH="$PWD" "$V/bin/python" -m blind_search_ik.core.search.warm
echo "core_py312.sh: numba kernels ready in $((SECONDS - t0)) s (compiled, or loaded from the cache)"
t0=$SECONDS
"$V/bin/python" -m pytest -q -p no:cacheprovider "${files[@]}" "$@"
echo "core_py312.sh: tests took $((SECONDS - t0)) s"
echo "core_py312.sh: passed on $("$V/bin/python" -c 'import sys; print(sys.version.split()[0])') ($V)"
