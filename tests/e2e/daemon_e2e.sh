#!/usr/bin/env bash
# End to end: a recorded synthetic scene (3 people, 15 s, QVGA, seed 7) through the real daemon,
# read by a real WebSocket client (node + the `ws` package, Debian node-ws), the REST API, and a
# Standard Webhooks receiver on loopback that is down at first and comes back. What is checked,
# and with which tolerance, is at the top of daemon_e2e.js. Skipped (77) without node, node-ws,
# or the actiond and actiond-synth programs in the build folder.
set -euo pipefail
build_dir=$1
source_dir=$2
command -v node >/dev/null 2>&1 || { echo "node not found: skipped"; exit 77; }
export NODE_PATH="${NODE_PATH:-}:/usr/share/nodejs:/usr/lib/nodejs"
node -e "require('ws')" 2>/dev/null || { echo "node's ws package not found (apt-get install node-ws): skipped"; exit 77; }
for p in actiond actiond-synth; do
  [ -x "$build_dir/$p" ] || { echo "$build_dir/$p not built: skipped"; exit 77; }
done
# The recording is deterministic: made once per build folder, then reused.
data="$build_dir/e2e-data/scene-p3-15s-seed7-qvga"
if [ ! -f "$data/scene.rgbd" ]; then
  rm -rf "$data.partial"
  "$build_dir/actiond-synth" scene --people 3 --seconds 15 --seed 7 --size 320x240 --no-flow-truth \
    --out "$data.partial/scene.rgbd" >/dev/null
  rm -rf "$data"
  mv "$data.partial" "$data"
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
timeout 240 node "$source_dir/tests/e2e/daemon_e2e.js" "$build_dir/actiond" "$data" "$tmp"
