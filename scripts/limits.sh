#!/usr/bin/env bash
# Resource-limit cases: files that claim more than they hold, huge and degenerate clouds, NaN, empty files, a full
# disk. Each case runs one sceneflow command under /usr/bin/time and prints a row: exit code, the first line of
# its message, peak RSS, wall time, and for a flow it wrote whether every value is finite. Not part of CI; needs
# python3 (it writes the inputs) and, for the full-disk case, root (it mounts a 1 MiB tmpfs).
#
#   scripts/limits.sh                     every case, inputs and outputs under LIMITS_DIR (/tmp/sceneflow-limits)
#   LIMITS_MEMORY=1 scripts/limits.sh     also peak memory of infer on 20k to 1M points (network, ICP+clusters)
#
# SCENEFLOW (default build/apps/sceneflow/sceneflow) is the binary; each command runs with --threads 2 and is
# stopped after LIMITS_TIMEOUT seconds (default 300; rc 124 in the table).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
bin=$(realpath "${SCENEFLOW:-build/apps/sceneflow/sceneflow}")
dir=${LIMITS_DIR:-/tmp/sceneflow-limits}
model=$root/models/flownet3d-flying-small.pt
rm -rf "$dir"
mkdir -p "$dir"

# The inputs: binary PLY sweeps (frame 2 is frame 1 moved 0.3 m along x), and files whose headers lie.
python3 - "$dir" "${LIMITS_MEMORY:-0}" <<'PY'
import math, random, struct, sys
d = sys.argv[1]
def ply(path, pts):
    with open(path, "wb") as f:
        f.write(b"ply\nformat binary_little_endian 1.0\nelement vertex %d\n" % len(pts))
        f.write(b"property float x\nproperty float y\nproperty float z\nend_header\n")
        f.write(b"".join(struct.pack("<3f", *p) for p in pts))
def pair(name, pts, dx=0.3):
    ply(f"{d}/{name}1.ply", pts)
    ply(f"{d}/{name}2.ply", [(x + dx, y, z) for x, y, z in pts])
