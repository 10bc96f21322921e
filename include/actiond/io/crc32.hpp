#pragma once
// CRC-32 (IEEE 802.3, the polynomial of zlib, PNG and gzip), so that a .rgbd block can be checked
// with any standard tool (e.g. Python's zlib.crc32).
#include <cstddef>
#include <cstdint>

namespace actiond::io {

// CRC of `size` bytes, continuing from `crc` (0 to start).
uint32_t crc32(const void* data, size_t size, uint32_t crc = 0);

}  // namespace actiond::io
