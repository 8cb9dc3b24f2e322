#!/usr/bin/env bash
# Installs what a fresh Debian 12 machine lacks to build, run and test planar-reflector:
# Mesa's lavapipe (a conformant CPU Vulkan driver) and the loader, the Khronos validation layers,
# Debian's shaderc with the glslang and SPIRV-Tools archives it links against (so `build.rs` needs
# no 7-minute source build of shaderc), Xvfb with xauth, which xvfb-run needs, and xdotool, which
# sends real X input, for the window tests, the X libraries winit opens at run time (a desktop
# has them; a server does not), and Chromium, whose headless WebGPU runs the web page's tests.
# Run as root or with sudo; safe to run again.
set -euo pipefail

packages=(
  mesa-vulkan-drivers libvulkan1 vulkan-validationlayers vulkan-tools
  libshaderc-dev glslang-dev spirv-tools
  g++ pkg-config
  xvfb xauth xdotool
  libx11-6 libx11-xcb1 libxcursor1 libxrandr2 libxi6 libxkbcommon0 libxkbcommon-x11-0
  chromium
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  echo "setup: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
for program in xvfb-run xauth Xvfb xdotool pkg-config c++ chromium; do
  if ! command -v "$program" >/dev/null; then
    echo "setup: $program is still missing after the install" >&2
    exit 1
  fi
done
if ! command -v cargo >/dev/null; then
  echo "setup: cargo is missing; install a Rust toolchain of 1.85 or later (rustup) and rerun" >&2
  exit 1
fi
echo "setup: system packages present; $(cargo --version)"
