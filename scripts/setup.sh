#!/usr/bin/env bash
# Installs every Debian package that sceneflow's build, tests and tools need, then the viewer's JavaScript
# dependencies (three.js, puppeteer-core) from package-lock.json into node_modules/.
# Idempotent and non-interactive: packages already present are left alone, apt is not touched at all when nothing
# is missing, and npm only runs when node_modules does not match the lock file. One line per step; apt's and npm's
# own output goes to a log ($SCENEFLOW_SETUP_LOG, default: a temporary file), shown only when a step fails.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config git
  libtorch-dev               # LibTorch 1.13 (CPU), with oneDNN
  libopenblas0-pthread       # a fast BLAS instead of the reference one
  libeigen3-dev libnanoflann-dev
  libcli11-dev nlohmann-json3-dev libfmt-dev
  libzip-dev zlib1g-dev
  libgloo-dev                # headers of c10d's Gloo process group (data-parallel training)
  libflatbuffers-dev liblz4-dev libzstd-dev   # Arrow IPC (Feather) reader
  libcairo2-dev libpng-dev fonts-dejavu-core
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-dev pybind11-dev python3-pybind11 python3-numpy python3-pytest   # the Python module and its tests
  chromium                   # the viewer's browser test (headless)
)
if [[ "${SCENEFLOW_WITH_FUZZERS:-0}" == 1 ]]; then
  packages+=(clang libclang-rt-dev)
fi
# node and npm from Debian unless some node is installed already.
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  packages+=(nodejs npm)
fi

log=${SCENEFLOW_SETUP_LOG:-$(mktemp -t sceneflow-setup.XXXXXX.log)}
step() {
  local what=$1
  shift
  if ! "$@" >>"$log" 2>&1; then
    echo "setup: $what: FAILED; its output:" >&2
    tail -n 40 "$log" >&2
    exit 1
  fi
}

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  [[ "$status" == installed ]] || missing+=("$p")
done

if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} Debian packages present"
else
  sudo=()
  if [[ $(id -u) -ne 0 ]]; then sudo=(sudo); fi
  export DEBIAN_FRONTEND=noninteractive
  echo "setup: apt-get update"
  step "apt-get update" "${sudo[@]}" apt-get update -qq
  echo "setup: installing ${#missing[@]} Debian packages: ${missing[*]}"
  step "apt-get install" "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# npm ci writes node_modules/.package-lock.json; when it equals package-lock.json the tree is what the lock says.
if [[ -f node_modules/.package-lock.json ]] && node -e '
    const fs = require("fs");
    const want = JSON.parse(fs.readFileSync("package-lock.json")).packages;
    const have = JSON.parse(fs.readFileSync("node_modules/.package-lock.json")).packages;
    for (const [path, p] of Object.entries(want)) {
      if (path && (!have[path] || have[path].version !== p.version)) process.exit(1);
    }' 2>/dev/null; then
  echo "setup: node_modules up to date ($(node -p 'require("./node_modules/three/package.json").version' 2>/dev/null | sed 's/^/three /'))"
else
  echo "setup: npm ci (three.js, puppeteer-core; no browser download)"
  PUPPETEER_SKIP_DOWNLOAD=1 step "npm ci" npm ci --no-audit --no-fund --loglevel=error
fi
echo "setup: done"
