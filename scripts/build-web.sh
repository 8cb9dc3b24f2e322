#!/usr/bin/env bash
# Builds the web page (web/: the wgpu backend on the browser's WebGPU) into target/web/:
# index.html, the wasm-bindgen glue and the module itself, base64 in wasm-data.js, because a
# file:// page can fetch nothing. Installs the wasm32 target and wasm-bindgen's CLI (the version
# Cargo.lock holds) where they are missing. Open target/web/index.html in a browser with WebGPU.
set -euo pipefail
cd "$(dirname "$0")/.."
if command -v rustup >/dev/null; then
  rustup target add wasm32-unknown-unknown >/dev/null 2>&1 ||
    { echo "build-web: rustup cannot add the wasm32-unknown-unknown target" >&2; exit 1; }
fi
version=$(grep -A1 '^name = "wasm-bindgen"$' Cargo.lock | sed -n 's/^version = "\(.*\)"$/\1/p')
if ! wasm-bindgen --version 2>/dev/null | grep -qx "wasm-bindgen $version"; then
  echo "build-web: installing wasm-bindgen-cli $version (a few minutes, once)" >&2
  cargo install wasm-bindgen-cli --version "=$version"
fi
cargo build --locked --release -p planar-reflector-web --target wasm32-unknown-unknown
out=target/web
rm -rf "$out.tmp" && mkdir -p "$out.tmp"
wasm-bindgen --target no-modules --no-typescript --out-dir "$out.tmp" \
  target/wasm32-unknown-unknown/release/planar_reflector_web.wasm
{
  printf 'const PLANAR_REFLECTOR_WASM = "'
  base64 -w0 "$out.tmp/planar_reflector_web_bg.wasm"
  printf '";\n'
} > "$out.tmp/wasm-data.js"
rm "$out.tmp/planar_reflector_web_bg.wasm"
cp web/index.html "$out.tmp/"
rm -rf "$out" && mv "$out.tmp" "$out"
echo "build-web: open file://$PWD/$out/index.html (Chromium: --enable-unsafe-webgpu)"
