#include "openni_runtime.hpp"

#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"

#include <OpenNI.h>

#include <mutex>
#include <string>

namespace actiond::io {
namespace {
std::mutex g_mutex;
int g_users = 0;
bool g_initialised = false;
thread_local std::string t_error;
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
    g_initialised = true;
  }
  ++g_users;
}

// The last user does not shut OpenNI2 down: OpenNI::shutdown() unloads the drivers (dlclose)
// while threads they started may still run (Dummy's frame threads are never joined), and
// initialising OpenNI2 2.2 again after a shutdown crashed in our tests. So OpenNI2 is initialised
// once per process, on first use, and stays up; devices and streams are still closed by their
// owners, so a camera is released as soon as its source is destroyed.
OpenNiRuntime::~OpenNiRuntime() {
  std::lock_guard lock(g_mutex);
  --g_users;
}

int OpenNiRuntime::users() {
  std::lock_guard lock(g_mutex);
  return g_users;
}

}  // namespace actiond::io
