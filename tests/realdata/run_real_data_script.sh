#!/usr/bin/env bash
# scripts/real_data.sh in its smoke mode, against the real data: every table it promises is written.
# Exit 77 (skipped) when the real data is absent, unless SCENEFLOW_REQUIRE_REALDATA=1 makes that a failure.
#   $1 the build folder, $2 an output folder
set -euo pipefail
repo="$(cd "$(dirname "$0")/../.." && pwd)"
real=${SCENEFLOW_REALDATA:-$repo/../shared/realdata}
if [[ ! -d "$real" ]]; then
  if [[ "${SCENEFLOW_REQUIRE_REALDATA:-0}" == 1 ]]; then
    echo "real_data script test: FAILED: $real is missing (SCENEFLOW_REQUIRE_REALDATA=1)" >&2
    exit 1
  fi
  echo "real_data script test: skipped, no real data at $real (set SCENEFLOW_REALDATA)"
  exit 77
fi
rm -rf "$2"
SCENEFLOW_BUILD_DIR="$1" SCENEFLOW_OUT="$2" SCENEFLOW_REAL_QUICK=1 "$repo/scripts/real_data.sh" "$real" > "$2.log" 2>&1 || {
  cat "$2.log" >&2
  exit 1
}
grep -q "bucketed normalized EPE" "$2/av2-val-pair.txt"
grep -q "stored estimate (est_flow)" "$2/av2-val-pair.txt"
for run in kitti-0005 kitti-22; do
  grep -q "label-free measures" "$2/$run.txt"
  grep -q "^odometry rigid" "$2/$run.txt"
  [[ -s "$2/$run.json" ]]
done
echo "real_data script test: passed"
