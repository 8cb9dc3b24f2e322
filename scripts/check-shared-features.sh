#!/usr/bin/env bash
# Fails where a dependency gets other features in the quick start's first build (the demo,
# `--no-default-features`) than in its second (`cargo test --release`, default features and the
# dev-dependencies). Cargo builds such a crate twice, and every crate above it, which on a fresh
# machine costs minutes; Cargo.toml names the features both builds must share.
set -euo pipefail
cd "$(dirname "$0")/.."
features() {
  cargo tree --locked -e features,normal,build "$@" --prefix none -f '{p} {f}' \
    --target x86_64-unknown-linux-gnu | sed 's/ (\*)//; s/ (proc-macro)//' | sort -u
}
features --no-default-features > "${TMPDIR:-/tmp}/features-demo.txt"
features -e dev > "${TMPDIR:-/tmp}/features-test.txt"
python3 - "${TMPDIR:-/tmp}/features-demo.txt" "${TMPDIR:-/tmp}/features-test.txt" <<'PY'
import sys
def load(path):
    crates = {}
    for line in open(path):
        name, version, *rest = line.split() + [""]
        if version.startswith("v"):
            crates[f"{name} {version}"] = " ".join(r for r in rest if r and not r.startswith("("))
    return crates
demo, test = load(sys.argv[1]), load(sys.argv[2])
differ = [f"{k}: demo [{demo[k]}], tests [{test[k]}]" for k in demo
          if k in test and demo[k] != test[k] and not k.startswith("planar-reflector ")]
for line in differ:
    print("features differ:", line)
if differ:
    sys.exit("name the tests' features in Cargo.toml so that both builds share these crates")
print(f"{len(demo)} crates of the demo build have the same features in the test build")
PY
