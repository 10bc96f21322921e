// The daemon's status tells the truth (issue #24 rows 2, 3 and 5): /health through a camera stall
// and its recovery, through an unplug and the reconnect, and after the input ended; `fps` is a
// recent rate (0 when nothing flows); the loop does not spin once the input has ended. The daemon
// runs on a thread of this process on a synthetic camera (small, one person).
#include "daemon_fixture.hpp"

#include <doctest/doctest.h>

#include <sys/resource.h>

using namespace actiond;
using namespace actiond::test;

TEST_CASE("daemon status: a camera stall is reported (503, fps 0) and the recovery too") {
  DaemonThread d("synth:people=1,size=320x240,seed=3,stall_after=2,stall_for=6", "daemon_stall");
  auto h = wait_health(d.port, [](const Health& h) { return camera(h) == "connected" && fps(h) > 0; }, 60);
  REQUIRE(camera(h) == "connected");
  CHECK(h.status == 200);
  // A 30 fps camera: a rate over wall time, near what it delivers (the old figure, frames over busy
  // seconds, read 133-790 here); the first seconds' window is short, so a catch-up burst of the
  // synthetic camera reads a little above 30 (36.2 seen under ASan).
  CHECK(fps(h) <= 45.0);
  h = wait_health(d.port, [](const Health& h) { return camera(h) == "stalled"; }, 30);
  CHECK(camera(h) == "stalled");
  CHECK(h.status == 503);
  CHECK(h.j.value("status", "") == "degraded");
  CHECK(fps(h) == 0.0);
  h = wait_health(d.port, [](const Health& h) { return camera(h) == "connected"; }, 30);
  CHECK(camera(h) == "connected");
  CHECK(h.status == 200);
  CHECK(h.j.value("status", "") == "ok");
}

TEST_CASE("daemon status: an unplugged camera is reconnecting (503), and connected (200) once it is back") {
  DaemonThread d("synth:people=1,size=320x240,seed=3,unplug_after=2,unplug_for=4", "daemon_unplug");
  auto h = wait_health(d.port, [](const Health& h) { return camera(h) == "connected"; }, 60);
  REQUIRE(camera(h) == "connected");
  h = wait_health(d.port, [](const Health& h) { return camera(h) == "reconnecting"; }, 30);
  CHECK(camera(h) == "reconnecting");
  CHECK(h.status == 503);
  h = wait_health(d.port, [](const Health& h) { return camera(h) == "connected"; }, 30);
  CHECK(camera(h) == "connected");
  CHECK(h.status == 200);
}

TEST_CASE("daemon status: after the input ended, fps is 0 and the process is idle (no busy loop)") {
  DaemonThread d("synth:people=1,size=320x240,seed=3,seconds=2", "daemon_ended");
  auto h = wait_health(d.port, [](const Health& h) { return camera(h) == "ended"; }, 90);
  REQUIRE(camera(h) == "ended");
  CHECK(h.status == 200);
  CHECK(fps(h) == 0.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  rusage a{}, b{};
  getrusage(RUSAGE_SELF, &a);
  std::this_thread::sleep_for(std::chrono::seconds(2));
  getrusage(RUSAGE_SELF, &b);
  auto secs = [](const timeval& t) { return double(t.tv_sec) + t.tv_usec * 1e-6; };
  const double cpu = secs(b.ru_utime) + secs(b.ru_stime) - secs(a.ru_utime) - secs(a.ru_stime);
  MESSAGE("CPU over 2 s of idle serving: " << cpu << " s");
  CHECK(cpu < 0.1);
}
