#!/usr/bin/env bash
# The daemon dies (kill -9): the broker publishes its will, "offline", retained on
# actiond/<name>/availability. Then what a dead daemon had queued goes out after its restart: the
# broker is stopped, the daemon runs on (its events queue in the store) and is killed -9 again;
# the broker comes back, the daemon is started again, and every event of the killed run reaches
# the subscriber, in order. Skipped (77) without mosquitto or the programs.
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
mosquitto_sub -p "$port" -q 1 -v -t actiond/cam-crash/availability >"$tmp/avail.txt" &
pids+=($!)
mosquitto_sub -p "$port" -q 1 -c -i crash-sub -t actiond/cam-crash/events >"$tmp/sub.txt" 2>/dev/null &
pids+=($!)
sleep 0.3
daemon_config "$tmp/d.toml" cam-crash "$port"

# 1. kill -9 while connected: the will.
"$build_dir/actiond" --config "$tmp/d.toml" >"$tmp/d1.out" 2>"$tmp/d1.err" &
d1=$!
pids+=("$d1")
wait_for 30 "online" grep -q "availability online" "$tmp/avail.txt"
kill -9 "$d1"
wait "$d1" 2>/dev/null || true
wait_for 10 "the will (offline) after kill -9" grep -q "availability offline" "$tmp/avail.txt"
echo "kill -9: the broker published offline"

# 2. Events queued while the broker is away, then kill -9: they wait in the store.
kill -TERM "$broker_pid"
wait "$broker_pid" 2>/dev/null || true
"$build_dir/actiond" --config "$tmp/d.toml" >"$tmp/d2.out" 2>"$tmp/d2.err" &
d2=$!
pids+=("$d2")
wait_for 60 "events of the second run" bash -c "[ \$(grep -c '\"id\"' '$tmp/d2.out') -ge 4 ]"
kill -9 "$d2"
wait "$d2" 2>/dev/null || true
# What the store committed (an event printed in the last instant before the kill may not be).
first=$(event_ids "$tmp/d2.out" | sed -n 1p)  # sed reads to the end: no broken pipe for python
stored_ids() { python3 -c "import sqlite3,sys; [print(r[0]) for r in sqlite3.connect(sys.argv[1]).execute(sys.argv[2])]" \
  "$tmp/cam-crash-events.db" "$1"; }
stored_ids "SELECT id FROM events WHERE id >= $first ORDER BY id" >"$tmp/queued.txt"
stored_ids "SELECT id FROM events WHERE id < $first ORDER BY id" >"$tmp/all.txt"
echo "killed -9 with $(wc -l <"$tmp/queued.txt") events queued (the broker was down)"

# 3. The broker and then the daemon again: the queued events go out first, in order.
start_broker "$tmp/broker.conf" "$tmp/broker2.log"
"$build_dir/actiond" --config "$tmp/d.toml" >"$tmp/d3.out" 2>"$tmp/d3.err" &
d3=$!
pids+=("$d3")
last=$(tail -n 1 "$tmp/queued.txt")
wait_for 30 "event $last of the killed run" bash -c "grep -q '\"id\":$last,' '$tmp/sub.txt'"
kill -TERM "$d3"
wait "$d3" || { echo "FAIL: the third run exited with $?"; cat "$tmp/d3.err"; exit 1; }
sleep 0.5
python3 - "$tmp/sub.txt" "$tmp/queued.txt" "$tmp/all.txt" <<'PY'
import json, sys
got = [json.loads(l)["id"] for l in open(sys.argv[1]) if l.strip()]
queued = [int(x) for x in open(sys.argv[2])]
every = [int(x) for x in open(sys.argv[3])]
firsts = []
for i in got:
    if i not in firsts: firsts.append(i)
missing = [i for i in queued if i not in firsts]
if missing: print("FAIL: queued events lost: %r" % missing); sys.exit(1)
if firsts != sorted(firsts): print("FAIL: out of order: %r" % firsts); sys.exit(1)
# Events of the first run that were committed but not yet acknowledged at its kill -9 also come.
lost = [i for i in every if i not in firsts]
if lost: print("FAIL: events of the first run lost: %r" % lost); sys.exit(1)
print("ok: the %d queued events arrived after the restart, in order; %d events in all, %d duplicates"
      % (len(queued), len(firsts), len(got) - len(firsts)))
PY
echo "mqtt_crash: ok"
