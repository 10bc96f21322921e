#!/usr/bin/env bash
# End to end: actiond-train and actiond-eval on a small synthetic data set (2 actions, 3 actors,
# QVGA), with the MSR Action3D setting (config/msr3d.toml: depth motion maps, DMM-HOG with the
# energy split and motion profile, training views turned +-15 degrees, kelm with the block kernel). Checks that the turned copies reach
# the training set, that the daemon runs the model with that config (and refuses it with the
# default one), and that eval writes the accuracy and the per-actor figures (from the features file
# train saved: each clip goes through the pipeline once, for the sanitizer build's sake). Skipped (77) without the programs in the build folder.
set -euo pipefail
build_dir=$1
source_dir=$2
for p in actiond-synth actiond-train actiond-eval actiond; do
  [ -x "$build_dir/$p" ] || { echo "$build_dir/$p not built: skipped"; exit 77; }
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$build_dir/actiond-synth" dataset --actions hand_waving,standing --actors 3 --reps 1 --seed 3 --size 320x240 \
  --out "$tmp/data" >/dev/null
config="$source_dir/config/msr3d.toml"
out=$("$build_dir/actiond-train" --manifest "$tmp/data/manifest.json" --masks --config "$config" --out "$tmp/model.json" \
  --features-out "$tmp/features.bin")
echo "$out"
# 6 clips, each with two turned copies: 18 training sequences.
grep -q "on 6 clips (and 12 turned copies)" <<<"$out" || { echo "FAIL: expected 6 clips and 12 turned copies"; exit 1; }
# The model file is CBOR: the key's text, then 15.0 as a CBOR float (half, single or double).
python3 - "$tmp/model.json" <<'PY' || { echo "FAIL: the model does not record augment_turn_deg"; exit 1; }
import struct, sys
data = open(sys.argv[1], "rb").read()
key = b"augment_turn_deg"
i = data.find(key)
assert i >= 0, "no augment_turn_deg key"
v = data[i + len(key):]
value = {0xF9: lambda: struct.unpack(">e", v[1:3])[0], 0xFA: lambda: struct.unpack(">f", v[1:5])[0],
         0xFB: lambda: struct.unpack(">d", v[1:9])[0]}[v[0]]()
assert value == 15.0, value
PY
# The daemon runs the model with the config it was trained with, and refuses it with the default one.
clip="$tmp/data/a01_hand_waving_r1.rgbd"
if "$build_dir/actiond" --headless --fast --masks --model "$tmp/model.json" --input "$clip" >"$tmp/err.txt" 2>&1; then
  echo "FAIL: the daemon ran the model with the default config"; exit 1
fi
grep -q "does not fit the config" "$tmp/err.txt" || { cat "$tmp/err.txt"; echo "FAIL: no fit error"; exit 1; }
"$build_dir/actiond" --headless --fast --masks --config "$config" --model "$tmp/model.json" --input "$clip" \
  >"$tmp/events.jsonl" 2>/dev/null
grep -q '"action":"hand_waving".*"type":"action_started"' "$tmp/events.jsonl" ||
  { cat "$tmp/events.jsonl"; echo "FAIL: the daemon did not report hand_waving"; exit 1; }
# Leave-one-actor-out from the saved descriptors (no second pipeline run; features files hold no
# turned copies, so these folds train without them). svm, not lda, beside kelm: the config fits no
# PCA (the block kernel reduces its blocks itself), and lda would fit a 6,076-value covariance.
"$build_dir/actiond-eval" clips --features "$tmp/features.bin" --config "$config" \
  --classifiers kelm,svm --json "$tmp/loao.json" >/dev/null
python3 - "$tmp/loao.json" <<'PY'
import json, sys
loao = json.load(open(sys.argv[1]))
assert 0 <= loao["accuracy"] <= 1, loao
r = loao["results"][0]
assert r["classifier"] == "kelm-blocks", r["classifier"]
assert sorted(r["per_actor_accuracy"]) == ["a01", "a02", "a03"], r["per_actor_accuracy"]
print("loao kelm", r["accuracy"], "per actor", r["per_actor_accuracy"])
PY
