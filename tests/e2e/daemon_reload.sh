#!/usr/bin/env bash
# SIGHUP with command-line overrides: the daemon (serving, on a live synthetic camera) is started
# with --config and --set; a reload re-reads the file and applies the same --set again, so the
# overridden key is not reported as changed, the log level changes live, and a key changed in
# the file is reported as needing a restart. Skipped (77) without the actiond program.
set -euo pipefail
build_dir=$1
[ -x "$build_dir/actiond" ] || { echo "$build_dir/actiond not built: skipped"; exit 77; }
tmp=$(mktemp -d)
pid=
trap '[ -n "$pid" ] && kill -9 "$pid" 2>/dev/null; rm -rf "$tmp"' EXIT
write_config() {  # $1 log level, $2 tracking.confirm_hits
  cat >"$tmp/actiond.toml" <<TOML
log_level = "$1"
[service]
listen = "127.0.0.1:0"
[service.store]
path = "$tmp/events.db"
[tracking]
confirm_hits = $2
TOML
}
write_config info 3
"$build_dir/actiond" --config "$tmp/actiond.toml" --set recognition.segmenter.agree_frames=30 \
  --input synth:people=1,seconds=600,size=320x240 >/dev/null 2>"$tmp/err.log" &
pid=$!
wait_for() {  # $1 pattern in the log, within 60 s
  for _ in $(seq 600); do grep -q "$1" "$tmp/err.log" && return 0; sleep 0.1; done
  echo "FAIL: no '$1' in the daemon's log:"; cat "$tmp/err.log"; exit 1
}
wait_for "listening"
write_config debug 4
kill -HUP "$pid"
wait_for "log_level is now debug"
wait_for "confirm_hits changed (3 -> 4)"
if grep -q "agree_frames changed" "$tmp/err.log"; then
  echo "FAIL: the reload dropped --set recognition.segmenter.agree_frames=30:"; cat "$tmp/err.log"; exit 1
fi
kill -TERM "$pid"
wait "$pid" || { echo "FAIL: exit status $? after SIGTERM"; cat "$tmp/err.log"; exit 1; }
pid=
echo "ok: SIGHUP re-applies --set, changes the log level, reports a changed key"
