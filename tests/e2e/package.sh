#!/usr/bin/env bash
# The Debian package: cpack -G DEB on this build folder (any build type: tools/check packages its
# ASan build rather than making a second Release build), then, in a scratch root (dpkg -x), the
# layout docs/deploy.md lists, the conffile and maintainer scripts, Depends from dpkg-shlibdeps,
# the installed daemon's --check-config on the installed config (input = openni://), the installed
# daemon finding the installed model, systemd-analyze verify on the installed unit, and the
# sysusers.d / tmpfiles.d entries applied to the scratch root. Skipped (77) without cpack, dpkg-deb
# or dpkg-shlibdeps, or when the programs are not all built in this folder.
set -euo pipefail
build_dir=$(realpath "$1")
source_dir=$2
skip() { echo "$*: skipped"; exit 77; }
fail() { echo "FAIL: $*"; exit 1; }
for t in cpack dpkg-deb dpkg-shlibdeps; do command -v $t >/dev/null 2>&1 || skip "$t not found"; done
[ -f "$build_dir/CPackConfig.cmake" ] || skip "no CPackConfig.cmake in $build_dir"
programs=(actiond)
for src in "$source_dir"/tools/*.cpp; do programs+=("actiond-$(basename "$src" .cpp)"); done
for p in "${programs[@]}"; do [ -x "$build_dir/$p" ] || skip "$build_dir/$p not built"; done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# The package, written outside the build folder (cpack -B), so parallel tests see nothing change.
(cd "$build_dir" && cpack -G DEB -B "$tmp/pkg" >"$tmp/cpack.log" 2>&1) || { cat "$tmp/cpack.log"; fail "cpack"; }
version=$(sed -n 's/^set(CPACK_PACKAGE_VERSION "\(.*\)")$/\1/p' "$build_dir/CPackConfig.cmake")
deb="$tmp/pkg/actiond_${version}_$(dpkg --print-architecture).deb"
[ -f "$deb" ] || fail "no $deb: $(ls "$tmp/pkg")"

# Control: Depends from dpkg-shlibdeps (libraries the programs link), the conffile, the scripts.
depends=$(dpkg-deb -f "$deb" Depends)
for lib in libopenni2 libevent libsqlite3 libssl libspdlog libc6; do
  grep -q "$lib" <<<"$depends" || fail "Depends lacks $lib: $depends"
done
dpkg-deb -e "$deb" "$tmp/control"
grep -qx /etc/actiond/actiond.toml "$tmp/control/conffiles" || fail "conffiles: $(cat "$tmp/control/conffiles")"
for s in postinst prerm postrm; do [ -x "$tmp/control/$s" ] || fail "no executable $s"; done

# Contents.
root="$tmp/root"
dpkg -x "$deb" "$root"
for f in "${programs[@]/#/usr/bin/}" usr/share/actiond/models/scenes-dmm.model usr/share/actiond/models/thesis6.model \
         etc/actiond/actiond.toml lib/systemd/system/actiond.service usr/lib/sysusers.d/actiond.conf \
         usr/lib/tmpfiles.d/actiond.conf usr/share/doc/actiond/README.md usr/share/doc/actiond/LICENSE \
         usr/share/doc/actiond/copyright; do
  [ -e "$root/$f" ] || fail "the package lacks /$f"
done
grep -q '^input = "openni://"$' "$root/etc/actiond/actiond.toml" || fail "the installed config does not read openni://"

# The installed daemon on the installed config, and on its installed model.
"$root/usr/bin/actiond" --check-config "$root/etc/actiond/actiond.toml" || fail "--check-config"
"$root/usr/bin/actiond" --config "$root/etc/actiond/actiond.toml" --headless --fast \
  --input synth:people=1,seconds=1,size=320x240 >/dev/null 2>"$tmp/run.log" || fail "installed daemon: $(cat "$tmp/run.log")"
grep -qF "model: $root/usr/share/actiond/models/scenes-dmm.model (" "$tmp/run.log" ||
  fail "the installed daemon did not load the installed model: $(cat "$tmp/run.log")"

# The unit, the user and the state directory.
unit="$root/lib/systemd/system/actiond.service"
grep -q '^ExecStart=/usr/bin/actiond --config /etc/actiond/actiond.toml$' "$unit" || fail "ExecStart: $(grep ExecStart "$unit")"
if command -v systemd-analyze >/dev/null 2>&1; then
  out=$(systemd-analyze verify --man=no --root="$root" "$unit" 2>&1) || { echo "$out"; fail "systemd-analyze verify"; }
  # Warnings that depend on this machine (no user actiond here) are not the unit's fault.
  bad=$(printf '%s\n' "$out" | grep -i "actiond.service" | grep -viE "user|group" || true)
  [ -z "$bad" ] || fail "systemd-analyze verify: $bad"
else
  echo "note: systemd-analyze not found: the unit is not verified"
fi
if command -v systemd-sysusers >/dev/null 2>&1; then
  mkdir -p "$root/etc"
  systemd-sysusers --root="$root" "$root/usr/lib/sysusers.d/actiond.conf" >/dev/null 2>&1 || fail "systemd-sysusers"
  grep -q '^actiond:x:[0-9]*:[0-9]*:actiond daemon:/var/lib/actiond:/usr/sbin/nologin$' "$root/etc/passwd" ||
    fail "sysusers made no user actiond: $(cat "$root/etc/passwd")"
  systemd-tmpfiles --root="$root" --create "$root/usr/lib/tmpfiles.d/actiond.conf" 2>&1 || fail "systemd-tmpfiles"
  [ -d "$root/var/lib/actiond" ] || fail "tmpfiles made no /var/lib/actiond"
  [ "$(stat -c %a "$root/var/lib/actiond")" = 750 ] || fail "/var/lib/actiond mode $(stat -c %a "$root/var/lib/actiond")"
fi
echo "package: ok ($(du -h "$deb" | cut -f1) $(basename "$deb"))"
