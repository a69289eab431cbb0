#!/usr/bin/env bash
# Sets everything up, builds with the test suite and the Python module, and runs them with CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh -DSCENEFLOW_BUILD_TESTS=ON -DSCENEFLOW_BUILD_PYTHON=ON
ctest --test-dir "${SCENEFLOW_BUILD_DIR:-build}" --output-on-failure --parallel "$(nproc)"
