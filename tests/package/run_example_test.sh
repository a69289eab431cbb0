#!/usr/bin/env bash
# sceneflow as an installed package: `cmake --install` into a fresh prefix, examples/estimate_flow configured with
# find_package(sceneflow) against it, built, and run on two simulated sweeps with the installed model; then the
# installed CLI writes a viewer from its installed share/sceneflow/viewer.
#   run_example_test.sh BUILD_DIR SOURCE_DIR WORK_DIR
set -euo pipefail
build=$1
source=$2
work=$3
rm -rf "$work"
mkdir -p "$work"
prefix="$work/prefix"
log="$work/log.txt"
step() { echo "package test: $*"; }
run() {
  if ! "$@" >>"$log" 2>&1; then
    tail -n 30 "$log" >&2
    echo "package test: FAILED: $*" >&2
    exit 1
  fi
}

step "install into $prefix"
run cmake --install "$build" --prefix "$prefix"
for f in lib/cmake/sceneflow/sceneflowConfig.cmake lib/cmake/sceneflow/sceneflowConfigVersion.cmake \
    lib/cmake/sceneflow/sceneflowTargets.cmake include/sceneflow/infer/predict.hpp bin/sceneflow \
    share/sceneflow/models/flownet3d-flying-small.pt share/sceneflow/models/flownet3d-kitti-residual-gate.pt \
    share/sceneflow/models/flownet3d-kitti-residual-label-free.pt share/sceneflow/models/flownet3d-kitti-raw-label-free.pt; do
  [[ -f "$prefix/$f" ]] || { echo "package test: FAILED: $f not installed" >&2; exit 1; }
done

generator=()
if command -v ninja >/dev/null; then generator=(-G Ninja); fi
step "configure and build examples/estimate_flow against it"
run cmake -S "$source/examples/estimate_flow" -B "$work/example" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix"
run cmake --build "$work/example" --parallel 2

step "run it on two simulated sweeps"
run "$prefix/bin/sceneflow" simulate --preset nuscenes-like --out "$work/data" --train 0 --val 0 --test 1 --sweeps 2 \
  --seed 4
sweeps=$(echo "$work"/data/test/*/sweeps)
run "$work/example/estimate_flow" "$prefix/share/sceneflow/models/flownet3d-flying-small.pt" "$sweeps/000000.pcd.bin" \
  "$sweeps/000001.pcd.bin" "$work/flow.npy"
"$prefix/bin/sceneflow" info "$work/flow.npy" | grep -q "float32 \[[0-9]*,3\]" ||
  { echo "package test: FAILED: estimate_flow wrote no [N,3] flow" >&2; exit 1; }

if [[ -f "$prefix/share/sceneflow/viewer/three/three.module.min.js" ]]; then
  step "the installed CLI writes a viewer"
  pair=$(echo "$work"/data/test/*/ground_truth/000000.npz)
  SCENEFLOW_VIEWER_DIR="$prefix/share/sceneflow/viewer" run "$prefix/bin/sceneflow" view "$pair" --flow "$work/flow.npy" \
    -o "$work/viewer.html"
fi
step "passed"
