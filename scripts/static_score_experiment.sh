#!/usr/bin/env bash
# --cluster-static-score (clusters the ego motion already explains keep it unsearched), docs/experiments/realtime.md:
# the choice on validation data (the kitti-like split of seed 12, the real KITTI drive 0005's sweeps 110-119), then
# the test splits and the real pairs at the chosen value beside 0, all at the fast settings
# (--icp-voxel 0.3 --cluster-max-points 1000). Outputs: experiments/realtime/static-*.txt and .json.
#   scripts/static_score_experiment.sh validate         the validation runs, every value
#   scripts/static_score_experiment.sh test S           the test runs at S and at 0
set -euo pipefail
cd "$(dirname "$0")/.."
sf=${SCENEFLOW_BUILD_DIR:-build}/apps/sceneflow/sceneflow
data=out/realtime-data
res=experiments/realtime
real=../shared/realdata
mkdir -p "$res"
[[ -d "$data/kitti-like-12/test" ]] || "$sf" simulate --preset kitti-like --seed 12 --train 0 --test 50 --out "$data/kitti-like-12" > /dev/null
[[ -d "$data/kitti-like-11/test" ]] || "$sf" simulate --preset kitti-like --seed 11 --train 0 --test 50 --out "$data/kitti-like-11" > /dev/null
[[ -d "$data/nuscenes-like-11/test" ]] ||
  "$sf" simulate --preset nuscenes-like --seed 11 --train 0 --val 2 --test 25 --sweeps 3 --out "$data/nuscenes-like-11" > /dev/null
fast=(--icp-voxel 0.3 --cluster-max-points 1000)
run() {  # name, then eval's arguments
  local name=$1; shift
  "$sf" --quiet eval "$@" --json "$res/$name.json" > "$res/$name.txt" 2>&1
}
case "${1:-validate}" in
  validate)
    for s in 0 0.03 0.05 0.08 0.12; do
      run "static-$s-kitti-like-12" "$data/kitti-like-12/test" --ground labels --baseline icp --refine clusters \
        --cluster-min-constraint 0.1 "${fast[@]}" --cluster-static-score "$s"
      run "static-$s-kitti-0005-val" "$real/kitti-raw-2011_09_26_drive_0005" --format sweeps --first 110 --limit 9 \
        --baseline icp --refine clusters "${fast[@]}" --cluster-static-score "$s"
    done ;;
  test)
    for s in 0 "$2"; do
      run "static-$s-kitti-like-11" "$data/kitti-like-11/test" --ground labels --baseline icp --refine clusters \
        --cluster-min-constraint 0.1 "${fast[@]}" --cluster-static-score "$s"
      run "static-$s-nuscenes-like-11" "$data/nuscenes-like-11/test" --ground labels --baseline icp --refine clusters \
        --cluster-max-extent 10 "${fast[@]}" --cluster-static-score "$s"
      run "static-$s-av2-val-pair" "$real/av2-val-pair" --ground labels --baseline zero --baseline stored \
        -m models/flownet3d-kitti-residual-label-free.pt --ego-motion poses --protocol patches --num-points 1024 \
        --gate-threshold 0.5 --refine clusters "${fast[@]}" --cluster-static-score "$s"
      run "static-$s-kitti-0005" "$real/kitti-raw-2011_09_26_drive_0005" --format sweeps --stride 5 \
        --baseline zero --baseline icp --refine clusters "${fast[@]}" --cluster-static-score "$s"
      run "static-$s-kitti-22" "$real/kitti-raw-22-sweeps" --format sweeps \
        --baseline zero --baseline icp --refine clusters "${fast[@]}" --cluster-static-score "$s"
    done ;;
  *) echo "usage: $0 validate | test S" >&2; exit 2 ;;
esac
echo "wrote $res/static-*"
