#!/usr/bin/env bash
# Ego-compensated residual learning, measured (docs/experiments/ego-residual.md): trains the
# configs named in RUNS (configs/train/*.json, default the supervised and the self-supervised kitti-like residual
# recipes) on pairs the simulator makes on demand, then scores each model on the kitti-like test split of
# `simulate --seed 11` (50 scenes, every non-ground point) and on a nuscenes-like test split (25 held-out
# sequences), under ICP and pose compensation, beside the zero, ICP, mean-flow and oracle baselines.
# Resumable: re-running continues interrupted runs (--resume) and skips finished ones.
#   SCENEFLOW  the CLI (default build/apps/sceneflow/sceneflow)   OUT  output folder (default out/ego-experiment)
#   RUNS       config names                                       THREADS  compute threads per run (default 1)
#   PROTOCOL   inference protocol for the models (default patches)  POINTS  points per patch (default 1024)
set -euo pipefail
cd "$(dirname "$0")/.."
sf=${SCENEFLOW:-build/apps/sceneflow/sceneflow}
out=${OUT:-out/ego-experiment}
runs=${RUNS:-sup-kitti-ego selfsup-kitti-ego}
threads=${THREADS:-1}
protocol=${PROTOCOL:-patches}
points=${POINTS:-1024}
mkdir -p "$out/runs"

[[ -f "$out/data/kitti-like/manifest.json" ]] ||
  "$sf" simulate --preset kitti-like --out "$out/data/kitti-like" --train 400 --test 50 --seed 11
[[ -f "$out/data/nuscenes-like/manifest.json" ]] ||
  "$sf" simulate --preset nuscenes-like --out "$out/data/nuscenes-like" --train 0 --val 2 --test 25 --sweeps 3 --seed 11

models=()
for name in $runs; do
  run="$out/runs/$name"
  models+=(--model "$run/model-last.pt")
  grep -q '"type":"end"' "$run/log.jsonl" 2>/dev/null && continue
  if [[ -f "$run/checkpoint.pt" ]]; then
    "$sf" --threads "$threads" train --out "$run" --resume
  else
    "$sf" --threads "$threads" train "configs/train/$name.json" --out "$run"
  fi
done

for split in kitti-like nuscenes-like; do
  baselines=(--baseline zero --baseline icp --baseline oracle-translation --baseline oracle-rigid)
  [[ $split == kitti-like ]] && baselines+=(--baseline mean-flow)
  "$sf" --threads "$threads" eval "$out/data/$split/test" --ground labels "${models[@]}" \
    --ego-motion icp --ego-motion poses --protocol "$protocol" --num-points "$points" "${baselines[@]}" \
    --json "$out/eval-$split.json" | tee "$out/eval-$split.txt"
done
