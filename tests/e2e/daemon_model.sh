#!/usr/bin/env bash
# A model is never silently missing. The build folder's daemon finds the shipped model beside it
# (build/models, copied there at build time, wherever the build folder is); a copy of the daemon
# with no models beside it refuses to start, naming where it looked, and under journald that error
# carries priority <3>; `--model none` runs with the global cues only. Skipped (77) without actiond.
set -euo pipefail
build_dir=$1
exe="$build_dir/actiond"
[ -x "$exe" ] || { echo "$exe not built: skipped"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
input=synth:people=1,seconds=1,size=320x240

"$exe" --headless --fast --input "$input" >"$tmp/out1" 2>"$tmp/err1" || fail "build daemon: $(cat "$tmp/err1")"
grep -qF "model: $(realpath "$build_dir")/models/scenes-dmm.model (" "$tmp/err1" ||
  fail "the build daemon did not load build/models/scenes-dmm.model: $(cat "$tmp/err1")"

mkdir "$tmp/bin"
ln "$exe" "$tmp/bin/actiond" 2>/dev/null || cp "$exe" "$tmp/bin/actiond"
if [ -e /usr/share/actiond/models/scenes-dmm.model ]; then
  echo "note: the package's model is installed here; the missing-model case is not checked"
else
  : >"$tmp/err2"
  status=0
  JOURNAL_STREAM=$(stat -c %d:%i "$tmp/err2") "$tmp/bin/actiond" --headless --fast --input "$input" \
    >/dev/null 2>>"$tmp/err2" || status=$?
  [ "$status" = 2 ] || fail "no model: exit $status, expected 2: $(cat "$tmp/err2")"
  grep -qF "<3>actiond: no action model 'scenes-dmm.model' found (looked in $tmp/bin/models/scenes-dmm.model" "$tmp/err2" ||
    fail "the error does not name the path, or lacks the journal priority: $(cat "$tmp/err2")"
fi

"$tmp/bin/actiond" --headless --fast --model none --input "$input" >"$tmp/out3" 2>"$tmp/err3" ||
  fail "--model none: $(cat "$tmp/err3")"
grep -qF 'model = "none": no action model, only the global cues label actions' "$tmp/err3" ||
  fail "--model none did not say so: $(cat "$tmp/err3")"
tail -n 1 "$tmp/out3" | grep -q '"type":"summary"' || fail "--model none: no summary line"
echo "daemon model: ok"
