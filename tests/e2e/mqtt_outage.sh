#!/usr/bin/env bash
# The broker goes away for 10 s while the daemon keeps producing events: every event arrives, in
# order, none lost. The broker (persistence on, so the subscriber's persistent QoS 1 session
# survives its restart) is stopped with SIGTERM, kept down 10 s and started again on the same
# port; the daemon (looping the recorded scene, paced) queues in its store meanwhile and sends
# the backlog after it reconnects. Duplicates are allowed (QoS 1: what was in flight at the
# cut), reordering and gaps are not. Skipped (77) without mosquitto or the programs.
set -euo pipefail
source "$(dirname "$0")/mqtt_common.bash"

port=$(free_port)
cat >"$tmp/broker.conf" <<CONF
listener $port 127.0.0.1
allow_anonymous true
persistence true
persistence_location $tmp/
CONF
start_broker "$tmp/broker.conf" "$tmp/broker.log"
# A persistent session (-c with a fixed id): the broker keeps its QoS 1 messages while it is away.
mosquitto_sub -p "$port" -q 1 -c -i outage-sub -t actiond/cam-outage/events >"$tmp/sub.txt" 2>"$tmp/sub.err" &
pids+=($!)
sleep 0.3
daemon_config "$tmp/d.toml" cam-outage "$port"
"$build_dir/actiond" --config "$tmp/d.toml" >"$tmp/d.out" 2>"$tmp/d.err" &
daemon=$!
pids+=("$daemon")

wait_for 60 "3 events through the broker" lines_at_least "$tmp/sub.txt" 3
api=$(grep -o 'listening on 127.0.0.1:[0-9]*' "$tmp/d.err" | head -1 | sed 's/.*://')
metric() {  # $1 sample name: its value on the daemon's /metrics (the camera's label stripped)
  curl -s "http://127.0.0.1:$api/metrics" | sed -n "s/^$1{[^}]*} //p"
}
[ "$(metric actiond_mqtt_connected)" = 1 ] || { echo "FAIL: actiond_mqtt_connected is not 1 while connected"; exit 1; }
kill -TERM "$broker_pid"
wait "$broker_pid" 2>/dev/null || true
before=$(event_ids "$tmp/d.out" | wc -l)
sleep 10
during=$(( $(event_ids "$tmp/d.out" | wc -l) - before ))
echo "broker down 10 s: the daemon made $during events meanwhile ($before before)"
[ "$during" -gt 0 ] || { echo "FAIL: no event while the broker was down (the test proves nothing)"; exit 1; }
grep -q "lost" "$tmp/d.err" || { echo "FAIL: the daemon did not notice the broker leaving"; cat "$tmp/d.err"; exit 1; }
queued=$(metric actiond_mqtt_events_queued)
echo "/metrics during the outage: connected $(metric actiond_mqtt_connected), $queued events queued"
[ "$(metric actiond_mqtt_connected)" = 0 ] && [ "$queued" -gt 0 ] ||
  { echo "FAIL: /metrics does not show the broker away and the queue"; exit 1; }
start_broker "$tmp/broker.conf" "$tmp/broker2.log"
total=$(event_ids "$tmp/d.out" | wc -l)
wait_for 30 "the backlog after the restart" lines_at_least "$tmp/sub.txt" "$total"
new_session() { [ "$(metric actiond_mqtt_connected)" = 1 ] && [ "$(metric actiond_mqtt_connects_total)" -ge 2 ]; }
wait_for 5 "the new session on /metrics" new_session
kill -TERM "$daemon"
wait "$daemon" || { echo "FAIL: the daemon exited with $?"; cat "$tmp/d.err"; exit 1; }
event_ids "$tmp/d.out" >"$tmp/ids.txt"
wait_for 20 "every event" lines_at_least "$tmp/sub.txt" "$(wc -l <"$tmp/ids.txt")"
sleep 0.5

python3 - "$tmp/sub.txt" "$tmp/ids.txt" <<'PY'
import json, sys
got = [json.loads(l)["id"] for l in open(sys.argv[1]) if l.strip()]
want = [int(x) for x in open(sys.argv[2])]
seen, firsts = set(), []
for i in got:
    if i not in seen: seen.add(i); firsts.append(i)
missing = sorted(set(want) - seen)
if missing: print("FAIL: %d events never arrived: %r" % (len(missing), missing[:20])); sys.exit(1)
if firsts != sorted(firsts) or firsts != want:
    print("FAIL: out of order: %r" % firsts); sys.exit(1)
print("ok: %d events, all in order, %d duplicates (QoS 1 resends)" % (len(want), len(got) - len(firsts)))
PY
echo "mqtt_outage: ok"
