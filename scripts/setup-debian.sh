#!/usr/bin/env bash
# Installs what a fresh Debian 12 machine lacks to build, run and test planar-reflector:
# Mesa's lavapipe (a conformant CPU Vulkan driver) and the loader, the Khronos validation layers,
# cmake and ninja for building shaderc from source, and Xvfb for the window tests.
set -euo pipefail

packages=(
  mesa-vulkan-drivers libvulkan1 vulkan-validationlayers vulkan-tools
  cmake ninja-build python3 g++ pkg-config
  xvfb
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
if ! command -v cargo >/dev/null; then
  echo "setup: cargo is missing; install a Rust toolchain of 1.85 or later (rustup) and rerun" >&2
  exit 1
fi
echo "setup: system packages present; $(cargo --version)"
