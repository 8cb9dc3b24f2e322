#!/usr/bin/env bash
# Times the README's two quick-start commands, one after the other, in one freshly bootstrapped
# Debian 12 root (../shared/tools/fresh-machine.sh: empty cargo home, so downloads and every crate's
# compilation count), at the committed HEAD. Prints each command's exit code and seconds, cargo's
# own "Finished" lines (a second clock) and the test summary. Run it on an otherwise idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
fresh=../shared/tools/fresh-machine.sh
[ -x "$fresh" ] || { echo "time-quick-start: $fresh not found (it comes with the course's shared folder)" >&2; exit 1; }
"$fresh" setup >/dev/null
"$fresh" run '
git log -1 --format="commit %h %s"
s=$SECONDS
{ scripts/setup-debian.sh && cargo run --release --no-default-features; } > /tmp/first.log 2>&1
echo "first command: exit $?, $((SECONDS - s)) s"
s=$SECONDS
cargo test --release > /tmp/second.log 2>&1
echo "second command: exit $?, $((SECONDS - s)) s"
grep -h "Finished" /tmp/first.log /tmp/second.log
grep "test result" /tmp/second.log
echo "crates compiled by the second command: $(grep -c Compiling /tmp/second.log)"
grep Compiling /tmp/second.log | sed "s/^ *Compiling /  /"
'
