#include "actiond/io/image_file.hpp"

#include "actiond/core/error.hpp"
#include "actiond/io/crc32.hpp"

#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_FAILURE_USERMSG
// stb is third-party C: its own warnings are not ours to fix.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-but-set-variable"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#include <stb_image.h>
#include <stb_image_write.h>
#pragma GCC diagnostic pop

#include <cstring>

namespace actiond::io {

Image8 read_image8(const std::string& path, int want_channels) {
  int w = 0, h = 0, n = 0;
  stbi_uc* p = stbi_load(path.c_str(), &w, &h, &n, want_channels);
  if (!p) throw InputError("cannot read image '" + path + "': " + stbi_failure_reason());
  Image8 img{w, h, want_channels, {}};
  img.data.assign(p, p + size_t(w) * h * want_channels);
  stbi_image_free(p);
  return img;
}

Image16 read_png16(const std::string& path) {
  int w = 0, h = 0, n = 0;
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw InputError("cannot open image '" + path + "'");
  bool is16 = stbi_is_16_bit_from_file(f);
  std::fclose(f);
  if (!is16) throw InputError("image '" + path + "' is not a 16-bit PNG (depth images must be 16-bit)");
  stbi_us* p = stbi_load_16(path.c_str(), &w, &h, &n, 1);
  if (!p) throw InputError("cannot read image '" + path + "': " + stbi_failure_reason());
  Image16 img{w, h, {}};
  img.data.assign(p, p + size_t(w) * h);
  stbi_image_free(p);
  return img;
}

void write_png(const std::string& path, const Image8& img) {
  if (!stbi_write_png(path.c_str(), img.width, img.height, img.channels, img.data.data(),
                      img.width * img.channels))
    throw InputError("cannot write image '" + path + "'");
}

void write_png16(const std::string& path, const Image16& img) {
  // stb writes 8-bit PNG only; a 16-bit grey PNG is small enough to write by hand (stored zlib).
  // Byte order in PNG is big-endian.
  std::vector<uint8_t> raw;
  raw.reserve(size_t(img.height) * (1 + img.width * 2));
  for (int y = 0; y < img.height; ++y) {
    raw.push_back(0);  // filter: none
    for (int x = 0; x < img.width; ++x) {
      uint16_t v = img.data[size_t(y) * img.width + x];
      raw.push_back(uint8_t(v >> 8));
      raw.push_back(uint8_t(v & 0xff));
    }
  }
  int zlen = 0;
  unsigned char* z = stbi_zlib_compress(raw.data(), int(raw.size()), &zlen, 6);
  if (!z) throw InputError("cannot compress image '" + path + "'");
  std::vector<uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  auto be32 = [&](uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) out.push_back(uint8_t(v >> s));
  };
  auto chunk = [&](const char* type, const uint8_t* d, size_t n) {
    be32(uint32_t(n));
    size_t start = out.size();
    out.insert(out.end(), type, type + 4);
    out.insert(out.end(), d, d + n);
    be32(io::crc32(&out[start], n + 4));
  };
  uint8_t ihdr[13];
  for (int i = 0; i < 4; ++i) ihdr[i] = uint8_t(uint32_t(img.width) >> (24 - 8 * i));
  for (int i = 0; i < 4; ++i) ihdr[4 + i] = uint8_t(uint32_t(img.height) >> (24 - 8 * i));
  ihdr[8] = 16, ihdr[9] = 0, ihdr[10] = 0, ihdr[11] = 0, ihdr[12] = 0;  // 16-bit grey
  chunk("IHDR", ihdr, 13);
  chunk("IDAT", z, size_t(zlen));
  chunk("IEND", nullptr, 0);
  STBIW_FREE(z);
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f || std::fwrite(out.data(), 1, out.size(), f) != out.size()) {
    if (f) std::fclose(f);
    throw InputError("cannot write image '" + path + "'");
  }
  std::fclose(f);
}

}  // namespace actiond::io
