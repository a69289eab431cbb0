#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/) with clang (ASan + UBSan) in build-fuzz/ and runs each for FUZZ_SECONDS
# seconds (default 60), or for FUZZ_RUNS executions (then without a time limit unless FUZZ_SECONDS is set too),
# then prints executions, wall time, coverage and findings per target. Not part of CI.
#
#   scripts/fuzz.sh                      all targets, 60 s each
#   FUZZ_SECONDS=300 scripts/fuzz.sh ply pcd
#   FUZZ_RUNS=1000000 scripts/fuzz.sh    all targets, a million executions each
#
# Targets: npy npz ply pcd bin feather (one file's bytes each), and the driving-log readers (SweepLog), which
# write each input into a small log under /dev/shm/sceneflow_fuzz_<pid>/: kitti_log (KITTI odometry/raw index
# files, plain-sweeps poses.txt/times.txt, read_poses), nuscenes_log (one JSON table or .pcd.bin sweep of a
# tiny dataroot), av2_log (one Feather file of a copy of tests/io/data/av2-log); torch_archive (the check every
# model file and checkpoint passes before LibTorch reads it, nn/torch_archive.hpp); config (the JSON
# configuration readers: a first line read as a --set override, the rest as a train config and a simulate --config). SCENEFLOW_FUZZ_VERBOSE=1
# makes the log targets print what an input reads to (build-fuzz/fuzz/fuzz_kitti_log <file>).
#
# Findings (crash-*, leak-*, timeout-*, oom-* inputs) land in
# build-fuzz/fuzz-artifacts/<target>/; the growing corpus in
# build-fuzz/fuzz-corpus/<target>/ (seeded from fuzz/corpus/<target>/).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${FUZZ_RUNS:-}
if [[ -n $runs ]]; then seconds=${FUZZ_SECONDS:-0}; else seconds=${FUZZ_SECONDS:-60}; fi
budget=(-max_total_time="$seconds")
if [[ -n $runs ]]; then budget+=(-runs="$runs"); fi
build=${FUZZ_BUILD_DIR:-build-fuzz}
jobs=${FUZZ_JOBS:-2}
targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then targets=(npy npz ply pcd bin feather kitti_log nuscenes_log av2_log torch_archive config); fi

generator=()
if [[ ! -f "$build/CMakeCache.txt" ]] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
CC=clang CXX=clang++ cmake -S . -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DSCENEFLOW_BUILD_FUZZERS=ON -DSCENEFLOW_BUILD_TESTS=OFF -DSCENEFLOW_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" --parallel "$jobs" --target "${targets[@]/#/fuzz_}"

summary=()
status=0
for target in "${targets[@]}"; do
  corpus="$build/fuzz-corpus/$target"
  artifacts="$build/fuzz-artifacts/$target"
  log="$build/fuzz-$target.log"
  mkdir -p "$corpus" "$artifacts"
  echo "== fuzz_$target: ${runs:-unlimited} executions, ${seconds}s (0: no limit)"
  start=$(date +%s)
  set +e
  "$build/fuzz/fuzz_$target" "$corpus" "fuzz/corpus/$target" "${budget[@]}" -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$artifacts/" >"$log" 2>&1
  rc=$?
  set -e
  wall=$(($(date +%s) - start))
  done_runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | awk '{print $2}')
  findings=$(find "$artifacts" -type f | wc -l)
  summary+=("$(printf '%-14s %12s %8s %10s %8s %9s %4s' "$target" "${done_runs:-?}" "$wall" "${rate:-?}" "${cov:-?}" \
    "$findings" "$rc")")
  if [[ $rc -ne 0 || $findings -ne 0 ]]; then
    status=1
    echo "   finding(s) in $artifacts (log: $log)"
    grep -m3 -E 'ERROR|SUMMARY|terminate|deadly' "$log" | sed 's/^/   /' || true
  fi
done

echo
printf '%-14s %12s %8s %10s %8s %9s %4s\n' target executions wall_s exec/s coverage findings rc
printf '%s\n' "${summary[@]}"
exit $status
