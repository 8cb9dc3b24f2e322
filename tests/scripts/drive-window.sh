#!/bin/sh
# Drives the demo with real X input (xdotool, through the XTEST extension) inside an X server
# started by xvfb-run: `xvfb-run --server-num=N tests/scripts/drive-window.sh REFLECTOR OUT ERR CODE
# [FLAG...]` (the flags go to `reflector window`, e.g. `--backend wgpu`). The
# window gets the keys 2, h, Up, Up and plus, a left-button drag of +100 px to the right, two wheel clicks up,
# Space, a resize to 500x300 and Escape, in that order; the demo's stdout goes to OUT, stderr to
# ERR and its exit code to CODE (xvfb-run may replace the exit status when its cleanup races).
set -u
reflector=$1
out=$2
err=$3
code=$4
shift 4
"$reflector" window --paused --report-view --size 640x400 --validation "$@" >"$out" 2>"$err" &
pid=$!
wid=""
for _ in $(seq 1200); do
  wid=$(xdotool search --name '^planar-reflector$' 2>/dev/null | head -n 1)
  [ -n "$wid" ] && break
  sleep 0.1
done
if [ -z "$wid" ]; then
  echo "drive-window: the demo's window did not appear in 120 s" >>"$err"
  kill "$pid" 2>/dev/null
  echo "no window" >"$code"
  exit 1
fi
# Let the first frames present before anything is sent.
sleep 1
xdotool windowfocus --sync "$wid"
# A pause after each key, as a person types: xdotool's press and release are otherwise
# microseconds apart, and a frame that is slow to come (a loaded machine) gets both together.
xdotool key 2
sleep 0.3
xdotool key h
sleep 0.3
xdotool key Up
sleep 0.3
xdotool key Up
sleep 0.3
xdotool key plus
sleep 0.3
xdotool mousemove --window "$wid" 500 200
sleep 0.2
xdotool mousedown 1
for x in 520 540 560 580 600; do
  xdotool mousemove --window "$wid" "$x" 200
  sleep 0.05
done
xdotool mouseup 1
xdotool click 4
sleep 0.2
xdotool click 4
sleep 0.2
xdotool key space
sleep 0.3
xdotool windowsize "$wid" 500 300
# The resize takes effect at the next frame.
sleep 2
xdotool key Escape
wait "$pid"
status=$?
echo "$status" >"$code"
exit "$status"
