#!/usr/bin/env bash
# systemd-analyze verify on an instance of systemd/actiond@.service (one unit per camera), and
# what the instance name must reach: the config file, the camera name and the state directory.
# Skipped (77) without systemd-analyze.
set -euo pipefail
build_dir=$1
source_dir=$2
command -v systemd-analyze >/dev/null 2>&1 || { echo "systemd-analyze not found: skipped"; exit 77; }
unit="$source_dir/systemd/actiond@.service"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
exe="$build_dir/actiond"
[ -x "$exe" ] || exe=/bin/true
sed "s|/usr/local/bin/actiond|$exe|" "$unit" >"$tmp/actiond@.service"
ln -s actiond@.service "$tmp/actiond@hall-1.service"
out=$(systemd-analyze verify --man=no "$tmp/actiond@hall-1.service" 2>&1) || { echo "$out"; exit 1; }
bad=$(printf '%s\n' "$out" | grep -i "actiond@" | grep -viE "user|group|not executable|No such file" || true)
if [ -n "$bad" ]; then echo "$bad"; exit 1; fi
grep -q '^ExecStart=/usr/local/bin/actiond --config /etc/actiond/%i.toml --set name=%i$' "$unit"
grep -q '^StateDirectory=actiond/%i$' "$unit"
grep -q '^Type=notify' "$unit"
grep -q '^WatchdogSec=' "$unit"
# The daemon takes the instance name the way ExecStart passes it.
if [ -x "$build_dir/actiond" ]; then
  "$build_dir/actiond" --check-config "$source_dir/config/actiond.toml" --set name=hall-1 >/dev/null
  if "$build_dir/actiond" --set name=Hall.1 --headless --input /nonexistent 2>"$tmp/err" >/dev/null; then
    echo "FAIL: an instance name that is no camera name was accepted"; exit 1
  fi
  grep -q "name 'Hall.1'" "$tmp/err" || { echo "FAIL: the error does not name the key:"; cat "$tmp/err"; exit 1; }
fi
echo "systemd-analyze verify actiond@hall-1: ok"
