#!/usr/bin/env bash
# Installs every Debian package that sceneflow's build, tests and tools need.
# Idempotent and non-interactive: packages already present are left alone,
# and apt is not touched at all when nothing is missing.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libtorch-dev               # LibTorch 1.13 (CPU), with oneDNN
  libopenblas0-pthread       # a fast BLAS instead of the reference one
  libeigen3-dev libnanoflann-dev
  libcli11-dev nlohmann-json3-dev libfmt-dev
  libzip-dev zlib1g-dev
  libflatbuffers-dev liblz4-dev libzstd-dev   # Arrow IPC (Feather) reader
  libcairo2-dev libpng-dev fonts-dejavu-core
  libgtest-dev libgmock-dev libbenchmark-dev
)
if [[ "${SCENEFLOW_WITH_FUZZERS:-0}" == 1 ]]; then
  packages+=(clang libclang-rt-dev)
fi

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Status}' "$p" 2>/dev/null || true)
  [[ "$status" == installed ]] || missing+=("$p")
done

if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

sudo=()
if [[ $(id -u) -ne 0 ]]; then sudo=(sudo); fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
