#include "actiond/service/systemd_notify.hpp"
#include "test_support.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>

using namespace actiond::service;

namespace {
// A datagram socket bound at `name` ('@' = abstract); returns the fd.
int bind_notify_socket(const std::string& name) {
  int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::memcpy(a.sun_path, name.data(), name.size());
  socklen_t len = socklen_t(offsetof(sockaddr_un, sun_path) + name.size());
  if (name[0] == '@') a.sun_path[0] = '\0';
  else len += 1;
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), len) == 0);
  timeval tv{2, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  return fd;
}
std::string receive(int fd) {
  char buf[512];
  ssize_t n = ::recv(fd, buf, sizeof buf, 0);
  return n > 0 ? std::string(buf, size_t(n)) : std::string();
}
}  // namespace

TEST_CASE("sd_notify reaches an abstract and a path socket, and reports when systemd is absent") {
  ::unsetenv("NOTIFY_SOCKET");
  CHECK_FALSE(sd_notify("READY=1"));

  const std::string abstract = "@actiond-test-" + std::to_string(::getpid());
  int a = bind_notify_socket(abstract);
  ::setenv("NOTIFY_SOCKET", abstract.c_str(), 1);
  CHECK(sd_notify("READY=1\nSTATUS=serving"));
  CHECK(receive(a) == "READY=1\nSTATUS=serving");
  ::close(a);

  auto dir = actiond::test::scratch_dir("sd_notify");
  const std::string path = (dir / "notify.sock").string();
  int p = bind_notify_socket(path);
  ::setenv("NOTIFY_SOCKET", path.c_str(), 1);
  CHECK(sd_notify("WATCHDOG=1"));
  CHECK(receive(p) == "WATCHDOG=1");
  ::close(p);
  ::unsetenv("NOTIFY_SOCKET");
}

TEST_CASE("the watchdog interval comes from WATCHDOG_USEC for our pid only") {
  ::setenv("WATCHDOG_USEC", "20000000", 1);
  ::unsetenv("WATCHDOG_PID");
  REQUIRE(sd_watchdog_interval().has_value());
  CHECK(sd_watchdog_interval()->count() == 20000000);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  CHECK(sd_watchdog_interval().has_value());
  ::setenv("WATCHDOG_PID", "1", 1);
  CHECK_FALSE(sd_watchdog_interval().has_value());
  ::unsetenv("WATCHDOG_PID");
  ::setenv("WATCHDOG_USEC", "soon", 1);
  CHECK_FALSE(sd_watchdog_interval().has_value());
  ::unsetenv("WATCHDOG_USEC");
}
