#!/usr/bin/env bash
# Build interfaces/ (blind_search_ik_interfaces) with plain CMake and install it into .venv.
# Called by scripts/setup.sh after the generator wheels and scripts/fix_exports.sh.
# Skipped when its inputs are unchanged since the last install and the package imports.
set -euo pipefail
cd "$(dirname "$0")/.."
venv="$PWD/.venv"
site=$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
stamp=build/interfaces/.installed
imports() { (cd / && "$venv/bin/python" -c \
  "from blind_search_ik_interfaces.msg import IkResult; from blind_search_ik_interfaces.srv import ComputeIK") \
  >/dev/null 2>&1; }
# Inputs: the sources, this script, fix_exports.sh, the venv's identity and installed versions.
key=$( { find interfaces -type f -print0 | sort -z | xargs -0 sha256sum
         sha256sum scripts/build_interfaces.sh scripts/fix_exports.sh
         stat -c '%n %i %Z' .venv/pyvenv.cfg
         ls "$site" | grep -E '\.dist-info$'; } | sha256sum | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null)" = "$key" ] && imports; then
  echo "setup.sh: interfaces/ unchanged since its last install; not rebuilt"
  exit 0
fi
mkdir -p build
# A build dir configured for another checkout (the repo was moved) is rejected by CMake.
grep -qxF "CMAKE_HOME_DIRECTORY:INTERNAL=$PWD/interfaces" build/interfaces/CMakeCache.txt \
  2>/dev/null || rm -rf build/interfaces
# Only the venv is searched, not a sourced ROS (ament_index reads AMENT_PREFIX_PATH).
if ! (export AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv"
      cmake -S interfaces -B build/interfaces -DCMAKE_INSTALL_PREFIX="$venv" \
        -DCMAKE_PREFIX_PATH="$venv" -DPython3_EXECUTABLE="$venv/bin/python" -DBUILD_TESTING=OFF &&
      cmake --build build/interfaces -j2 &&
      cmake --install build/interfaces) >build/interfaces.log 2>&1; then
  tail -n 30 build/interfaces.log >&2
  echo "setup.sh: building interfaces/ failed; full log: $PWD/build/interfaces.log" >&2
  exit 1
fi
imports || { echo "setup.sh: blind_search_ik_interfaces was installed into .venv but does not import" >&2
             exit 1; }
echo "$key" >"$stamp"
