#!/usr/bin/env bash
# Scores runs of scripts/train_real_kitti.sh on the held-out real KITTI sweeps: each run's step is chosen on
# its validation curve (scripts/real_kitti_curves.sh, made here when missing) as the lowest next + static there,
# and that model is scored on drive 0005's pairs 120-152 and on the 22-sweep drive, the network alone and with
# the clusters after it, under the voxel-ICP ego motion. Writes <run>/label-free/chosen.txt and
# test-{0005,22}.{txt,json}.
#   [SCENEFLOW_INIT_MODEL=models/X.pt] scripts/real_kitti_test.sh RUN_DIR...
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${SCENEFLOW_BIN:-build/apps/sceneflow/sceneflow}
real=${SCENEFLOW_REALDATA:-../shared/realdata}
for run in "$@"; do
  out=$run/label-free
  [[ -f $out/log.jsonl ]] || scripts/real_kitti_curves.sh "$run"
  model=$(python3 -c '
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if "\"val\"" in l]
rows = [r for r in rows if r["step"] > 0]
best = min(rows, key=lambda r: r["next"] + r["static"])
print(best["model"].split(" [")[0])' "$out/log.jsonl")
  echo "$model" > "$out/chosen.txt"
  common=(--format sweeps --baseline odometry --icp-voxel 0.3 --ego-motion icp --protocol patches --num-points 1024
          --gate-threshold 0.5 --refine none --refine clusters -m "$model")
  "$bin" --threads 1 eval "$real/kitti-raw-2011_09_26_drive_0005" --first 120 "${common[@]}" \
    --json "$out/test-0005.json" > "$out/test-0005.txt"
  "$bin" --threads 1 eval "$real/kitti-raw-22-sweeps" "${common[@]}" --json "$out/test-22.json" > "$out/test-22.txt"
  echo "$run: $model"
done
