#!/usr/bin/env bash
# Every route of docs/openapi.json called on the real daemon, the answers validated against the
# document's schemas (openapi.js says what is checked). The daemon plays a short synthetic
# recording paced (10 s, 3 people, QVGA, seed 5: the same one webview.sh uses, made once per build
# folder). Skipped (77) without node, node-ws, or the actiond and actiond-synth programs.
set -euo pipefail
build_dir=$1
source_dir=$2
command -v node >/dev/null 2>&1 || { echo "node not found: skipped"; exit 77; }
export NODE_PATH="${NODE_PATH:-}:/usr/share/nodejs:/usr/lib/nodejs"
node -e "require('ws')" 2>/dev/null || { echo "node's ws package not found (apt-get install node-ws): skipped"; exit 77; }
for p in actiond actiond-synth; do
  [ -x "$build_dir/$p" ] || { echo "$build_dir/$p not built: skipped"; exit 77; }
done
scene=$("$source_dir/tests/e2e/lib/scene.sh" "$build_dir")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
timeout 300 node "$source_dir/tests/e2e/openapi.js" "$build_dir/actiond" "$scene" "$tmp" "$source_dir"
