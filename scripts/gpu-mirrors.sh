#!/usr/bin/env bash
# On the device machine, from the repository root, with .gl (gpu-check-prepare.sh) and .dev
# carried: .dev/reflector (a stripped release build) and .dev/suite (the stripped release
# integration-test binary; gpu-check-prepare.sh makes both). Runs the
# mirror tests and the hard cases on the NVIDIA driver, renders the shipped
# scenes of several mirrors, compares them with the reference and measures the cost per level
# (`bench --levels`), leaving the files in $OUT.
set -uo pipefail
# shellcheck source=scripts/gpu-setup.sh
source scripts/gpu-setup.sh release
# Each test of a module in a process of its own, so that one test's failure or hang leaves the
# others' figures in the log. Appends each test's exit code to $2.
each_test() {
  .dev/suite "$1" --list 2>/dev/null | sed -n 's/: test$//p' | while read -r name; do
    timeout 200 .dev/suite "$name" --exact --test-threads 1 --nocapture
    echo $? >> "$2"
  done
}
{
  .dev/reflector info
  echo "== tests/mirrors.rs"
  each_test mirrors:: "$OUT/mirrors-tests.rc" > "$OUT/mirrors-tests.log" 2>&1
  grep -E '^test |panicked|test result|FLIP|wrong|differ|level' "$OUT/mirrors-tests.log"
  echo "== tests/hard_cases.rs"
  each_test hard_cases:: "$OUT/mirrors-tests.rc" > "$OUT/hard-cases.log" 2>&1
  grep -E '^test |panicked|test result|FLIP' "$OUT/hard-cases.log" | grep -v ' 0 px off'
  echo "far mirrors: $(grep -c ' 0 px off' "$OUT/hard-cases.log") of $(grep -c 'px off' "$OUT/hard-cases.log") comparisons with 0 pixels off"
  for s in wall-mirror:1 facing-mirrors:4 floor-and-wall:2; do
    name=${s%:*}; depth=${s#*:}
    .dev/reflector render --validation --scene "assets/scenes/$name.toml" --depth "$depth" \
      --time 1.2 --out "$OUT/nv-$name.png"
    .dev/reflector compare --against reference --scene "assets/scenes/$name.toml" \
      --depth "$depth" --time 1.2 --frames 50
  done
} > "$OUT/gpu-mirrors.log" 2>&1
.dev/reflector bench --levels --out "$OUT" >> "$OUT/gpu-mirrors.log" 2>&1
bench=$?
tail -40 "$OUT/gpu-mirrors.log"
# Fails where the mirror tests or the benchmark did (the renders and comparisons are in the log).
tests=$(sort -u "$OUT/mirrors-tests.rc" | paste -sd, -)
echo "mirror tests: exit $tests; bench --levels: exit $bench"
[ "$tests" = 0 ] && [ "$bench" = 0 ]
