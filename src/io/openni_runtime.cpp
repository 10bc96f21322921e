#include "openni_runtime.hpp"

#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"

#include <OpenNI.h>
#include <dlfcn.h>
#include <link.h>

#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>

namespace actiond::io {
namespace {
std::mutex g_mutex;
int g_users = 0;
bool g_initialised = false;
thread_local std::string t_error;

// Registered with atexit() right after the first initialisation, so it runs before the static
// destructors of the drivers OpenNI2 loaded then (exit runs them in reverse order): shutdown()
// calls into the drivers, which must still be whole. A source still open at this point (one
// held by a static object) keeps OpenNI2 up: shutting down later, from its destructor, crashed
// in the PS1080 driver's already destroyed statics (ASan: double free). Nothing is logged: the
// loggers may already be gone.
// shutdown() also dlclose()s the drivers. The process is exiting, so unloading buys nothing, and
// it costs twice: code of a driver thread that was never joined (Dummy's) would vanish under it,
// and LeakSanitizer could no longer name the drivers in which OpenNI2's own leaks sit (so our
// suppressions, by library, would not apply). So every loaded driver is pinned first.
void pin_drivers() {
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void*) {
        if (info->dlpi_name && std::strstr(info->dlpi_name, "/OpenNI2/Drivers/"))
          dlopen(info->dlpi_name, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);  // a reference never closed
        return 0;
      },
      nullptr);
}

void shutdown_at_exit() {
  std::lock_guard lock(g_mutex);
  if (g_initialised && g_users == 0) {
    pin_drivers();
    openni::OpenNI::shutdown();
    g_initialised = false;
  }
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
      throw InputError(
          std::string("OpenNI2: initialize failed (drivers are looked for next to libOpenNI2.so, "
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
  --g_users;
}

int OpenNiRuntime::users() {
  std::lock_guard lock(g_mutex);
  return g_users;
}

}  // namespace actiond::io
