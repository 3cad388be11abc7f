#!/usr/bin/env bash
# The ROS wheels' exported *rosidl_generator_py*Export*.cmake files name the wheel
# builder's own Python and numpy include directories, which do not exist here, and
# CMake then stops ("includes non-existent path"). Rewrite them to this venv's own.
# Idempotent: a second run rewrites the paths to themselves.
# Usage: scripts/fix_exports.sh [python]   (default: .venv/bin/python)
set -euo pipefail
PY=${1:-.venv/bin/python}
PYINC=$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
NPINC=$("$PY" -c 'import numpy; print(numpy.get_include())')
PREFIX=$("$PY" -c 'import sys; print(sys.prefix)')
{ grep -rlE '/include/python3\.11|numpy/_core/include' "$PREFIX/share" \
    --include='*rosidl_generator_py*Export*.cmake' || true; } |
while read -r f; do
  sed -i -E -e "s#[^;\" ]*/site-packages/numpy/_core/include#$NPINC#g" \
            -e "s#[^;\" ]*/include/python3\.11#$PYINC#g" "$f"
done
