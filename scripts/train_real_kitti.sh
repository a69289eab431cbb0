#!/usr/bin/env bash
# Self-supervised fine-tuning on the real KITTI raw drive 0005 (sweeps 0-109; 110-119 validate; 120-153 and the
# 22-sweep drive are never trained on): the paper's losses (nearest neighbour + anchored cycle, lambda 0.5,
# temporal flip) under the voxel-ICP ego motion, from two simulated-world models, three seeds each. Every 100
# steps the model is kept as model-<step>.pt for the learning curves (scripts/real_kitti_curves.sh).
#
#   scripts/train_real_kitti.sh [RUNS_DIR] [STEPS]      (default runs/real-kitti, 400)
#   SCENEFLOW_REAL_INITS="p8 gate" SCENEFLOW_REAL_SEEDS="0 1 2" scripts/train_real_kitti.sh
#   SCENEFLOW_REAL_SET="objective.w_cycle=0" ...          extra --set overrides of every run (a recipe variant)
#
# A run stopped half-way continues from its checkpoint when the script is run again.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/real-kitti}
steps=${2:-400}
bin=${SCENEFLOW_BIN:-build/apps/sceneflow/sceneflow}
config=configs/train/selfsup-real-kitti-ego.json
declare -A init=([p8]=models/flownet3d-kitti-residual-label-free.pt [gate]=models/flownet3d-kitti-residual-gate.pt)
extra=()
for s in ${SCENEFLOW_REAL_SET:-}; do extra+=(--set "$s"); done
for name in ${SCENEFLOW_REAL_INITS:-p8 gate}; do
  for seed in ${SCENEFLOW_REAL_SEEDS:-0 1 2}; do
    out=$runs/$name-s$seed
    [[ -f $out/model-$steps.pt ]] && continue
    if [[ -f $out/checkpoint.pt ]]; then
      "$bin" --threads 1 train --out "$out" --resume --set schedule.steps="$steps" --set schedule.keep_every=100
    else
      "$bin" --threads 1 train "$config" --out "$out" --init "${init[$name]}" --set seed="$seed" \
        --set schedule.steps="$steps" --set schedule.keep_every=100 "${extra[@]}"
    fi
  done
done
