#!/usr/bin/env bash
# Password authentication and TLS against a mosquitto configured for them (per listener): one
# listener wants a user and password (mosquitto_passwd), one TLS with a server certificate made
# here by openssl (a test CA; the daemon verifies the chain and the host name "localhost") and a
# password too, one anonymous for the test's subscriber. Checked: a daemon with the right password
# and one over TLS both publish their events; a wrong password is refused (logged, nothing
# published, the daemon keeps running); a broker certificate from another CA is not trusted; a world-readable password file is refused at start.
# Skipped (77) without mosquitto, openssl or the programs.
set -euo pipefail
source "$(dirname "$0")/mqtt_common.bash"
command -v openssl >/dev/null 2>&1 || { echo "openssl not found: skipped"; exit 77; }

# Test certificates: a CA and a server certificate for localhost / 127.0.0.1, valid 1 day.
openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj "/CN=actiond test CA" \
  -keyout "$tmp/ca.key" -out "$tmp/ca.crt" 2>/dev/null
openssl req -newkey rsa:2048 -nodes -subj "/CN=localhost" -keyout "$tmp/server.key" -out "$tmp/server.csr" 2>/dev/null
printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\n' >"$tmp/san.ext"
openssl x509 -req -in "$tmp/server.csr" -CA "$tmp/ca.crt" -CAkey "$tmp/ca.key" -CAcreateserial -days 1 \
  -extfile "$tmp/san.ext" -out "$tmp/server.crt" 2>/dev/null
chmod 644 "$tmp/server.key"
# Another CA, that did not sign the broker's certificate.
openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj "/CN=some other CA" \
  -keyout "$tmp/other.key" -out "$tmp/other.crt" 2>/dev/null

mosquitto_passwd -b -c "$tmp/passwd" camera 'correct horse' 2>/dev/null
chmod 600 "$tmp/passwd"
printf 'correct horse\n' >"$tmp/good.pw"
printf 'wrong\n' >"$tmp/bad.pw"
chmod 600 "$tmp/good.pw" "$tmp/bad.pw"
p_pw=$(free_port)
p_tls=$(free_port)
p_sub=$(free_port)
cat >"$tmp/broker.conf" <<CONF
per_listener_settings true
listener $p_pw 127.0.0.1
allow_anonymous false
password_file $tmp/passwd
listener $p_tls 127.0.0.1
allow_anonymous false
password_file $tmp/passwd
cafile $tmp/ca.crt
certfile $tmp/server.crt
keyfile $tmp/server.key
listener $p_sub 127.0.0.1
allow_anonymous true
CONF
start_broker "$tmp/broker.conf" "$tmp/broker.log"
mosquitto_sub -p "$p_sub" -q 1 -v -t 'actiond/+/events' >"$tmp/sub.txt" &
pids+=($!)
sleep 0.3

daemon_config "$tmp/pw.toml" cam-pw "$p_pw" "username = \"camera\"
password_file = \"$tmp/good.pw\""
daemon_config "$tmp/tls.toml" cam-tls "$p_tls" "username = \"camera\"
password_file = \"$tmp/good.pw\"
[mqtt.tls]
ca_file = \"$tmp/ca.crt\""
sed -i 's/^host = "127.0.0.1"/host = "localhost"/' "$tmp/tls.toml"
daemon_config "$tmp/bad.toml" cam-bad "$p_pw" "username = \"camera\"
password_file = \"$tmp/bad.pw\""
daemon_config "$tmp/badca.toml" cam-badca "$p_tls" "username = \"camera\"
password_file = \"$tmp/good.pw\"
[mqtt.tls]
ca_file = \"$tmp/other.crt\""
sed -i 's/^host = "127.0.0.1"/host = "localhost"/' "$tmp/badca.toml"
for n in pw tls bad badca; do
  "$build_dir/actiond" --config "$tmp/$n.toml" >"$tmp/$n.out" 2>"$tmp/$n.err" &
  pids+=($!)
done
wait_for 60 "events of the password daemon" grep -q '^actiond/cam-pw/events ' "$tmp/sub.txt"
wait_for 60 "events of the TLS daemon" grep -q '^actiond/cam-tls/events ' "$tmp/sub.txt"
wait_for 30 "the refusal of the wrong password" grep -q "refused the connection" "$tmp/bad.err"
wait_for 30 "the TLS failure of the untrusted certificate" grep -q "cannot connect" "$tmp/badca.err"
if grep -q '^actiond/cam-bad/' "$tmp/sub.txt"; then echo "FAIL: the wrong password published"; exit 1; fi
if grep -q '^actiond/cam-badca/' "$tmp/sub.txt"; then echo "FAIL: a broker with an untrusted certificate got events"; exit 1; fi
grep -q "(TLS)" "$tmp/tls.err" || { echo "FAIL: the TLS daemon does not say TLS"; cat "$tmp/tls.err"; exit 1; }
[ "$(grep -c "refused the connection" "$tmp/bad.err")" -eq 1 ] || { echo "FAIL: the refusal is logged more than once"; exit 1; }
grep -q '"id"' "$tmp/bad.out" || { echo "FAIL: the refused daemon stopped producing events"; exit 1; }

# A password file others may read is refused before anything starts, naming the key.
chmod 644 "$tmp/good.pw"
if "$build_dir/actiond" --config "$tmp/pw.toml" >/dev/null 2>"$tmp/perm.err"; then
  echo "FAIL: a world-readable password file was accepted"; exit 1
fi
grep -q "mqtt.password_file" "$tmp/perm.err" || { echo "FAIL: the error does not name the key"; cat "$tmp/perm.err"; exit 1; }
echo "mqtt_auth: ok (password, TLS with a verified certificate, wrong password refused)"
