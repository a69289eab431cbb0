#!/usr/bin/env bash
# The walking-pedestrian measurements of docs/experiments/pedestrians.md: the kitti-like test split of seed 11
# with articulated pedestrians (world.articulated_pedestrians: legs and arms swing), instantaneous sweeps, the
# front 90 degrees (50 scenes) and 360 degrees (20 scenes); the same scenes with rigid pedestrians are the
# "instantaneous" runs of scripts/deskew_experiment.sh. Methods: zero flow, ICP, the labels' rigid oracle and p8
# under ICP, each alone, with the clusters, and with the clusters then the non-rigid step.
#   $1                  where each eval's table and JSON go (default: out/pedestrians)
#   SCENEFLOW_DATA      where the simulated splits go (default: out/deskew-data)
# An eval whose JSON is already there is not run again.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/pedestrians}
data=${SCENEFLOW_DATA:-out/deskew-data}
sceneflow=${SCENEFLOW_BUILD_DIR:-build}/apps/sceneflow/sceneflow
[[ -x "$sceneflow" ]] || SCENEFLOW_TARGETS=sceneflow scripts/build.sh
mkdir -p "$out" "$data"
for view in front 360; do
  crop=90.0
  [[ "$view" == 360 ]] && crop=360.0
  sed -e "s/\"crop_fov_deg\": 90.0/\"crop_fov_deg\": $crop/" \
    -e 's/"articulated_pedestrians": false/"articulated_pedestrians": true/' configs/sim/kitti-like.json \
    > "$data/walking-$view.json"
  scenes=50
  [[ "$view" == 360 ]] && scenes=20
  [[ -d "$data/walking-$view/test" ]] || "$sceneflow" simulate --preset kitti-like --config "$data/walking-$view.json" \
    --seed 11 --train 0 --test "$scenes" --out "$data/walking-$view"
done
p8=(-m models/flownet3d-kitti-residual-label-free.pt --ego-motion icp --protocol patches --num-points 1024
  --gate-threshold 0.5)
methods=(--baseline zero --baseline icp --baseline oracle-rigid --icp-voxel 0.3 --refine none --refine clusters
  ${SCENEFLOW_EXTRA_REFINE:-})
for view in front 360; do
  name="walking-$view"
  [[ -f "$out/$name.json" ]] && continue
  echo "pedestrian_experiment: $name"
  "$sceneflow" eval "$data/$name/test" "${methods[@]}" "${p8[@]}" --json "$out/$name.json" | tee "$out/$name.txt"
done
echo "pedestrian_experiment: tables and JSON in $out/"
