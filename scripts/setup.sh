#!/usr/bin/env bash
# Set up .venv with ROS 2 Jazzy (PyPI wheels), the dependencies, the interface package
# (interfaces/, built with CMake into .venv) and this package.
# Usage: scripts/setup.sh            (idempotent; 3.6 min measured on a fresh clone at load 4, 44 s re-run)
set -euo pipefail
cd "$(dirname "$0")/.."

PY="${PYTHON:-}"
if [ -z "$PY" ]; then
  for cand in python3.11 python3 python; do
    if command -v "$cand" >/dev/null 2>&1 && \
       "$cand" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null; then
      PY="$cand"; break
    fi
  done
fi
if [ -z "$PY" ]; then
  echo "setup.sh: CPython 3.11 is required (ROS 2 Jazzy wheels exist only for 3.11); set PYTHON=/path/to/python3.11" >&2
  exit 2
fi

[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --disable-pip-version-check -r requirements.txt

# The interface package (interfaces/, blind_search_ik_interfaces) is built with plain
# CMake into .venv: that needs cmake, a C compiler and Python's headers.
missing=""
command -v cmake >/dev/null 2>&1 || missing="cmake"
command -v cc >/dev/null 2>&1 || command -v gcc >/dev/null 2>&1 ||
  missing="${missing:+$missing and }a C compiler (cc or gcc)"
if [ -n "$missing" ]; then
  echo "setup.sh: missing $missing: needed to build interfaces/." \
       "Install with: sudo apt-get install cmake build-essential" >&2
  exit 2
fi
pyinc=$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
if [ ! -f "$pyinc/Python.h" ]; then
  echo "setup.sh: $pyinc/Python.h is missing: needed to build interfaces/." \
       "Install Python 3.11's headers, e.g. sudo apt-get install python3.11-dev" >&2
  exit 2
fi
# Pinned rosidl generators and colcon (the ROS wheels do not pull them in).
.venv/bin/python -m pip install -q --disable-pip-version-check -r requirements-build.txt
scripts/fix_exports.sh .venv/bin/python
scripts/build_interfaces.sh
# Not editable: an editable install loses setup.py's data_files (share/blind_search_ik).
# --use-pep517: an old pip (e.g. in a venv of Debian's python3.11) would otherwise run
# `setup.py install`, which obeys setup.cfg's colcon script dir and puts the
# console scripts in .venv/lib/blind_search_ik instead of .venv/bin.
.venv/bin/python -m pip install -q --disable-pip-version-check --no-deps --force-reinstall \
  --use-pep517 .
for exe in blind_search_ik_node blind-search-ik; do
  [ -x ".venv/bin/$exe" ] || { echo "setup.sh: .venv/bin/$exe was not installed" >&2; exit 1; }
done
# Compile the numba kernels once now, so that the node's first solve does not wait for the
# compiler: the warm-up solves (tracking, far, restarts, batch, goals), so every signature a
# solve uses is cached. Twice, side by side (one core each): next to the installed package
# (what the node and the console scripts run) and in this tree (what the test suite
# imports: numba's cache is per source file, and two test workers would otherwise both
# compile every kernel at their start).
(cd / && "$OLDPWD/.venv/bin/python" -m blind_search_ik.core.search.warm) &
installed=$!
PYTHONPATH="$PWD" .venv/bin/python -m blind_search_ik.core.search.warm
wait "$installed"
echo "setup.sh: ready. Environment for ROS tools: AMENT_PREFIX_PATH=$PWD/.venv (set by the tools themselves)."
