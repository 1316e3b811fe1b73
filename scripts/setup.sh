#!/usr/bin/env bash
# Installs every Debian package LiDAR-HMR Studio needs to build, test and run.
# Idempotent: packages already present are not reinstalled, and apt-get update runs
# only when something is missing.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git clang-format
  clang-14 libclang-rt-14-dev
  # engine
  libeigen3-dev libzip-dev zlib1g-dev nlohmann-json3-dev libcli11-dev libspdlog-dev
  libfmt-dev libceres-dev libembree-dev libnanoflann-dev libpcl-dev
  libtorch-dev libgloo-dev libopenblas0-openmp libtcmalloc-minimal4 libgoogle-perftools-dev
  # scale-out: Slurm's self-test (scripts/slurm/selftest.sh) and GNU parallel
  slurm-wlm munge parallel
  # studio and viewers
  qtbase5-dev libvtk9-dev libvtk9-qt-dev libimgui-dev libglfw3-dev
  libosmesa6-dev libegl-dev libegl-mesa0 libgl1-mesa-dri libpng-dev
  # tests
  libgtest-dev libgmock-dev libbenchmark-dev xvfb xauth
  # measurement scripts (scripts/sequences.sh pools result summaries)
  jq
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
$SUDO apt-get update -q
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "setup: done"