rng = random.Random(4)
def scene(n):  # a ground plane, walls and boxes within 60 m, like a sweep's surfaces
    pts = []
    for i in range(n):
        k = i % 3
        if k == 0: pts.append((rng.uniform(-60, 60), rng.uniform(-60, 60), -1.7))
        elif k == 1: pts.append((rng.choice((-20.0, 25.0)) , rng.uniform(-60, 60), rng.uniform(-1.7, 3)))
        else:
            cx, cy = 4.0 * (i % 29) - 56, 4.0 * ((i // 29) % 29) - 56
            pts.append((cx + rng.uniform(0, 2), cy + rng.uniform(0, 1.5), rng.uniform(-1.7, 0)))
    return pts
pair("big", scene(2_000_000))
if sys.argv[2] == "1":  # LIMITS_MEMORY: the sizes of the peak-memory fit
    for n in (20_000, 100_000, 500_000, 1_000_000): pair(f"mem{n}_", scene(n))
pair("identical", [(1.0, 2.0, 0.5)] * 5000)
pair("collinear", [(0.01 * i, 0.0, 0.0) for i in range(5000)])
pair("coplanar", [(rng.uniform(-30, 30), rng.uniform(-30, 30), 0.0) for _ in range(5000)])
pair("few", scene(10))
nan = scene(5000); nan[17] = (float("nan"), 0.0, 0.0); nan[99] = (float("inf"), 1.0, 2.0)
pair("nonfinite", nan)
open(f"{d}/empty.ply", "wb").close()
with open(f"{d}/claims.ply", "wb") as f:
    f.write(b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
            b"property float x\nproperty float y\nproperty float z\nend_header\n" + b"\0" * 120)
with open(f"{d}/claims.pcd", "wb") as f:
    f.write(b"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000000000000\nHEIGHT 1\n"
            b"VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1000000000000\nDATA binary\n" + b"\0" * 120)
header = "{'descr': '<f4', 'fortran_order': False, 'shape': (9000000000, 3), }"  # 108 GB of float32
header += " " * ((64 - (10 + len(header) + 1) % 64) % 64) + "\n"
with open(f"{d}/claims.npy", "wb") as f:
    f.write(b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header.encode() + b"\0" * 120)
PY

rows=()
# run NAME OUTPUT ARGS...: one case; OUTPUT is the .npy flow it should write ("-" for none).
run() {
  local name=$1 output=$2
  local log
  log=$dir/log-$(tr -c 'A-Za-z0-9\n' '_' <<<"$name")
  shift 2
  rm -f "$output"
  set +e
  /usr/bin/time -f "%M %e" -o "$log.time" timeout "${LIMITS_TIMEOUT:-300}" "$bin" --threads 2 --quiet "$@" \
    >"$log.out" 2>"$log.err"
  local rc=$?
  set -e
  local rss wall message finite="-"
  read -r rss wall < <(tail -1 "$log.time")
  message=$( (grep -v '^Command exited' "$log.err" || true) | head -1 | cut -c1-110)
  [[ -z $message ]] && message=$(head -1 "$log.out" | cut -c1-110)
  if [[ $output != - && -f $output ]]; then
    finite=$(python3 -c '
import struct, sys, math
b = open(sys.argv[1], "rb").read()
n = struct.unpack("<H", b[8:10])[0]
v = struct.unpack("<%df" % ((len(b) - 10 - n) // 4), b[10 + n:])
print("yes" if all(math.isfinite(x) for x in v) else "NO (%d non-finite)" % sum(not math.isfinite(x) for x in v))' "$output")
  fi
  rows+=("$(printf '%-28s | %3s | %7.0f | %6s | %-8s | %s' "$name" "$rc" "$((rss / 1024))" "$wall" "$finite" "$message")")
}

run "info: PLY claims 1e12 points" - info "$dir/claims.ply"
run "info: PCD claims 1e12 points" - info "$dir/claims.pcd"
run "info: .npy claims 108 GB" - info "$dir/claims.npy"
run "info: empty file" - info "$dir/empty.ply"
run "infer: PLY claims 1e12 points" "$dir/x.npy" infer "$dir/claims.ply" "$dir/big2.ply" -m "$model" -o "$dir/x.npy"
run "infer: 2M points, network" "$dir/big-net.npy" infer "$dir/big1.ply" "$dir/big2.ply" -m "$model" -o "$dir/big-net.npy"
run "infer: 2M points, ICP" "$dir/big-icp.npy" infer "$dir/big1.ply" "$dir/big2.ply" --ground ransac \
  --ego-motion icp -o "$dir/big-icp.npy"
run "infer: 2M points, ICP+clusters" "$dir/big-rigid.npy" infer "$dir/big1.ply" "$dir/big2.ply" --ground ransac \
  --ego-motion icp --refine clusters -o "$dir/big-rigid.npy"
for shape in identical collinear coplanar few; do
  run "infer: $shape, network" "$dir/$shape-net.npy" infer "$dir/${shape}1.ply" "$dir/${shape}2.ply" -m "$model" \
    -o "$dir/$shape-net.npy"
  run "infer: $shape, ICP+clusters" "$dir/$shape-rigid.npy" infer "$dir/${shape}1.ply" "$dir/${shape}2.ply" \
    --ego-motion icp --refine clusters -o "$dir/$shape-rigid.npy"
done
run "infer: NaN/Inf points" "$dir/nf.npy" infer "$dir/nonfinite1.ply" "$dir/nonfinite2.ply" -m "$model" -o "$dir/nf.npy"
run "infer: NaN/Inf, --drop-non-finite" "$dir/nf-drop.npy" infer "$dir/nonfinite1.ply" "$dir/nonfinite2.ply" -m "$model" \
  --drop-non-finite -o "$dir/nf-drop.npy"
run "infer: empty file" "$dir/e.npy" infer "$dir/empty.ply" "$dir/few2.ply" -m "$model" -o "$dir/e.npy"

# Peak memory against the number of points (LIMITS_MEMORY=1), for the formula in docs/reliability.md.
if [[ ${LIMITS_MEMORY:-0} == 1 ]]; then
  for n in 20000 100000 500000 1000000; do
    run "memory: $n points, network" "$dir/m.npy" infer "$dir/mem${n}_1.ply" "$dir/mem${n}_2.ply" -m "$model" \
      -o "$dir/m.npy"
    run "memory: $n points, ICP+clusters" "$dir/m.npy" infer "$dir/mem${n}_1.ply" "$dir/mem${n}_2.ply" \
      --ground ransac --ego-motion icp --refine clusters -o "$dir/m.npy"
  done
fi

# A full disk: a 1 MiB tmpfs holding an earlier result; a bigger output must fail cleanly and leave it intact.
if [[ $(id -u) -eq 0 ]] && mkdir -p "$dir/full" && mount -t tmpfs -o size=1m tmpfs "$dir/full" 2>/dev/null; then
  "$bin" --threads 2 --quiet infer "$dir/few1.ply" "$dir/few2.ply" -m "$model" -o "$dir/full/earlier.npy"
  dd if=/dev/zero of="$dir/full/filler" bs=4k 2>/dev/null || true  # until the disk is full
  before=$(sha256sum "$dir/full/earlier.npy")
  run "infer: output on a full disk" - infer "$dir/coplanar1.ply" "$dir/coplanar2.ply" -m "$model" \
    -o "$dir/full/earlier.npy"
  run "simulate: onto a full disk" - simulate --preset kitti-like --train 3 --test 0 --seed 1 --out "$dir/full/sim"
  after=$(sha256sum "$dir/full/earlier.npy")
  leftovers=$(find "$dir/full" -name '*.tmp*' | wc -l)
  rows+=("$(printf '%-28s | %s' "full disk: earlier output" \
    "$([[ $before == "$after" ]] && echo intact || echo CHANGED); $leftovers temporary files left")")
  umount "$dir/full"
fi

echo
printf '%-28s | %3s | %7s | %6s | %-8s | %s\n' case rc "RSS MB" "wall s" finite "message (first line)"
printf '%s\n' "${rows[@]}"
