#!/usr/bin/env bash
# The web view in headless Chromium (Debian's /usr/bin/chromium, driven by playwright-core from
# npm, installed with `npm ci` from tests/browser/package-lock.json into BUILD/tests/browser):
# webview.js says what is checked. Saves BUILD/webview.png. Skipped (77) only when chromium,
# node, node-ws or playwright-core cannot be had, or the programs are not built.
set -euo pipefail
build_dir=$(realpath "$1")
source_dir=$(realpath "$2")
skip() { echo "$*: skipped"; exit 77; }
[ -x /usr/bin/chromium ] || skip "/usr/bin/chromium not found (apt-get install chromium)"
command -v node >/dev/null 2>&1 || skip "node not found"
export NODE_PATH="${NODE_PATH:-}:/usr/share/nodejs:/usr/lib/nodejs"
node -e "require('ws')" 2>/dev/null || skip "node's ws package not found (apt-get install node-ws)"
for p in actiond actiond-synth; do [ -x "$build_dir/$p" ] || skip "$build_dir/$p not built"; done
pw="$build_dir/tests/browser"
if ! cmp -s "$source_dir/tests/browser/package-lock.json" "$pw/package-lock.json" || [ ! -d "$pw/node_modules/playwright-core" ]; then
  command -v npm >/dev/null 2>&1 || skip "npm not found"
  mkdir -p "$pw"
  cp "$source_dir/tests/browser/package.json" "$source_dir/tests/browser/package-lock.json" "$pw/"
  (cd "$pw" && npm ci --no-audit --no-fund >npm.log 2>&1) || skip "npm ci of playwright-core failed: $(tail -3 "$pw/npm.log")"
fi
scene=$("$source_dir/tests/e2e/lib/scene.sh" "$build_dir")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
timeout 300 node "$source_dir/tests/e2e/webview.js" "$pw" "$build_dir/actiond" "$scene" "$tmp" "$build_dir/webview.png"
