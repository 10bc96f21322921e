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
for tool in record view synth train import eval bench; do
  expect 0 "Usage: actiond-$tool" -- "$build/actiond-$tool" --help
done
expect 2 "actiond-record: .*not expected: --no-such-flag" -- "$build/actiond-record" --input a --out b.rgbd --no-such-flag
expect 2 "actiond-view: .*not expected: --no-such-flag" -- "$build/actiond-view" flow --input a --out b --no-such-flag
expect 0 "Usage: actiond-view flow" -- "$build/actiond-view" flow --help
expect 2 "A subcommand is required" -- "$build/actiond-view"
expect 2 "\-\-frames: expected an integer, got 'x'" -- "$build/actiond-record" --input a --out b.rgbd --frames x
expect 2 "\-\-frames: expected an integer, got '5x'" -- "$build/actiond-record" --input=a --out=b.rgbd --frames=5x
expect 2 "\-\-seconds: must be at least 0, got -1" -- "$build/actiond-record" --input a --out b.rgbd --seconds -1
expect 2 "\-\-out: must end in .rgbd or .oni" -- "$build/actiond-record" --input a --out b.txt
expect 2 "\-\-input is required" -- "$build/actiond-record" --out b.rgbd
expect 2 "\-\-every: must be at least 1, got 0" -- "$build/actiond-view" flow --input a --out b --every 0
# actiond-synth: three subcommands, --size from a set, and a tiny scene written with --flag=value.
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
synth=$build/actiond-synth
expect 0 "Usage: actiond-synth scene" -- "$synth" scene --help
expect 2 "A subcommand is required" -- "$synth"
expect 2 "actiond-synth: .*not expected: --no-such-flag" -- "$synth" scene --out a.rgbd --no-such-flag
expect 2 "\-\-people: .*x" -- "$synth" scene --out a.rgbd --people x
expect 2 "\-\-seconds: expected a number, got '1s'" -- "$synth" scene --out=a.rgbd --seconds=1s
expect 2 "\-\-actors: .*not in range 1 to 999" -- "$synth" dataset --out d --actors 0
expect 2 "\-\-size: .*320x240" -- "$synth" dataset --out d --size 100x100
expect 2 "\-\-out is required" -- "$synth" preview --input a
expect 0 "s.rgbd: .* frames" -- "$synth" scene --people=1 --seconds=0.2 --seed=3 --size=320x240 --no-flow-truth \
  --out="$tmp/s.rgbd"
expect 0 "p.png: 2 frames" -- "$synth" preview --input="$tmp/s.rgbd" --out="$tmp/p.png" --columns=2 --width=32
# actiond-train
train=$build/actiond-train
expect 2 "actiond-train: .*not expected: --no-such-flag" -- "$train" --manifest m --out o --no-such-flag
expect 2 "\-\-scene-stride: .*x" -- "$train" --manifest m --out o --scene-stride x
expect 2 "\-\-scene-stride: .*not in range" -- "$train" --manifest=m --out=o --scene-stride=0
expect 2 "one of --manifest, --scenes or --features is required" -- "$train" --out o
expect 2 "\-\-out is required" -- "$train" --manifest m
# actiond-import: SRC_DIR OUT_DIR are positional, before or after the options.
import=$build/actiond-import
expect 0 "Usage: actiond-import msr3d" -- "$import" msr3d --help
expect 2 "actiond-import: .*not expected: --no-such-flag" -- "$import" msr3d a b --no-such-flag
expect 2 "\-\-depth-scale: .*abc" -- "$import" msr3d a b --depth-scale abc
expect 2 "\-\-seed = x" -- "$import" msr3d --continuous --seed=x a b
expect 2 "OUT_DIR is required" -- "$import" msr3d a
expect 1 "'$tmp/none' is not a folder" -- "$import" msr3d --depth-scale=4 "$tmp/none" "$tmp/out"
# actiond-eval: one subcommand per measurement (tools/eval/*.cpp), the old --protocol form mapped.
eval=$build/actiond-eval
for sub in clips continuous track flow cues falls; do
  expect 0 "Usage: actiond-eval $sub" -- "$eval" $sub --help
done
for args in "clips" "continuous --scene a" "track --input a" "flow --manifest m" "cues --manifest m" "falls --scene a"; do
  expect 2 "actiond-eval: .*not expected: --no-such-flag" -- "$eval" $args --no-such-flag
done
expect 0 "track" -- "$eval" --help
expect 2 "A subcommand is required" -- "$eval"
expect 2 "\-\-scene-stride: expected an integer, got '2x'" -- "$eval" clips --manifest m --scene-stride 2x
expect 2 "\-\-fuse: expected a weight in (0, 1), got '1'" -- "$eval" clips --manifest m --fuse=1
expect 1 "actiond-eval clips: .*expected a grid NXxNYxNZ.*got 3x3x4x" -- "$eval" clips --manifest m --descriptors mean:3x3x4x
expect 1 "actiond-eval clips: .*loao: needs --manifest" -- "$eval" clips --config=/dev/null
expect 2 "\-\-scene is required" -- "$eval" continuous --masks
expect 2 "\-\-frames: expected an integer, got 'x'" -- "$eval" track --input a --frames x
expect 0 "s.rgbd: 3 frames" -- "$eval" track --input="$tmp/s.rgbd" --frames=3 --config=/dev/null
expect 2 "\-\-leaf: expected a number, got 'abc'" -- "$eval" flow --manifest m --leaf abc
expect 2 "\-\-matching: .*one_way" -- "$eval" flow --manifest m --matching two_way
expect 2 "\-\-every: Value 40 not in range 1 to 30" -- "$eval" cues --manifest m --every 40
expect 2 "\-\-scene is required" -- "$eval" falls --masks
expect 0 "protocol loao is deprecated, use 'actiond-eval clips'" -- "$eval" --protocol loao --help
expect 0 "Usage: actiond-eval continuous" -- "$eval" --protocol=continuous --help
expect 2 "\-\-protocol: expected loao, split or continuous" -- "$eval" --protocol loa --manifest m
# actiond-bench: one subcommand per area (tools/bench/*.cpp).
bench=$build/actiond-bench
expect 0 "pipeline" -- "$bench" --help
expect 0 "Usage: actiond-bench detect" -- "$bench" detect --help
expect 2 "A subcommand is required" -- "$bench"
expect 2 "actiond-bench: .*not expected: --no-such-flag" -- "$bench" sim --no-such-flag
expect 2 "\-\-frames: expected an integer, got 'x'" -- "$bench" detect --frames x
expect 2 "\-\-frames = 5x" -- "$bench" flow --frames=5x
expect 2 "\-\-people: .*not in range 1 to 12" -- "$bench" pipeline --people 1,13
expect 2 "\-\-grid: expected AxBxC" -- "$bench" recognition --grid 4x4
expect 2 "\-\-listen: must be on 127.0.0.1" -- "$bench" service serve --listen=0.0.0.0:80
expect 2 "MODE: .*serve" -- "$bench" service serv
expect 2 "\-\-minutes: expected a number, got 'x'" -- "$bench" soak --minutes x
exit $fail
