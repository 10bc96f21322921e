#pragma once
// The daemon on a thread of the test process, on a synthetic camera, with its /health polled.
#include "actiond/app/config.hpp"
#include "actiond/app/daemon.hpp"
#include "service/net_client.hpp"
#include "test_support.hpp"

#include <nlohmann/json.hpp>

#include <csignal>
#include <functional>
#include <thread>

namespace actiond::test {

inline int free_port() {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

struct Health {
  int status = 0;
  nlohmann::json j;
};

inline Health health(int port) {
  Health h;
  try {
    auto r = test::http_get(port, "/api/v1/health");
    h.status = r.status;
    h.j = nlohmann::json::parse(r.body, nullptr, false);
  } catch (...) {
  }
  return h;
}

// Polls /health until `pred` holds (or the timeout); returns the last answer.
inline Health wait_health(int port, const std::function<bool(const Health&)>& pred, int timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
  Health h;
  while (std::chrono::steady_clock::now() < end) {
    h = health(port);
    if (h.status && pred(h)) return h;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return h;
}

inline std::string camera(const Health& h) { return h.j.is_object() ? h.j.value("camera", "") : ""; }
inline double fps(const Health& h) { return h.j.is_object() ? h.j.value("fps", -1.0) : -1.0; }

// The daemon on a thread, stopped (as by SIGTERM) when this goes.
struct DaemonThread {
  int port = free_port();
  int rc = -1;
  std::thread t;
  // `store` "" = a fresh store in a scratch folder named `name`.
  DaemonThread(const std::string& input, const std::string& name, const std::string& store = "") {
    app::RunOptions run;
    run.input = input;
    app::Config c = app::effective_config(run);
    c.service.listen = "127.0.0.1:" + std::to_string(port);
    c.service.store_path = store.empty() ? (test::scratch_dir(name) / "events.db").string() : store;
    c.general.log_level = "warn";
    t = std::thread([this, c, run] { rc = app::run_daemon(c, run); });
  }
  ~DaemonThread() {
    std::raise(SIGTERM);  // run_daemon's handler: stops the loop
    t.join();
  }
};


}  // namespace actiond::test
