#!/usr/bin/env bash
# Every tool reads its command line through one CLI11 table (tools/common/cli.hpp): --help exits
# 0, --flag=value works, and a bad number or an unknown option exits 2 with a message that names
# the flag (never atof's silent 0 or std::stol's bare "stol").
set -euo pipefail
build=$1
fail=0
expect() {  # expect CODE PATTERN -- COMMAND...
  local code=$1 pattern=$2
  shift 3
  local out rc=0
  out=$("$@" 2>&1) || rc=$?
  if [ "$rc" != "$code" ] || ! grep -q -- "$pattern" <<<"$out"; then
    echo "FAIL: $* -> exit $rc (want $code), output: $out" >&2
    fail=1
  fi
}
for tool in record view evalflow evalcues; do
  expect 0 "Usage: actiond-$tool" -- "$build/actiond-$tool" --help
done
expect 2 "actiond-record: .*not expected: --no-such-flag" -- "$build/actiond-record" --input a --out b.rgbd --no-such-flag
expect 2 "actiond-view: .*not expected: --no-such-flag" -- "$build/actiond-view" flow --input a --out b --no-such-flag
expect 2 "actiond-evalflow: .*not expected: --no-such-flag" -- "$build/actiond-evalflow" --manifest m --no-such-flag
expect 2 "actiond-evalcues: .*not expected: --no-such-flag" -- "$build/actiond-evalcues" --manifest m --no-such-flag
expect 0 "Usage: actiond-view flow" -- "$build/actiond-view" flow --help
expect 2 "A subcommand is required" -- "$build/actiond-view"
expect 2 "\-\-frames: expected an integer, got 'x'" -- "$build/actiond-record" --input a --out b.rgbd --frames x
expect 2 "\-\-frames: expected an integer, got '5x'" -- "$build/actiond-record" --input=a --out=b.rgbd --frames=5x
expect 2 "\-\-seconds: must be at least 0, got -1" -- "$build/actiond-record" --input a --out b.rgbd --seconds -1
expect 2 "\-\-out: must end in .rgbd or .oni" -- "$build/actiond-record" --input a --out b.txt
expect 2 "\-\-input is required" -- "$build/actiond-record" --out b.rgbd
expect 2 "\-\-every: must be at least 1, got 0" -- "$build/actiond-view" flow --input a --out b --every 0
expect 2 "\-\-leaf: expected a number, got 'abc'" -- "$build/actiond-evalflow" --manifest m --leaf abc
expect 2 "\-\-matching: .*one_way" -- "$build/actiond-evalflow" --manifest m --matching two_way
expect 2 "\-\-every: Value 40 not in range 1 to 30" -- "$build/actiond-evalcues" --manifest m --every 40
exit $fail
