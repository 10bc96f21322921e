// libFuzzer target for the MAT-file reader behind `actiond-import msr3d` (CMake option
// ACTIOND_FUZZ, clang): the input is a whole MAT-file in memory. Parsing must end in an array or an
// InputError, never a crash or a sanitizer report. Seed it with real files, e.g.
//   mkdir corpus && cp ../shared/data/msr-action3d/depth/a0[1-3]_s01_e01_sdepth.mat corpus/
//   ./fuzz_mat_file corpus -max_len=200000
#include "actiond/core/error.hpp"
#include "actiond/io/mat_file.hpp"

#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    actiond::io::MatArray a = actiond::io::parse_mat_variable(data, size, "fuzz.mat", "depth");
    size_t n = 1;
    for (size_t d : a.dims) n *= d;
    if (n != a.values.size()) __builtin_trap();
  } catch (const actiond::InputError&) {
  }
  return 0;
}
