#!/usr/bin/env bash
# Label-free validation curves of the runs of scripts/train_real_kitti.sh: every kept model (model-<step>.pt,
# and the run's --init model as step 0) scored on the validation sweeps 110-119 of drive 0005 (9 pairs, never
# trained on, never reported as a test), under the same voxel-ICP ego motion, the network alone. Writes, per run,
# <run>/label-free/val.txt (the eval table), val.json and log.jsonl (one "val" record per step: next, static),
# which `sceneflow curves <run>/label-free --metric next` plots.
#   [SCENEFLOW_INIT_MODEL=models/X.pt] scripts/real_kitti_curves.sh RUN_DIR...   (the init model scores step 0)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${SCENEFLOW_BIN:-build/apps/sceneflow/sceneflow}
drive=${SCENEFLOW_REALDATA:-../shared/realdata}/kitti-raw-2011_09_26_drive_0005
for run in "$@"; do
  out=$run/label-free
  mkdir -p "$out"
  models=()
  steps=()
  if [[ -n ${SCENEFLOW_INIT_MODEL:-} ]]; then models+=(-m "$SCENEFLOW_INIT_MODEL"); steps+=(0); fi
  for m in $(ls "$run"/model-[0-9]*.pt | sort -V); do
    models+=(-m "$m")
    s=${m##*model-}
    steps+=("${s%.pt}")
  done
  "$bin" --threads 1 eval "$drive" --format sweeps --first 110 --limit 9 --baseline zero --baseline icp --baseline odometry --icp-voxel 0.3 \
    --ego-motion icp --protocol patches --num-points 1024 --gate-threshold 0.5 "${models[@]}" \
    --json "$out/val.json" > "$out/val.txt"
  python3 - "$out" "${steps[@]}" <<'PY'
import json, sys
out, steps = sys.argv[1], [int(s) for s in sys.argv[2:]]
methods = [m for m in json.load(open(out + "/val.json"))["methods"] if m["kind"] == "model"]
with open(out + "/log.jsonl", "w") as f:
    f.write(json.dumps({"type": "start", "step": 0}) + "\n")
    for step, m in zip(steps, methods):
        lf = m["label_free"]
        f.write(json.dumps({"type": "val", "step": step, "next": lf["next_sweep_m"],
                            "static": lf["static_consistency_m"], "model": m["name"]}) + "\n")
PY
  cat "$out/log.jsonl"
done
