#!/usr/bin/env bash
# systemd-analyze verify on systemd/actiond.service (skipped, exit 77, without the tool).
# The unit names /usr/bin/actiond and the user actiond; verify checks the binary exists,
# so a copy of the unit pointing at the built binary is verified instead.
set -euo pipefail
build_dir=$1
source_dir=$2
command -v systemd-analyze >/dev/null 2>&1 || { echo "systemd-analyze not found: skipped"; exit 77; }
unit="$source_dir/systemd/actiond.service"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
exe="$build_dir/actiond"
[ -x "$exe" ] || exe=/bin/true   # the daemon may not be built in this build folder
sed "s|/usr/bin/actiond|$exe|" "$unit" > "$tmp/actiond.service"
out=$(systemd-analyze verify --man=no "$tmp/actiond.service" 2>&1) || { echo "$out"; exit 1; }
# verify prints warnings without failing: treat any line about our unit as a failure, except
# the ones that depend on the machine (no such user here, no such binary).
bad=$(printf '%s\n' "$out" | grep -i "actiond.service" | grep -viE "user|group|not executable|No such file" || true)
if [ -n "$bad" ]; then echo "$bad"; exit 1; fi
grep -q '^Type=notify' "$unit"
grep -q '^WatchdogSec=' "$unit"
grep -q '^StateDirectory=actiond' "$unit"
grep -q '^ProtectSystem=strict' "$unit"
grep -q '^ExecReload=.*-HUP' "$unit"
grep -q '^LimitNOFILE=' "$unit"  # out of descriptors is survivable, but should not be the default 1024
echo "systemd-analyze verify: ok"
