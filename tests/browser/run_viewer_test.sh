#!/usr/bin/env bash
# The viewer in a real browser: simulates a small labeled pair, predicts its flow with the rigid ego motion
# (`infer --ego-motion poses`: wrong on the moving objects, so the error colouring has something to show), writes
# the viewer with `sceneflow view` and runs viewer_browser_test.mjs on it in headless Chromium.
#   run_viewer_test.sh SCENEFLOW_EXECUTABLE WORK_DIR
# Exit 77 (skipped) when node, chromium or node_modules are missing, unless SCENEFLOW_REQUIRE_BROWSER_TEST=1
# (CI), where that is a failure.
set -euo pipefail
sceneflow=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)

skip() {
  if [[ "${SCENEFLOW_REQUIRE_BROWSER_TEST:-0}" == 1 ]]; then
    echo "browser test: FAILED: $1 (SCENEFLOW_REQUIRE_BROWSER_TEST=1)" >&2
    exit 1
  fi
  echo "browser test: SKIP: $1"
  exit 77
}
command -v node >/dev/null || skip "no node (scripts/setup.sh installs it)"
[[ -x "${CHROMIUM:-/usr/bin/chromium}" ]] || skip "no chromium (scripts/setup.sh installs Debian's chromium)"
[[ -f "$root/node_modules/three/build/three.module.min.js" && -d "$root/node_modules/puppeteer-core" ]] ||
  skip "no node_modules (scripts/setup.sh runs npm ci)"

rm -rf "$work"
mkdir -p "$work"
"$sceneflow" simulate --preset kitti-like --out "$work/data" --train 0 --test 1 --seed 5 >/dev/null
pair="$work/data/test/000000.npz"
"$sceneflow" infer "$pair" --ego-motion poses -o "$work/flow.npy" >/dev/null
"$sceneflow" view "$pair" --flow "$work/flow.npy" -o "$work/viewer.html" --title "browser test" >/dev/null
exec node "$here/viewer_browser_test.mjs" "$work/viewer.html" --screenshot "$work/screenshot.png"
