#!/usr/bin/env bash
# Configures (once) and builds sceneflow in build/ (Release by default).
# Incremental: a second run rebuilds only what changed.
#   SCENEFLOW_BUILD_DIR  build folder (default: build)
#   SCENEFLOW_TARGETS    space-separated targets (default: all)
#   SCENEFLOW_JOBS       parallel jobs (default: nproc)
# Extra arguments go to CMake's configure step, e.g. -DSCENEFLOW_BUILD_TESTS=ON.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${SCENEFLOW_BUILD_DIR:-build}
jobs=${SCENEFLOW_JOBS:-$(nproc)}
configure=(-DCMAKE_BUILD_TYPE="${SCENEFLOW_BUILD_TYPE:-Release}")
if [[ ! -f "$build_dir/CMakeCache.txt" ]] && command -v ninja >/dev/null; then configure+=(-G Ninja); fi
cmake -S . -B "$build_dir" "${configure[@]}" "$@" >/dev/null
targets=()
for t in ${SCENEFLOW_TARGETS:-}; do targets+=(--target "$t"); done
cmake --build "$build_dir" --parallel "$jobs" "${targets[@]}"
