#!/usr/bin/env bash
# Prints the path of the web view tests' recording (3 people, 10 s, seed 5, QVGA), made once per
# build folder (openapi.sh and webview.sh share it; made in a temporary name, then moved, so two
# tests starting at once never read a half-written file).
set -euo pipefail
build_dir=$1
data="$build_dir/e2e-data/scene-p3-10s-seed5-qvga"
if [ ! -f "$data/scene.rgbd" ]; then
  part="$data.partial.$$"
  rm -rf "$part"
  "$build_dir/actiond-synth" scene --people 3 --seconds 10 --seed 5 --size 320x240 --no-flow-truth \
    --out "$part/scene.rgbd" >/dev/null
  mkdir -p "$(dirname "$data")"
  mv -T "$part" "$data" 2>/dev/null || rm -rf "$part"  # another test made it first
fi
echo "$data/scene.rgbd"
