#include "openni_runtime.hpp"

#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"

#include <OpenNI.h>

#include <cstdlib>
#include <mutex>
#include <string>

namespace actiond::io {
namespace {
std::mutex g_mutex;
int g_users = 0;
bool g_initialised = false;
bool g_exiting = false;  // the process is exiting: the last runtime to go shuts OpenNI2 down
thread_local std::string t_error;

// Caller holds g_mutex.
void shutdown_locked() {
  if (!g_initialised) return;
  openni::OpenNI::shutdown();
  g_initialised = false;
}

// Registered with atexit() at the first initialisation. A source still open here (one held by a
// static object, destroyed after atexit handlers registered before it) shuts OpenNI2 down from
// its own destructor instead, so OpenNI2 goes down exactly once, after its last user. Nothing is
// logged: the loggers may already be gone.
void shutdown_at_exit() {
  std::lock_guard lock(g_mutex);
  g_exiting = true;
  if (g_users == 0) shutdown_locked();
}
}  // namespace

const char* openni_extended_error_cstr() {
  std::string s = openni::OpenNI::getExtendedError();
  // OpenNI prefixes lines with tabs and ends them with newlines; keep one line.
  std::string clean;
  for (char c : s) {
    if (c == '\n' || c == '\t') {
      if (!clean.empty() && clean.back() != ' ') clean += ' ';
    } else {
      clean += c;
    }
  }
  while (!clean.empty() && clean.back() == ' ') clean.pop_back();
  t_error = clean.empty() ? "no details from OpenNI2" : clean;
  return t_error.c_str();
}

OpenNiRuntime::OpenNiRuntime() {
  std::lock_guard lock(g_mutex);
  if (!g_initialised) {
    if (openni::OpenNI::initialize() != openni::STATUS_OK)
      throw InputError(std::string("OpenNI2: initialize failed (drivers are looked for next to libOpenNI2.so, "
                                   "in OpenNI2/Drivers): ") +
                       openni_extended_error_cstr());
    const auto v = openni::OpenNI::getVersion();
    log::get("io")->debug("OpenNI2 {}.{}.{}.{} initialised", v.major, v.minor, v.maintenance, v.build);
    static const bool registered = std::atexit(shutdown_at_exit) == 0;
    (void)registered;
    g_initialised = true;
  }
  ++g_users;
}

// The last user does not shut OpenNI2 down while the process runs: a reconnect closes the only
// source and opens a new one at once, and initialising OpenNI2 2.2 again after a shutdown crashed
// in our tests. So OpenNI2 is initialised once per process, on first use, and shut down once at
// exit (OpenNI::shutdown() closes what is left and unloads the drivers); devices and streams are
// still closed by their owners, so a camera is released as soon as its source is destroyed.
OpenNiRuntime::~OpenNiRuntime() {
  std::lock_guard lock(g_mutex);
  if (--g_users == 0 && g_exiting) shutdown_locked();
}

int OpenNiRuntime::users() {
  std::lock_guard lock(g_mutex);
  return g_users;
}

}  // namespace actiond::io
