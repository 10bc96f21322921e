#pragma once
// sd_notify(3) without libsystemd: a datagram to $NOTIFY_SOCKET (a path, or an abstract socket
// name when it starts with '@'). The app sends READY=1 once serving, WATCHDOG=1 at half the
// watchdog period, RELOADING=1 / READY=1 around a SIGHUP reload, STOPPING=1 at shutdown and
// STATUS=... lines for `systemctl status`.
#include <chrono>
#include <optional>
#include <string>

namespace actiond::service {

// Sends `state` (e.g. "READY=1\nSTATUS=serving"); false when not run by systemd (no
// $NOTIFY_SOCKET) or when sending failed. Never throws; safe from any thread.
bool sd_notify(const std::string& state);
// The watchdog period systemd expects ($WATCHDOG_USEC, when $WATCHDOG_PID is unset or ours).
std::optional<std::chrono::microseconds> sd_watchdog_interval();

}  // namespace actiond::service
