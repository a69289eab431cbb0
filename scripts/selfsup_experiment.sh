#!/usr/bin/env bash
# Self-supervised training without labels, measured: from the shipped flying-pretrained model, a few hundred steps
# of self-supervised training on unlabeled nuscenes-like sweeps, scored on the labeled kitti-like test split against
# the pre-trained model and the zero-flow and ICP baselines. Three objectives (the full method: NN + anchored cycle
# + flip; the NN loss only; the plain, un-anchored cycle with lambda = 1), each with two seeds.
# Resumable: re-running continues interrupted training runs and skips finished ones.
#   SCENEFLOW  the CLI (default build/apps/sceneflow/sceneflow)   MODEL  pre-trained model
#   OUT        output folder (default out/selfsup-experiment)      STEPS, POINTS, BATCH, LR, SEEDS
set -euo pipefail
cd "$(dirname "$0")/.."
sf=${SCENEFLOW:-build/apps/sceneflow/sceneflow}
model=${MODEL:-models/flownet3d-flying-small.pt}
out=${OUT:-out/selfsup-experiment}
steps=${STEPS:-300}
points=${POINTS:-1024}
batch=${BATCH:-4}
lr=${LR:-5e-4}
seeds=${SEEDS:-1 2}
mkdir -p "$out"

[[ -f "$out/data/nuscenes-like/manifest.json" ]] ||
  "$sf" simulate --preset nuscenes-like --out "$out/data/nuscenes-like" --train 40 --val 4 --sweeps 10 --seed 11
[[ -f "$out/data/kitti-like/manifest.json" ]] ||
  "$sf" simulate --preset kitti-like --out "$out/data/kitti-like" --train 0 --test 30 --seed 12

models=()
for seed in $seeds; do
  for variant in full nn-only plain-cycle; do
    case $variant in
      full) objective=() ;;
      nn-only) objective=(--set objective.w_cycle=0) ;;
      plain-cycle) objective=(--set objective.lambda=1) ;;
    esac
    run="$out/runs/$variant-s$seed"
    models+=(--model "$run/model-last.pt")
    grep -q '"type":"end"' "$run/log.jsonl" 2>/dev/null && continue
    if [[ -f "$run/checkpoint.pt" ]]; then start=(--resume); else start=(--init "$model"); fi
    echo "== $variant, seed $seed"
    "$sf" train configs/train/selfsup-nuscenes.json --out "$run" "${start[@]}" "${objective[@]}" \
      --set seed="$seed" --set data.train.0.path="$out/data/nuscenes-like/train" \
      --set data.val.0.path="$out/data/nuscenes-like/val" --set data.val_scenes=36 \
      --set data.num_points="$points" --set data.sampling=random --set data.crop_fov_deg=90 \
      --set optim.lr="$lr" --set schedule.steps="$steps" --set schedule.batch_size="$batch" \
      --set schedule.log_every=25 --set schedule.val_every=$((steps / 3)) --set schedule.checkpoint_every=50
  done
done

echo "== evaluation on the kitti-like test split"
"$sf" eval "$out/data/kitti-like/test" --model "$model" "${models[@]}" --baseline zero --baseline icp \
  --protocol interpolate --sampling random --num-points "$points" --ground labels --json "$out/eval.json"
