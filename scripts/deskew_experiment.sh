#!/usr/bin/env bash
# The deskewing measurements of docs/experiments/deskew.md. Simulated kitti-like test splits (seed 11) with
# rolling-shutter sweeps (configs/sim/kitti-like-raw.json): the front 90 degrees (50 scenes) and the full 360
# degrees (20 scenes). Each is scored as recorded and with --deskew-flow, beside the same scenes with instantaneous
# sweeps: zero flow, ICP, the labels' rigid oracle and p8 under ICP, alone and with the clusters.
#   $1                  where each eval's table and JSON go (default: out/deskew)
#   SCENEFLOW_DATA      where the simulated splits go (default: out/deskew-data)
# An eval whose JSON is already there is not run again.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/deskew}
data=${SCENEFLOW_DATA:-out/deskew-data}
sceneflow=${SCENEFLOW_BUILD_DIR:-build}/apps/sceneflow/sceneflow
[[ -x "$sceneflow" ]] || SCENEFLOW_TARGETS=sceneflow scripts/build.sh
mkdir -p "$out" "$data"
sed 's/"crop_fov_deg": 90.0/"crop_fov_deg": 360.0/' configs/sim/kitti-like-raw.json > "$data/kitti-like-raw-360.json"
sed 's/"crop_fov_deg": 90.0/"crop_fov_deg": 360.0/' configs/sim/kitti-like.json > "$data/kitti-like-360.json"
simulate() {  # name config scenes
  [[ -d "$data/$1/test" ]] || "$sceneflow" simulate --preset kitti-like --config "$2" --seed 11 --train 0 --test "$3" \
    --out "$data/$1"
}
simulate front configs/sim/kitti-like-raw.json 50
simulate 360 "$data/kitti-like-raw-360.json" 20
simulate front-instantaneous configs/sim/kitti-like.json 50
simulate 360-instantaneous "$data/kitti-like-360.json" 20

p8=(-m models/flownet3d-kitti-residual-label-free.pt --ego-motion icp --protocol patches --num-points 1024
  --gate-threshold 0.5)
methods=(--baseline zero --baseline icp --baseline oracle-rigid --icp-voxel 0.3 --refine none --refine clusters)
run() {  # name split flags...
  local name=$1 split=$2
  shift 2
  [[ -f "$out/$name.json" ]] && return
  echo "deskew_experiment: $name"
  "$sceneflow" eval "$data/$split/test" "${methods[@]}" "${p8[@]}" "$@" --json "$out/$name.json" | tee "$out/$name.txt"
}
for split in front 360; do
  run "$split-recorded" "$split"
  run "$split-deskewed" "$split" --deskew-flow
  run "$split-instantaneous" "$split-instantaneous"
done
echo "deskew_experiment: tables and JSON in $out/"
