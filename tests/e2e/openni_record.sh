#!/usr/bin/env bash
# actiond-record end to end on OpenNI2, without hardware: the test-only virtual camera
# (tests/io/oni_virtual_driver/) recorded to .oni by OpenNI2's own Recorder, the .oni converted to
# .rgbd, the .rgbd read back, a live openni:// recording to .rgbd, and SIGINT closing an .oni.
# OpenNI2 loads drivers only from OpenNI2/Drivers next to libOpenNI2.so, so the programs run with
# LD_LIBRARY_PATH on a scratch copy of that layout holding our driver and OpenNI2's file driver.
# Usage: openni_record.sh BUILD_DIR SOURCE_DIR; exit 77 = skipped.
set -euo pipefail
build=$(realpath "$1")
record=$build/actiond-record
driver=$build/tests/oni-virtual-camera/libactiond-virtual-camera.so.0
skip() { echo "SKIP: $*"; exit 77; }
[[ -x $record ]] || skip "$record was not built"
[[ -f $driver ]] || skip "$driver was not built"
# awk reads all of ldd's output: an early exit would kill ldd with SIGPIPE, which pipefail
# turns into a silent failure of the whole script.
lib=$(ldd "$record" | awk '/libOpenNI2\.so/ && !found {print $3; found = 1}')
[[ -n $lib && -f $lib ]] || skip "actiond-record does not link libOpenNI2.so"
lib=$(realpath "$lib")
file_driver=$(dirname "$lib")/OpenNI2/Drivers/libOniFile.so.0
[[ -f $file_driver ]] || skip "OpenNI2's file driver is not at $file_driver"

dir=$build/test-scratch/e2e-openni-record
rm -rf "$dir"
mkdir -p "$dir/openni/OpenNI2/Drivers"
cp "$lib" "$dir/openni/libOpenNI2.so.0"
cp "$file_driver" "$driver" "$dir/openni/OpenNI2/Drivers/"
run() { LD_LIBRARY_PATH=$dir/openni "$record" "$@"; }
fail() { echo "FAIL: $*"; exit 1; }
# "FILE: N frames in S s" -> N
frames_of() { sed -n 's/^.*: \([0-9][0-9]*\) frames in .*$/\1/p' <<<"$1" | tail -n 1; }

cam=openni://actiond-virtual-camera
out=$(run --input "$cam" --out "$dir/take.oni" --frames 30 --width 320 --height 240 2>&1) || fail "record to .oni: $out"
echo "$out"
[[ $(frames_of "$out") == 30 ]] || fail "expected 30 frames read while recording the .oni"

out=$(run --input "$dir/take.oni" --out "$dir/take.rgbd" 2>&1) || fail ".oni to .rgbd: $out"
echo "$out"
n=$(frames_of "$out")
# The Recorder keeps all the camera sent between its start and close: at least about the 30
# frames read (more if reading skipped some on a loaded machine).
(( n >= 28 )) || fail "the .oni played $n frames, expected at least about 30"
grep -q "320x240@30 DEPTH_1_MM" <<<"$out" || fail "the .oni should hold 320x240 depth"

out=$(run --input "$dir/take.rgbd" --out "$dir/copy.rgbd" 2>&1) || fail ".rgbd read back: $out"
echo "$out"
[[ $(frames_of "$out") == "$n" ]] || fail "the .rgbd holds $(frames_of "$out") frames, the .oni played $n"

# A live camera to .rgbd goes through ReconnectingSource; openni:// is the first device.
out=$(run --input openni:// --out "$dir/live.rgbd" --frames 10 2>&1) || fail "live to .rgbd: $out"
echo "$out"
[[ $(frames_of "$out") == 10 ]] || fail "expected 10 live frames"
grep -q "640x480@30 DEPTH_1_MM" <<<"$out" || fail "the default request should pick the 640x480 modes"

# SIGINT stops an open-ended recording and finishes the file (seek tables, frame counts).
LD_LIBRARY_PATH=$dir/openni "$record" --input "$cam" --out "$dir/stopped.oni" >"$dir/stopped.log" 2>&1 &
pid=$!
sleep 1.5
kill -INT $pid
wait $pid || fail "actiond-record did not exit 0 after SIGINT: $(cat "$dir/stopped.log")"
grep -q "stopped by signal" "$dir/stopped.log" || fail "no 'stopped by signal' in: $(cat "$dir/stopped.log")"
out=$(run --input "$dir/stopped.oni" --out "$dir/stopped.rgbd" 2>&1) || fail "interrupted .oni to .rgbd: $out"
echo "$out"
(( $(frames_of "$out") > 0 )) || fail "the interrupted .oni plays no frame"
grep -q "frames)" <<<"$out" || fail "the interrupted .oni should carry its frame count (closed cleanly)"
echo "PASS"
