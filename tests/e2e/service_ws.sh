#!/usr/bin/env bash
# A real WebSocket client (node + the `ws` package, Debian node-ws) against a server that
# publishes synthetic events (`actiond-bench service serve`), on 127.0.0.1 with an ephemeral
# port. Skipped (77) without node, node-ws or the bench program.
set -euo pipefail
build_dir=$1
source_dir=$2
bench="$build_dir/actiond-bench"
command -v node >/dev/null 2>&1 || { echo "node not found: skipped"; exit 77; }
export NODE_PATH="${NODE_PATH:-}:/usr/share/nodejs:/usr/lib/nodejs"
node -e "require('ws')" 2>/dev/null || { echo "node's ws package not found (apt-get install node-ws): skipped"; exit 77; }
[ -x "$bench" ] || { echo "$bench not built: skipped"; exit 77; }
tmp=$(mktemp -d)
"$bench" service serve --seconds 20 --events-per-s 60 > "$tmp/out" 2> "$tmp/err" &
server=$!
trap 'kill $server 2>/dev/null || true; wait $server 2>/dev/null || true; rm -rf "$tmp"' EXIT
for _ in $(seq 100); do grep -q '^port ' "$tmp/out" 2>/dev/null && break; sleep 0.1; done
port=$(sed -n 's/^port //p' "$tmp/out")
[ -n "$port" ] || { echo "the server did not start:"; cat "$tmp/err"; exit 1; }
timeout 30 node "$source_dir/tests/e2e/service_ws.js" "$port"
