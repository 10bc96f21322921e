#pragma once
// PNG / JPEG files through stb: 8-bit RGB or grey, and 16-bit grey PNG (depth).
#include <cstdint>
#include <string>
#include <vector>

namespace actiond::io {

struct Image8 {
  int width = 0, height = 0, channels = 0;  // channels: 1 (grey) or 3 (RGB)
  std::vector<uint8_t> data;
};
struct Image16 {
  int width = 0, height = 0;
  std::vector<uint16_t> data;
};

// Throw InputError naming the file when it is missing, unreadable or of another kind.
Image8 read_image8(const std::string& path, int want_channels);  // want_channels 1 or 3
Image16 read_png16(const std::string& path);                       // 16-bit grey PNG
void write_png(const std::string& path, const Image8& image);
void write_png16(const std::string& path, const Image16& image);

}  // namespace actiond::io
