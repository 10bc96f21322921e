// libFuzzer target for TUM list files (rgb.txt / depth.txt) and their association (CMake option
// ACTIOND_FUZZ, clang). The reader takes a path: one scratch file per process.
//   ./fuzz_tum_list -max_len=4096
#include "actiond/core/error.hpp"
#include "actiond/io/tum_source.hpp"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = "/tmp/fuzz_tum_list_" + std::to_string(getpid()) + ".txt";
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  try {
    auto list = actiond::io::read_tum_list(path);
    auto pairs = actiond::io::associate_tum(list, list, 0.02);
    for (auto [r, d] : pairs)
      if (r >= list.size() || d >= list.size()) __builtin_trap();
  } catch (const actiond::InputError&) {
  }
  return 0;
}
