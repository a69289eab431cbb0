#!/usr/bin/env bash
# The highway-speed ego motion, its fit-quality warning and the fast cluster settings (docs/experiments/realtime.md):
# simulated splits (made here, under out/realtime-data), the real Argoverse 2 pair and the two real KITTI drives.
# Outputs: experiments/realtime/*.txt and *.json. Takes about 15 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
sf=${SCENEFLOW_BUILD_DIR:-build}/apps/sceneflow/sceneflow
[[ -x "$sf" ]] || SCENEFLOW_TARGETS=sceneflow scripts/build.sh
data=out/realtime-data
res=experiments/realtime
real=../shared/realdata
mkdir -p "$data" "$res"
echo '{"world": {"ego_speed_mps": [24, 26]}}' > "$data/highway.json"
# The highway splits: seed 5 is reported, seed 6 chose the warning's thresholds.
for seed in 5 6; do
  [[ -d "$data/highway-$seed/test" ]] ||
    "$sf" simulate --preset kitti-like --config "$data/highway.json" --seed "$seed" --train 0 --test 20 \
      --out "$data/highway-$seed" > /dev/null
done
[[ -d "$data/kitti-like-12/test" ]] || "$sf" simulate --preset kitti-like --seed 12 --train 0 --test 50 --out "$data/kitti-like-12" > /dev/null
[[ -d "$data/kitti-like-11/test" ]] || "$sf" simulate --preset kitti-like --seed 11 --train 0 --test 50 --out "$data/kitti-like-11" > /dev/null
[[ -d "$data/nuscenes-like-11/test" ]] ||
  "$sf" simulate --preset nuscenes-like --seed 11 --train 0 --val 2 --test 25 --sweeps 3 --out "$data/nuscenes-like-11" > /dev/null

run() {  # name, then eval's arguments
  local name=$1; shift
  "$sf" --quiet eval "$@" --json "$res/$name.json" > "$res/$name.txt" 2>&1
}
# Highway speed: ICP with the search off and on, beside zero flow and the exact ego motion.
for seed in 5 6; do
  run "highway-$seed-search-off" "$data/highway-$seed/test" --ground labels --baseline icp --icp-voxel 0.3 --icp-search 0
  run "highway-$seed" "$data/highway-$seed/test" --ground labels --baseline zero --baseline icp --baseline oracle-rigid \
    --icp-voxel 0.3
  run "highway-$seed-every-point" "$data/highway-$seed/test" --ground labels --baseline icp --icp-search 0
done
# The warning on ordinary splits (seed 12 chose the thresholds, seed 11 is reported).
run kitti-like-12-search-off "$data/kitti-like-12/test" --ground labels --baseline icp --icp-voxel 0.3 --icp-search 0
run kitti-like-11-search-off "$data/kitti-like-11/test" --ground labels --baseline icp --icp-voxel 0.3 --icp-search 0
# The fast cluster settings against the defaults, at the settings of the published tables.
for points in 0 1000; do
  run "kitti-like-11-clusters-$points" "$data/kitti-like-11/test" --ground labels --baseline icp --refine none \
    --refine clusters --cluster-min-constraint 0.1 --icp-voxel 0.3 --cluster-max-points "$points"
  run "nuscenes-like-11-clusters-$points" "$data/nuscenes-like-11/test" --ground labels --baseline icp --refine none \
    --refine clusters --cluster-max-extent 10 --icp-voxel 0.3 --cluster-max-points "$points"
  if [[ -d "$real" ]]; then
    run "av2-val-pair-clusters-$points" "$real/av2-val-pair" --ground labels --baseline stored --baseline icp \
      --icp-voxel 0.3 -m models/flownet3d-kitti-residual-label-free.pt --ego-motion poses --protocol patches \
      --num-points 1024 --gate-threshold 0.5 --refine none --refine clusters --cluster-max-points "$points"
    run "kitti-0005-clusters-$points" "$real/kitti-raw-2011_09_26_drive_0005" --format sweeps --stride 5 \
      --baseline zero --baseline icp --icp-voxel 0.3 --refine none --refine clusters --cluster-max-points "$points"
    run "kitti-22-clusters-$points" "$real/kitti-raw-22-sweeps" --format sweeps \
      --baseline zero --baseline icp --icp-voxel 0.3 --refine none --refine clusters --cluster-max-points "$points"
  fi
done
echo "wrote $res"
