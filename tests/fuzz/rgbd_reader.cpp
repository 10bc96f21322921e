// libFuzzer target for the .rgbd reader (CMake option ACTIOND_FUZZ, clang): the input is a whole
// file. Opening it and reading every frame must end in frames or an InputError, never a crash, a
// sanitizer report or an allocation beyond the sanity limits. Seed it with real files, e.g.
//   mkdir corpus && cp some.rgbd corpus/ && ./fuzz_rgbd_reader corpus -max_len=200000
#include "actiond/core/error.hpp"
#include "actiond/io/rgbd_file.hpp"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // The reader takes a path: one scratch file per process (parallel fuzzing jobs do not collide).
  static const std::string path = "/tmp/fuzz_rgbd_reader_" + std::to_string(getpid()) + ".rgbd";
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    actiond::io::RgbdReader reader(path);
    (void)reader.recovery_note();
    actiond::Frame frame;
    for (size_t i = 0; i < reader.frame_count() && i < 64; ++i) {
      try {
        reader.read(i, frame);
      } catch (const actiond::InputError&) {
      }
    }
  } catch (const actiond::InputError&) {
  }
  return 0;
}
