#!/usr/bin/env bash
# On the device machine, from the repository root, with .gl and .dev carried (see
# gpu-check-prepare.sh): unpack the loader, run the GPU tests and the measurements on the NVIDIA
# driver, and leave renders and tables in $OUT.
set -uo pipefail
# shellcheck source=scripts/gpu-setup.sh
source scripts/gpu-setup.sh release
.dev/reflector info
for t in properties golden cli backends hard_cases oblique_properties; do
  echo "== $t"
  timeout 150 .dev/suite "$t::" --test-threads 1 2>&1 | grep -E '^test |panicked|test result|FLIP|rror'
done
for s in 1 2 3 4; do
  t=1.4; [ "$s" = 4 ] && t=0.25
  .dev/reflector render --validation --out "$OUT/nv-stage$s.png" --stage "$s" --time "$t"
done
.dev/reflector compare --validation --frames 50
.dev/reflector compare --frames 200 --json
.dev/reflector precision --out "$OUT/precision-nv.md"
cp target/tmp/test-output/*.png "$OUT/" 2>/dev/null || true
