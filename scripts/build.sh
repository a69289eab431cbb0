#!/usr/bin/env bash
# Configures (once) and builds sceneflow in build/ (Release). Incremental:
# a second run rebuilds only what changed. Extra arguments go to CMake's
# configure step, e.g. -DSCENEFLOW_BUILD_TESTS=ON.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${SCENEFLOW_BUILD_DIR:-build}
jobs=${SCENEFLOW_JOBS:-$(nproc)}
generator=()
if [[ ! -f "$build_dir/CMakeCache.txt" ]] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake -S . -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE="${SCENEFLOW_BUILD_TYPE:-Release}" "$@" >/dev/null
cmake --build "$build_dir" --parallel "$jobs"
