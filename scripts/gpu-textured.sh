#!/usr/bin/env bash
# On the device machine, from the repository root, with .gl (gpu-check-prepare.sh) and .dev
# carried: .dev/reflector (a stripped release build) and .dev/suite (the stripped release
# integration-test binary; gpu-check-prepare.sh makes both). Issue 23 on the NVIDIA driver: the
# texture method at every mirror and depth against the stencil method and between backends
# (tests/textured_mirrors.rs), the rough shipped scenes against the reference, and the cost of a
# rough level against a sharp one (`bench --levels`), leaving the files in $OUT.
set -uo pipefail
# shellcheck source=scripts/gpu-setup.sh
source scripts/gpu-setup.sh release
{
  .dev/reflector info
  echo "== tests/textured_mirrors.rs"
  timeout 200 .dev/suite textured_mirrors:: --test-threads 1 --nocapture \
    > "$OUT/textured-tests.log" 2>&1
  echo $? > "$OUT/textured-tests.rc"
  grep -E '^test |panicked|test result|FLIP|differ' "$OUT/textured-tests.log"
  for s in rough-floor-sharp-wall:3 rough-facing-mirrors:3; do
    name=${s%:*}; depth=${s#*:}
    .dev/reflector render --validation --scene "assets/scenes/$name.toml" --depth "$depth" \
      --out "$OUT/nv-$name.png"
    .dev/reflector compare --against reference --scene "assets/scenes/$name.toml" \
      --depth "$depth" --spp 256 --frames 50
  done
} > "$OUT/gpu-textured.log" 2>&1
.dev/reflector bench --levels --out "$OUT" >> "$OUT/gpu-textured.log" 2>&1
bench=$?
tail -60 "$OUT/gpu-textured.log"
tests=$(cat "$OUT/textured-tests.rc")
echo "textured tests: exit $tests; bench --levels: exit $bench"
[ "$tests" = 0 ] && [ "$bench" = 0 ]
