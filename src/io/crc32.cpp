#include "actiond/io/crc32.hpp"

#include <zlib.h>

namespace actiond::io {

// zlib's CRC-32 (braided, several bytes per step): the same polynomial and conditioning as PNG and
// gzip, so `zlib.crc32(payload)` in Python checks a block.
uint32_t crc32(const void* data, size_t size, uint32_t crc) {
  return uint32_t(crc32_z(crc, static_cast<const Bytef*>(data), size));
}

}  // namespace actiond::io
