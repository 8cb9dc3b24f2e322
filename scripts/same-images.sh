#!/bin/sh
# Renders a fixed set of frames with two reflector binaries and fails unless every pair of PNGs
# is byte-identical: the check that a refactoring changed no pixel, on either backend.
#   scripts/same-images.sh OLD_REFLECTOR NEW_REFLECTOR
# Each frame: every stage, both methods (sharp and rough), a scaled reflection texture, MSAA 1
# and 4, several mirrors at depth 4 and in stage 3, mirrors seen from behind, directly and in a
# mirror; Vulkan and wgpu.
set -eu
old=$1
new=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
frames="--stage 1
--stage 2
--stage 3
--stage 4
--stage 4 --msaa 1
--stage 4 --time 1.4 --clip clip-distance
--stage 4 --method texture
--stage 4 --method texture --reflection-scale 0.5 --msaa 1
--stage 4 --method texture --roughness 0.3
--stage 4 --method texture --roughness 0.6 --reflection-scale 0.75
--stage 4 --scene assets/scenes/facing-mirrors.toml --depth 4
--stage 4 --scene assets/scenes/floor-and-wall.toml --depth 3
--stage 4 --scene assets/scenes/mixed.toml --depth 2
--stage 4 --eye 0,-1.6,1 --look-at 0,-1,-3
--stage 4 --scene tests/scenes/back-in-floor.toml --depth 2
--stage 3 --scene assets/scenes/floor-and-wall.toml
--stage 3 --teapots 40 --lod auto"
for backend in vulkan wgpu; do
  echo "$frames" | while read -r flags; do
    [ "$backend" = wgpu ] && case $flags in *clip-distance*) continue ;; esac
    # shellcheck disable=SC2086
    "$old" render --backend "$backend" $flags --out "$dir/old.png" >/dev/null 2>"$dir/err" || { cat "$dir/err"; echo x >>"$dir/failures"; continue; }
    # shellcheck disable=SC2086
    "$new" render --backend "$backend" $flags --out "$dir/new.png" >/dev/null 2>"$dir/err" || { cat "$dir/err"; echo x >>"$dir/failures"; continue; }
    if cmp -s "$dir/old.png" "$dir/new.png"; then
      echo "same     $backend $flags"
    else
      echo "DIFFERS  $backend $flags"
      echo x >>"$dir/failures"
    fi
  done
done
if [ -s "$dir/failures" ]; then
  echo "$(wc -l <"$dir/failures") frame(s) differ"
  exit 1
fi
echo "every frame byte-identical"
