#!/usr/bin/env bash
# Installs every Debian 12 package scenelabel needs. Idempotent and non-interactive: packages that
# are already installed are skipped, and apt runs only when something is missing.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libopen3d-dev libopencv-dev libembree-dev libtbb-dev libeigen3-dev
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev ffmpeg
  nlohmann-json3-dev libcli11-dev libgtest-dev googletest
  libceres-dev libpng-dev libglfw3-dev libimgui-dev libstb-dev libgl-dev
  libgl1-mesa-dri libglx-mesa0 xvfb xauth xdotool clang-format clang-tidy clang libclang-rt-14-dev python3 time bc
  libssl-dev slurm-wlm munge
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
