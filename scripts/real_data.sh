#!/usr/bin/env bash
# The real-data results of docs/results.md, remade from a folder of real sweeps laid out as ../shared/realdata
# (its README): the Argoverse 2 validation pair and the two KITTI raw drives. Writes each `eval`'s table and JSON
# to out/real-data/ and prints the tables. Builds the CLI first if needed.
#   $1 / SCENEFLOW_REALDATA  the real-data folder (default: ../shared/realdata beside the repository)
#   SCENEFLOW_OUT            output folder (default: out/real-data)
#   SCENEFLOW_REAL_QUICK=1   a smoke run: the Argoverse 2 pair and two pairs of each drive, no network
set -euo pipefail
cd "$(dirname "$0")/.."
real=${1:-${SCENEFLOW_REALDATA:-../shared/realdata}}
out=${SCENEFLOW_OUT:-out/real-data}
quick=${SCENEFLOW_REAL_QUICK:-0}
for entry in av2-val-pair kitti-raw-2011_09_26_drive_0005 kitti-raw-22-sweeps; do
  if [[ ! -e "$real/$entry" ]]; then
    echo "real_data: $real/$entry is missing (give the real-data folder as the first argument)" >&2
    exit 1
  fi
done
sceneflow=${SCENEFLOW_BUILD_DIR:-build}/apps/sceneflow/sceneflow
[[ -x "$sceneflow" ]] || SCENEFLOW_TARGETS=sceneflow scripts/build.sh
mkdir -p "$out"

# p8, the shipped residual network with its motion gate, and raw1, the one that predicts the full flow.
p8=(-m models/flownet3d-kitti-residual-label-free.pt --protocol patches --num-points 1024 --gate-threshold 0.5)
raw1=(-m models/flownet3d-kitti-raw-label-free.pt --protocol patches --num-points 8192 --cluster-min-constraint 0.1)
if [[ "$quick" == 1 ]]; then p8=(); raw1=(); fi

run() {
  local name=$1
  shift
  echo "real_data: $name"
  "$sceneflow" eval "$@" --json "$out/$name.json" | tee "$out/$name.txt"
}

av2=(--ground labels --baseline zero --baseline stored --baseline icp --icp-voxel 0.3)
run av2-val-pair "$real/av2-val-pair" "${av2[@]}" "${p8[@]}" ${p8:+--ego-motion poses} \
  --refine none --refine clusters --refine rigid+clusters
if [[ ${#raw1[@]} -gt 0 ]]; then
  run av2-val-pair-raw1 "$real/av2-val-pair" --ground labels "${raw1[@]}" --refine none --refine rigid+clusters
fi

kitti=(--format sweeps --baseline zero --baseline icp --baseline odometry --icp-voxel 0.3 --refine none --refine clusters)
if [[ "$quick" == 1 ]]; then
  run kitti-0005 "$real/kitti-raw-2011_09_26_drive_0005" "${kitti[@]}" --stride 50 --limit 2
  run kitti-22 "$real/kitti-raw-22-sweeps" "${kitti[@]}" --stride 10 --limit 2
else
  run kitti-0005 "$real/kitti-raw-2011_09_26_drive_0005" "${kitti[@]}" --stride 5 "${p8[@]}" \
    --ego-motion icp --ego-motion odometry
  run kitti-22 "$real/kitti-raw-22-sweeps" "${kitti[@]}" "${p8[@]}" --ego-motion icp --ego-motion odometry
  run kitti-22-raw1 "$real/kitti-raw-22-sweeps" --format sweeps --baseline odometry "${raw1[@]}" \
    --refine none --refine rigid+clusters
fi
echo "real_data: tables and JSON in $out/"
