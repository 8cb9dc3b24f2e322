#!/usr/bin/env bash
# Renders the README's figures of the options beyond the seed's look (texture filtering,
# Fresnel weighting, the texture method, rough reflections) into docs/figures/look/, each with the command the README gives beside it.
# Run from the repository root after `cargo build --release`.
set -euo pipefail
r=${REFLECTOR:-target/release/reflector}
out=docs/figures/look
mkdir -p "$out"
# The seed's view: its look (bilinear, constant alpha) and the default (anisotropic).
"$r" render --texture-filter bilinear --out "$out/seed.png"
"$r" render --out "$out/default.png"
"$r" render --fresnel --out "$out/fresnel.png"
# A grazing view of the ground, where the filters differ.
grazing=(--eye 0,-0.7,0 --look-at 0,-1,-3 --alpha 1)
for filter in bilinear trilinear anisotropic; do
  "$r" render "${grazing[@]}" --texture-filter "$filter" --out "$out/grazing-$filter.png"
done
# The texture method at full and at a quarter scale.
"$r" render --method texture --out "$out/texture-1.png"
"$r" render --method texture --reflection-scale 0.25 --out "$out/texture-0.25.png"
# Rough reflections: the seed's view, and the pillar standing on a pure mirror beside the
# reference's traced lobe.
"$r" render --method texture --roughness 0.5 --out "$out/rough-0.5.png"
"$r" render --method texture --roughness 1 --out "$out/rough-1.png"
pillar=(--scene assets/scenes/pillar.toml --method texture)
"$r" render "${pillar[@]}" --out "$out/pillar-0.png"
"$r" render "${pillar[@]}" --roughness 0.5 --out "$out/pillar-0.5.png"
"$r" render "${pillar[@]}" --roughness 0.5 --backend reference --spp 256 --out "$out/pillar-0.5-reference.png"
