#!/usr/bin/env bash
# sceneflow as an installed package: `cmake --install` into a fresh prefix, examples/estimate_flow configured with
# find_package(sceneflow) against it, built, and run on two simulated sweeps with the installed model; then the
# installed CLI writes a viewer from its installed share/sceneflow/viewer, and runs `reproduce --profile quick` (cut to
# seconds) from a folder outside the source tree, with the profile, config and model of share/sceneflow.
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

if compgen -G "$build/python/sceneflow/_sceneflow*.so" >/dev/null; then
  step "the installed Python module imports from the prefix"
  site=$(dirname "$(compgen -G "$prefix/lib/python3*/*-packages/sceneflow/__init__.py" | head -n 1)")
  [[ -f "$site/__init__.pyi" && -f "$site/py.typed" ]] || { echo "package test: FAILED: no sceneflow package in $prefix" >&2; exit 1; }
  version=$(cd "$work" && PYTHONPATH="$(dirname "$site")" /usr/bin/python3 -c "import sceneflow; print(sceneflow.__version__)")
  [[ "$version" == "$("$prefix/bin/sceneflow" --version | awk '{print $NF}')" ]] ||
    { echo "package test: FAILED: the installed module says version '$version'" >&2; exit 1; }
fi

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
step "the installed reproduce finds its profile, pre-training config and model in share/sceneflow, from any folder"
for f in share/sceneflow/configs/reproduce/quick.json share/sceneflow/configs/train/pretrain-flying-small.json; do
  [[ -f "$prefix/$f" ]] || { echo "package test: FAILED: $f not installed" >&2; exit 1; }
done
mkdir -p "$work/elsewhere"
(cd "$work/elsewhere" && run "$prefix/bin/sceneflow" --quiet reproduce --profile quick --out run \
  --set data.kitti-like.train=2 --set data.kitti-like.test=1 --set data.nuscenes-like.train=1 \
  --set data.nuscenes-like.val=1 --set data.nuscenes-like.sweeps=2 --set data.flying.train=2 --set data.flying.val=1 \
  --set num_points=512 --set batch_size=2 --set steps.nuscenes=1 --set steps.kitti=1 --set 'seeds=[1]' \
  --set render_scenes=0)
grep -q "\"pretrained\": \"$prefix/share/sceneflow/models/flownet3d-flying-small.pt\"" "$work/elsewhere/run/report.json" ||
  { echo "package test: FAILED: the installed reproduce did not start from share/sceneflow's model" >&2; exit 1; }
step "passed"
