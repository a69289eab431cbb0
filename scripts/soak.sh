#!/usr/bin/env bash
# Kill soak: runs each job kind once uninterrupted (the reference), then again while killing it with SIGKILL at
# seeded random moments and continuing it the way a user would (train --resume once a checkpoint exists, else the
# same command again; simulate and reproduce: the same command again), until KILLS kills per kind have landed.
# After every kill the run folder is checked (no file cut short, every model and checkpoint loads); each
# interrupted run that completes is compared with the reference: losses and metrics in the log, model files
# byte for byte, data files byte for byte, the report's numbers (wall times, paths and the checkpoint, which keeps
# timing sums, aside). Not part of CI; needs python3.
#
#   scripts/soak.sh                 20 kills for each of train-sup train-self simulate reproduce
#   scripts/soak.sh 5 train-sup     5 kills of supervised training only
#
# SOAK_SEED (default 1) seeds the kill moments, SOAK_DIR (default /tmp/sceneflow-soak) holds the runs,
# SCENEFLOW (default build/apps/sceneflow/sceneflow) is the binary; every job runs with --threads 1, since
# results are bit-identical only for the same thread count. The last lines are the table of the docs.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
kills=${1:-20}
shift || true
kinds=("$@")
if [[ ${#kinds[@]} -eq 0 ]]; then kinds=(train-sup train-self simulate reproduce); fi
bin=$(realpath "${SCENEFLOW:-build/apps/sceneflow/sceneflow}")
dir=${SOAK_DIR:-/tmp/sceneflow-soak}
RANDOM=${SOAK_SEED:-1}
sf=("$bin" --threads 1 --quiet)
mkdir -p "$dir"
data=$dir/data
small=$root/models/flownet3d-flying-small.pt

if [[ ! -f $data/manifest.json ]]; then
  "${sf[@]}" simulate --preset kitti-like --train 12 --test 2 --seed 5 --out "$data" >/dev/null
fi
train_sets=(--set "data.train=[{\"path\": \"$data/train\", \"kind\": \"pairs\", \"labels\": true}]"
  --set data.num_points=512 --set data.workers=1 --set schedule.steps=60 --set schedule.batch_size=2
  --set schedule.log_every=5 --set schedule.val_every=20 --set schedule.checkpoint_every=5)
cat >"$dir/profile.json" <<JSON
{"name": "soak", "description": "kill soak", "tables": ["table1"], "seeds": [1], "data_seed": 3,
 "data": {"kitti-like": {"train": 6, "test": 3}, "nuscenes-like": {"train": 3, "val": 1, "sweeps": 3, "test": 0},
          "flying": {"train": 10, "val": 4}},
 "num_points": 512, "batch_size": 2, "protocol": "interpolate", "nuscenes_crop_fov_deg": 90,
 "optim": {"lr": 0.0005}, "steps": {"nuscenes": 12, "kitti": 12},
 "pretrain": {"config": "configs/train/pretrain-flying-small.json"}, "val_every": 0, "render_scenes": 0}
JSON

# job_command KIND OUT: the command that starts (or continues) the job in OUT, in the array `cmd`.
job_command() {
  local kind=$1 out=$2
  case $kind in
    train-sup | train-self)
      local config=configs/train/sup-kitti.json
      [[ $kind == train-self ]] && config=configs/train/selfsup-kitti.json
      if [[ -f $out/checkpoint.pt ]]; then
        cmd=("${sf[@]}" train --out "$out" --resume)
      else
        rm -rf "$out"
        cmd=("${sf[@]}" train "$config" --out "$out" --init "$small" "${train_sets[@]}")
      fi
      ;;
    simulate) cmd=("${sf[@]}" simulate --preset nuscenes-like --train 3 --val 1 --sweeps 4 --seed 8 --out "$out") ;;
    reproduce) cmd=("${sf[@]}" reproduce --profile "$dir/profile.json" --out "$out" --pretrained "$small") ;;
  esac
}

# check_folder OUT: after a kill, every file that is there must be whole. Prints the problems found.
check_folder() {
  local out=$1 f
  [[ -d $out ]] || return 0
  while IFS= read -r -d '' f; do
    case $f in
      *.npz | *.pt)
        if ! python3 -c 'import sys, zipfile; z = zipfile.ZipFile(sys.argv[1]); sys.exit(z.testzip() is not None)' \
          "$f" 2>/dev/null; then
          echo "corrupt: $f"
        fi
        ;;
      *.json)
        python3 -c 'import json, sys; json.load(open(sys.argv[1]))' "$f" 2>/dev/null || echo "corrupt: $f" ;;
      *.jsonl)  # a kill may cut the last line while it is written; the next run drops it. Earlier lines are whole.
        python3 -c '
