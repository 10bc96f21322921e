// libFuzzer target for the PCD reader (CMake option ACTIOND_FUZZ, clang): the input is a whole
// .pcd file in memory. Parsing must end in a cloud or an InputError, never a crash, a sanitizer
// report or an allocation the file size does not justify. Seed it with real files, e.g.
//   mkdir corpus && cp ../shared/data/pcd-desk/*.pcd corpus/ && ./fuzz_pcd_reader corpus -max_len=4000000
#include "actiond/core/error.hpp"
#include "actiond/io/pcd_reader.hpp"

#include <cstdint>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static actiond::io::PcdReader reader;  // reused, as PcdSource reuses it
  static actiond::PointCloud cloud;
  try {
    reader.parse(data, size, "fuzz.pcd", cloud);
    if (cloud.size() != reader.header().points) __builtin_trap();
  } catch (const actiond::InputError&) {
  }
  // The LZF decoder alone, into a small fixed buffer: must never write past it.
  static std::vector<uint8_t> out(4096);
  size_t at = 0;
  long n = actiond::io::lzf_decompress(data, size, out.data(), out.size(), &at);
  if (n > long(out.size()) || (n < 0 && at >= size)) __builtin_trap();
  return 0;
}
