#!/usr/bin/env bash
# MQTT through a real mosquitto (started here on a free loopback port): the recorded 3-person scene
# through the daemon with Home Assistant discovery on. Checked: every event the daemon printed
# arrives on actiond/<name>/events, in order, each with its id and name; availability is
# "online" while it runs and "offline" after a clean stop; the retained tracks and action counts
# are there; every HA discovery payload parses and names topics that exist; a bad name is refused
# with a message naming `name`. Skipped (77) without mosquitto or the programs.
set -euo pipefail
source "$(dirname "$0")/mqtt_common.bash"

port=$(free_port)
printf 'listener %s 127.0.0.1\nallow_anonymous true\n' "$port" >"$tmp/broker.conf"
start_broker "$tmp/broker.conf" "$tmp/broker.log"

mosquitto_sub -p "$port" -q 1 -v -t 'actiond/#' -t 'homeassistant/#' >"$tmp/sub.txt" &
pids+=($!)
sleep 0.3
daemon_config "$tmp/d.toml" cam-topics "$port" 'home_assistant = true'
sed -i 's/^loop = true/loop = false/' "$tmp/d.toml"
"$build_dir/actiond" --config "$tmp/d.toml" --exit-at-end >"$tmp/d.out" 2>"$tmp/d.err" || { cat "$tmp/d.err"; exit 1; }
event_ids "$tmp/d.out" >"$tmp/ids.txt"
n=$(grep -c . "$tmp/ids.txt")
[ "$n" -ge 5 ] || { echo "FAIL: the daemon printed only $n events"; exit 1; }
wait_for 10 "offline on the availability topic" grep -q '^actiond/cam-topics/availability offline$' "$tmp/sub.txt"

python3 - "$tmp/sub.txt" "$tmp/ids.txt" <<'PY'
import json, sys
lines = [l.rstrip("\n").split(" ", 1) for l in open(sys.argv[1]) if " " in l]
want = [int(x) for x in open(sys.argv[2])]
base = "actiond/cam-topics"
fail = []
events = [json.loads(p) for t, p in lines if t == base + "/events"]
got = []
for e in events:
    if e.get("name") != "cam-topics": fail.append("event without the name: %r" % e)
    if e["id"] not in got: got.append(e["id"])
if got != want: fail.append("event ids %r, expected %r (in order)" % (got, want))
avail = [p for t, p in lines if t == base + "/availability"]
if not avail or avail[0] != "online" or avail[-1] != "offline": fail.append("availability %r" % avail)
topics = {t for t, _ in lines}
tracks = [json.loads(p) for t, p in lines if t == base + "/tracks"]
if not tracks or any(x["name"] != "cam-topics" or not isinstance(x["tracks"], list) for x in tracks):
    fail.append("tracks messages: %d" % len(tracks))
if not any(x["tracks"] for x in tracks): fail.append("no tracks message had a person")
counts = {t: p for t, p in lines if t.startswith(base + "/actions/")}
for t, p in counts.items():
    if not p.isdigit(): fail.append("%s: %r is not a count" % (t, p))
if base + "/actions/person_down" not in counts: fail.append("no count topic for the alert action person_down")
if not any(int(p) > 0 for t, p in lines if t.startswith(base + "/actions/")): fail.append("no count above 0")
disc = [(t, json.loads(p)) for t, p in lines if t.startswith("homeassistant/")]
kinds = {t.split("/")[1] for t, _ in disc}
if kinds != {"sensor", "binary_sensor"}: fail.append("discovery components %r" % kinds)
for t, c in disc:
    if not t.endswith("/config") or "/actiond_cam-topics/" not in t: fail.append("discovery topic " + t)
    for k in ("state_topic", "availability_topic"):
        if c.get(k) not in topics: fail.append("%s: %s %r was never published" % (t, k, c.get(k)))
    if c["device"]["identifiers"] != ["actiond_cam-topics"]: fail.append(t + ": device")
    if len({c["unique_id"] for _, c in disc}) != len(disc): fail.append("unique_id not unique")
if not any(t == "homeassistant/binary_sensor/actiond_cam-topics/person_down/config" for t, _ in disc):
    fail.append("no binary sensor for person_down")
if fail:
    print("FAIL:\n  " + "\n  ".join(fail[:20])); sys.exit(1)
print("ok: %d events in order, %d tracks messages, %d count topics, %d discovery configs"
      % (len(want), len(tracks), len(counts), len(disc)))
PY

# A name that cannot be a topic level is refused before anything starts, naming the key.
if "$build_dir/actiond" --config "$tmp/d.toml" --set 'name="Cam/1"' >/dev/null 2>"$tmp/bad.err"; then
  echo "FAIL: name 'Cam/1' was accepted"; exit 1
fi
grep -q "name 'Cam/1'" "$tmp/bad.err" || { echo "FAIL: the error does not name the key:"; cat "$tmp/bad.err"; exit 1; }
echo "mqtt_topics: ok"