import json, sys
lines = open(sys.argv[1]).read().split("\n")
for line in lines[:-2]:
    json.loads(line)' "$f" 2>/dev/null || echo "corrupt: $f" ;;
    esac
  done < <(find "$out" -type f -print0)
  local model
  for model in "$out"/model-last.pt "$out"/runs/*/model-last.pt; do
    [[ -f $model ]] || continue
    "${sf[@]}" eval "$data/test" --limit 1 -m "$model" --num-points 512 >/dev/null 2>&1 || echo "unloadable: $model"
  done
}

# compare REF OUT: prints each difference; nothing when OUT reproduces REF.
compare() {
  python3 - "$1" "$2" <<'PY'
import json, os, sys
ref, out = sys.argv[1], sys.argv[2]
TIMING = ("eta", "resumed", "seconds", "wall", "samples_per_s", "s_per_step", "threads", "path")
def strip(x):
    if isinstance(x, str):  # paths into the run folder name the folder: compare them relative to it
        return x.replace(ref, "<run>").replace(out, "<run>")
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items()
                if not (k.endswith("_s") or k in TIMING or k == "provenance" or k.startswith("seconds"))}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
def records(path):
    return [strip(json.loads(l)) for l in open(path) if l.strip() and json.loads(l).get("type") != "start"]
for base, _, files in os.walk(ref):
    for name in files:
        a = os.path.join(base, name)
        b = os.path.join(out, os.path.relpath(a, ref))
        rel = os.path.relpath(a, ref)
        if not os.path.exists(b):
            print("missing:", rel); continue
        if name.endswith(".jsonl"):
            if records(a) != records(b): print("differs:", rel)
        elif name.endswith(".json"):
            if strip(json.load(open(a))) != strip(json.load(open(b))): print("differs:", rel)
        elif name.endswith((".md", ".png", ".log")) or name == "checkpoint.pt":
            continue  # wall times are written into the text, the captions and the checkpoint's timing sums
        elif open(a, "rb").read() != open(b, "rb").read():
            print("differs:", rel)
PY
}

table=()
for kind in "${kinds[@]}"; do
  work=$dir/$kind
  rm -rf "$work"
  mkdir -p "$work"
  job_command "$kind" "$work/ref"
  start=$(date +%s%N)
  "${cmd[@]}" >"$work/ref.log" 2>&1
  ms=$((($(date +%s%N) - start) / 1000000))
  echo "== $kind: reference run $((ms / 1000)) s; killing at random moments up to $((ms * 11 / 10)) ms"
  landed=0 completed=0 identical=0 corrupt=0 failed=0 run=0
  while ((landed < kills)); do
    out=$work/run$run
    while :; do
      job_command "$kind" "$out"
      "${cmd[@]}" >>"$out.log" 2>&1 &
      pid=$!
      if ((landed < kills)); then
        delay=$(((RANDOM * 32768 + RANDOM) % (ms * 11 / 10 + 1)))
        sleep "$(printf '%d.%03d' $((delay / 1000)) $((delay % 1000)))"
        if kill -9 "$pid" 2>/dev/null; then
          wait "$pid" 2>/dev/null || true
          landed=$((landed + 1))
          problems=$(check_folder "$out")
          if [[ -n $problems ]]; then
            corrupt=$((corrupt + $(wc -l <<<"$problems")))
            echo "   kill $landed at ${delay} ms: $problems"
          fi
          continue
        fi
      fi
      if wait "$pid"; then break; fi
      failed=$((failed + 1))
      echo "   $out: the continued job failed (see $out.log)"
      tail -2 "$out.log" | sed 's/^/   /'
      break
    done
    completed=$((completed + 1))
    diffs=$(compare "$work/ref" "$out")
    if [[ -z $diffs ]]; then
      identical=$((identical + 1))
    else
      echo "   $out differs from the reference:"
      sed 's/^/     /' <<<"$diffs" | head -20
    fi
    run=$((run + 1))
  done
  table+=("$(printf '%-11s %7s %10s %10s %12s %7s' "$kind" "$landed/$kills" "$corrupt" "$completed" \
    "$identical/$completed" "$failed")")
done
echo
printf '%-11s %7s %10s %10s %12s %7s\n' job kills corrupt completed bit-identical failed
printf '%s\n' "${table[@]}"
