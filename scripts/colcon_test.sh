#!/usr/bin/env bash
# `colcon test` of both packages, the way a colcon workspace runs them: copy this tree into
# a scratch workspace, `colcon build --base-paths src src/blind_search_ik/interfaces`, then
# `colcon test` (blind_search_ik: its whole pytest suite; blind_search_ik_interfaces: no
# tests, it must still pass) and `colcon test-result --verbose`. Exits non-zero if either
# step fails, any test fails or errs, or colcon ran fewer tests than pytest collects here.
# Usage: scripts/colcon_test.sh [extra pytest args, e.g. test/test_layout.py]
#   PYTHON=...   the venv's python (default .venv/bin/python, made by scripts/setup.sh)
#   KEEP=1       keep the scratch workspace (its path is printed)
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$PWD
PY="${PYTHON:-$REPO/.venv/bin/python}"
[ -x "$PY" ] || { echo "colcon_test.sh: $PY is missing: run scripts/setup.sh first" >&2; exit 2; }
PREFIX=$("$PY" -c 'import sys; print(sys.prefix)')
COLCON="$PREFIX/bin/colcon"
[ -x "$COLCON" ] || { echo "colcon_test.sh: no colcon in $PREFIX: $PY -m pip install -r requirements-build.txt" >&2; exit 2; }

tmp=$(mktemp -d "${TMPDIR:-/tmp}/colcon_test.XXXXXX")
if [ "${KEEP:-}" = 1 ]; then echo "colcon_test.sh: workspace kept in $tmp/ws"
else trap 'rm -rf "$tmp"' EXIT; fi
ws="$tmp/ws"
src="$ws/src/blind_search_ik"
mkdir -p "$src"
# The tree as it is (uncommitted changes included), without venvs, build output and caches.
tar -C "$REPO" -cf - --exclude=./.git --exclude='./.venv*' --exclude=./build \
    --exclude=./install --exclude=./log --exclude=./bench/out --exclude=__pycache__ \
    --exclude=.pytest_cache --exclude=.hypothesis --exclude='*.egg-info' . | tar -C "$src" -xf -

# colcon's environment only: no user defaults, nothing of an outer workspace.
for v in $(env | sed -n 's/^\(\(COLCON_\|AMENT_\)[A-Za-z0-9_]*\|CMAKE_PREFIX_PATH\|PYTHONPATH\)=.*/\1/p'); do
  unset "$v"
done
export PATH="$PREFIX/bin:$PATH" AMENT_PREFIX_PATH="$PREFIX" COLCON_HOME="$tmp/colcon_home" \
       ROS_LOG_DIR="$tmp/ros_log" HOME="${HOME:-$tmp}" MAKEFLAGS="-j2"
cd "$ws"

start=$SECONDS
"$COLCON" build --base-paths src src/blind_search_ik/interfaces
echo "colcon_test.sh: built both packages in $((SECONDS - start)) s"

# The count pytest collects from the source tree (what colcon test must run, all of it).
collect_args=("$@")
collected=$(cd "$src" && "$PY" -m pytest --collect-only -q -n 0 -p no:cacheprovider "${collect_args[@]}" |
            sed -n 's/^\([0-9][0-9]*\) tests\{0,1\} collected.*/\1/p')
[ -n "$collected" ] || { echo "colcon_test.sh: pytest collected nothing from $src" >&2; exit 1; }

start=$SECONDS
status=0
pytest_args=()
[ $# -eq 0 ] || pytest_args=(--pytest-args "$@")
"$COLCON" test --base-paths src src/blind_search_ik/interfaces --return-code-on-test-failure \
  "${pytest_args[@]}" || status=$?
echo "colcon_test.sh: colcon test took $((SECONDS - start)) s (exit status $status)"

results=$("$COLCON" test-result --all --verbose) || status=1
echo "$results"
# The interface package has no tests; it passed if colcon test did. blind_search_ik's
# tests that ran (distinct test cases of its result file: a teardown error is a second
# entry of the same test) must be the tests pytest collects.
ran=$("$PY" - "$ws/build/blind_search_ik/pytest.xml" <<'EOF'
import sys, xml.etree.ElementTree as ET
print(len({(c.get("classname"), c.get("name")) for c in ET.parse(sys.argv[1]).iter("testcase")}))
EOF
)
if ! echo "$results" | grep -q "^Summary: [0-9]* tests, 0 errors, 0 failures, "; then
  echo "colcon_test.sh: colcon test-result reports errors or failures" >&2; status=1
fi
if [ "$ran" != "$collected" ]; then
  echo "colcon_test.sh: colcon test ran ${ran:-no} tests, pytest collects $collected" >&2; status=1
fi
if grep -q "pytest.missing_result" "$ws/build/blind_search_ik/pytest.xml"; then
  echo "colcon_test.sh: pytest wrote no result file under colcon test" >&2; status=1
fi
[ $status -eq 0 ] && echo "colcon_test.sh: OK: $ran tests of blind_search_ik passed under colcon test; blind_search_ik_interfaces passed"
exit $status
