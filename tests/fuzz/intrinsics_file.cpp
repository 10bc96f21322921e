// libFuzzer target for intrinsics files next to recorded data (Open3D JSON, OpenCV FileStorage
// XML) read by the seq: and tum: sources (CMake option ACTIOND_FUZZ, clang). The first input byte
// picks the format. One scratch file per process.
//   ./fuzz_intrinsics_file -max_len=4096
#include "actiond/core/error.hpp"
#include "actiond/io/intrinsics_file.hpp"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const std::string path = "/tmp/fuzz_intrinsics_" + std::to_string(getpid());
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data + 1, 1, size - 1, f);
  std::fclose(f);
  try {
    actiond::CameraIntrinsics k = data[0] & 1 ? actiond::io::read_intrinsics_json(path)
                                              : actiond::io::read_opencv_intrinsics_xml(path, "intrinsic", 640, 480);
    if (!k.valid()) __builtin_trap();
  } catch (const actiond::InputError&) {
  }
  return 0;
}
