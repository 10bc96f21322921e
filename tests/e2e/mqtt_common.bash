# Shared by tests/e2e/mqtt*.sh (sourced; not a test itself): a mosquitto broker started by the
# test on a free loopback port, the recorded scene, a daemon config, and waiting helpers.
# Every process started here is stopped by the EXIT trap of the test (cleanup).
build_dir=$1
source_dir=$2
for p in mosquitto mosquitto_sub mosquitto_passwd python3; do
  command -v "$p" >/dev/null 2>&1 || { echo "$p not found (tools/deps installs it): skipped"; exit 77; }
done
for p in actiond actiond-synth; do
  [ -x "$build_dir/$p" ] || { echo "$build_dir/$p not built: skipped"; exit 77; }
done
tmp=$(mktemp -d)
[ -z "${MQTT_TEST_KEEP:-}" ] || echo "keeping $tmp"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill -9 "$pid" 2>/dev/null || true; done
  exec 2>/dev/null
  { wait; } 2>/dev/null || true
  [ -n "${MQTT_TEST_KEEP:-}" ] || rm -rf "$tmp"
}
trap cleanup EXIT

# The scene of daemon_e2e.sh (3 people, 15 s, QVGA, seed 7), made once per build folder.
data="$build_dir/e2e-data/scene-p3-15s-seed7-qvga"
if [ ! -f "$data/scene.rgbd" ]; then
  part=$(mktemp -d "$build_dir/e2e-data.partial.XXXXXX")
  "$build_dir/actiond-synth" scene --people 3 --seconds 15 --seed 7 --size 320x240 --no-flow-truth \
    --out "$part/scene.rgbd" >/dev/null
  mkdir -p "$build_dir/e2e-data"
  mv -T "$part" "$data" 2>/dev/null || rm -rf "$part"  # another test may have made it meanwhile
fi
scene="$data/scene.rgbd"

free_port() {
  python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1]); s.close()'
}

# start_broker CONF LOG: mosquitto in the foreground of a background job; sets broker_pid and waits
# until every listener of CONF accepts connections.
start_broker() {
  # Run as ourselves: as root, mosquitto would switch to the user "mosquitto", which cannot write
  # its persistence file into our scratch folder.
  grep -q '^user ' "$1" || echo "user $(id -un)" >>"$1"
  mosquitto -c "$1" >"$2" 2>&1 &
  broker_pid=$!
  pids+=("$broker_pid")
  local ports
  ports=$(awk '$1 == "listener" {print $2}' "$1")
  for port in $ports; do
    for _ in $(seq 100); do
      python3 -c "import socket,sys; socket.create_connection(('127.0.0.1',$port),0.2)" 2>/dev/null && break
      kill -0 "$broker_pid" 2>/dev/null || { echo "mosquitto died:"; cat "$2"; exit 1; }
      sleep 0.1
    done
  done
}

# wait_for SECONDS WHAT COMMAND...: until COMMAND succeeds, or fails the test naming WHAT.
wait_for() {
  local secs=$1 what=$2
  shift 2
  for _ in $(seq $((secs * 10))); do
    if "$@"; then return 0; fi
    sleep 0.1
  done
  echo "FAIL: timed out after ${secs} s waiting for $what"
  return 1
}

# lines_at_least FILE N
lines_at_least() { [ -f "$1" ] && [ "$(grep -c . "$1" 2>/dev/null)" -ge "$2" ]; }

# daemon_config FILE NAME PORT [EXTRA TOML]: a paced daemon on the scene, API on an ephemeral port,
# its own store, MQTT to 127.0.0.1:PORT retrying every 0.2-1 s.
daemon_config() {
  cat >"$1" <<CONF
name = "$2"
input = "$scene"
log_level = "info"
[source]
loop = true
[service]
listen = "127.0.0.1:0"
[service.store]
path = "$tmp/$2-events.db"
[mqtt]
enabled = true
host = "127.0.0.1"
port = $3
keepalive_s = 5
reconnect_min_s = 0.2
reconnect_max_s = 1.0
${4:-}
CONF
}

# Event ids (in order) of the JSON lines of FILE that are events (they have "type" and "id").
event_ids() {
  python3 - "$1" <<'PY'
import json, sys
for line in open(sys.argv[1]):
    line = line.strip()
    if not line.startswith("{"): continue
    try: j = json.loads(line)
    except ValueError: continue
    if "id" in j and j.get("type") not in (None, "frame", "summary"):
        print(j["id"])
PY
}
