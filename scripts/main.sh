#!/usr/bin/env bash
# The main job: sets everything up, builds the CLI and runs the end-to-end
# pipeline on built-in (simulated) data, writing its results under out/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
SCENEFLOW_TARGETS=sceneflow scripts/build.sh
sceneflow=${SCENEFLOW_BUILD_DIR:-build}/apps/sceneflow/sceneflow
out=${SCENEFLOW_OUT:-out/main}
mkdir -p "$out"

# 1. A small simulated KITTI-like dataset (64-beam LiDAR, exact scene flow).
"$sceneflow" simulate --preset kitti-like --out "$out/kitti-like" --train 2 --test 2 --seed 1
# 2. What one scene holds.
"$sceneflow" info "$out/kitti-like/test/000000.npz"
# 3. The paper's pre-processing of one scene: ground removed, 2048 points per frame.
"$sceneflow" convert "$out/kitti-like/test/000000.npz" "$out/scene0_2048.npz" --ground labels --subsample 2048 --seed 1
"$sceneflow" convert "$out/scene0_2048.npz" "$out/scene0_frame1.ply"
echo "main: results in $out/ (scene0_frame1.ply opens in MeshLab or CloudCompare; flow as flow_x/y/z)"
