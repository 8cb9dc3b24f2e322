#!/usr/bin/env bash
# On the device machine (NVIDIA driver, no Vulkan loader, no registries), from the repository
# root, with .gl (the loader and glvnd debs) and .dev (a stripped release `reflector`) carried:
# scripts/gpu-check-prepare.sh makes both here. Leaves its files in $OUT.
#   PART=frame (default): device info, renders, both comparisons (the stencil method, the
#   texture method sharp and rough), the scale benchmark.
#   PART=sweep: the speed-against-error sweep (`reflector bench`), into $OUT/sweep.
set -uo pipefail
# shellcheck source=scripts/gpu-setup.sh
source scripts/gpu-setup.sh release
nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
nproc
case "${PART:-frame}" in
  frame)
    .dev/reflector info
    .dev/reflector render --validation --out "$OUT/nv-stage4.png" --time 1.4
    .dev/reflector render --validation --teapots 1000 --out "$OUT/nv-1000.png" --time 1.4
    .dev/reflector compare --validation --frames 50 | tail -4
    .dev/reflector compare --against reference --validation --frames 100
    .dev/reflector compare --against reference --validation --frames 100 --method texture
    .dev/reflector compare --against reference --validation --frames 100 --method texture --roughness 0.5
    .dev/reflector render --validation --method texture --roughness 0.5 --out "$OUT/nv-rough.png"
    .dev/reflector bench --scale --out "$OUT" ${BENCH_FLAGS:-}
    ;;
  sweep)
    .dev/reflector bench --out "$OUT/sweep" ${BENCH_FLAGS:-}
    ;;
esac
