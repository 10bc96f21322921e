#pragma once
// OpenNI2 keeps process-wide state (OpenNI::initialize / shutdown, loaded drivers). Every user
// holds an OpenNiRuntime (counted, thread-safe): the first one initialises OpenNI2, once per
// process; OpenNI2 is shut down once, at exit, when no source is open any more (see
// openni_runtime.cpp for why not earlier). Private to the io module.

namespace actiond::io {

class OpenNiRuntime {
 public:
  // Throws InputError with OpenNI's extended error when OpenNI2 cannot initialise (no drivers).
  OpenNiRuntime();
  ~OpenNiRuntime();
  OpenNiRuntime(const OpenNiRuntime&) = delete;
  OpenNiRuntime& operator=(const OpenNiRuntime&) = delete;

  static int users();  // for tests: how many runtimes are alive
};

// OpenNI::getExtendedError() without trailing newlines and tabs, or "no details" when empty.
const char* openni_extended_error_cstr();

}  // namespace actiond::io
