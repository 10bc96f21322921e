#include "actiond/app/background_file.hpp"

#include "actiond/io/crc32.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

namespace actiond::app {
namespace {

constexpr char kMagic[8] = {'A', 'C', 'T', 'D', 'B', 'G', '1', '\0'};

void put_u32(std::vector<char>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(char((v >> (8 * i)) & 0xff));
}
uint32_t get_u32(const char* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= uint32_t(uint8_t(p[i])) << (8 * i);
  return v;
}

}  // namespace

std::string resolve_background_path(const perception::BackgroundParams& p) {
  if (p.path == "none") return "";
  if (!p.path.empty()) return p.path;
  if (const char* sd = std::getenv("STATE_DIRECTORY"); sd && *sd) {
    const std::string dir(sd);
    return dir.substr(0, dir.find(':')) + "/background.bin";
  }
  return "";
}

std::string save_background(const std::string& path, const perception::BackgroundModel& model,
                            const std::string& key) {
  std::vector<char> out(kMagic, kMagic + sizeof kMagic);
  put_u32(out, uint32_t(model.cols())), put_u32(out, uint32_t(model.rows())), put_u32(out, uint32_t(model.stride()));
  put_u32(out, uint32_t(key.size()));
  out.insert(out.end(), key.begin(), key.end());
  for (float z : model.depth()) {
    uint32_t bits;
    std::memcpy(&bits, &z, 4);
    put_u32(out, bits);
  }
  put_u32(out, io::crc32(out.data(), out.size()));
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return "cannot write " + tmp + ": " + std::strerror(errno);
    f.write(out.data(), std::streamsize(out.size()));
    if (!f.flush()) return "cannot write " + tmp + ": " + std::strerror(errno);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) return "cannot rename " + tmp + " to " + path + ": " + std::strerror(errno);
  return "";
}

std::string load_background(const std::string& path, perception::BackgroundModel& model, const std::string& key) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return path + ": no saved background (" + std::strerror(errno) + ")";
  const std::vector<char> in((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::string bad = path + ": not a background file of this camera";
  constexpr size_t kHead = sizeof kMagic + 16;
  if (in.size() < kHead + 4 || std::memcmp(in.data(), kMagic, sizeof kMagic) != 0)
    return bad + " (no ACTDBG1 header)";
  if (io::crc32(in.data(), in.size() - 4) != get_u32(in.data() + in.size() - 4)) return bad + " (CRC mismatch: corrupt)";
  const char* p = in.data() + sizeof kMagic;
  const uint32_t cols = get_u32(p), rows = get_u32(p + 4), stride = get_u32(p + 8), key_size = get_u32(p + 12);
  if (in.size() != kHead + key_size + 4 * (size_t(cols) * rows) + 4) return bad + " (truncated or wrong size)";
  if (cols != uint32_t(model.cols()) || rows != uint32_t(model.rows()) || stride != uint32_t(model.stride()))
    return path + ": saved for a " + std::to_string(cols) + "x" + std::to_string(rows) + " grid at stride " +
           std::to_string(stride) + ", this camera has " + std::to_string(model.cols()) + "x" +
           std::to_string(model.rows()) + " at stride " + std::to_string(model.stride());
  const std::string saved_key(p + 16, key_size);
  if (saved_key != key) return path + ": learned from input '" + saved_key + "', not '" + key + "'";
  std::vector<float> depth(size_t(cols) * rows);
  const char* d = p + 16 + key_size;
  for (size_t k = 0; k < depth.size(); ++k) {
    const uint32_t bits = get_u32(d + 4 * k);
    std::memcpy(&depth[k], &bits, 4);
  }
  model.restore(depth);
  return "";
}

}  // namespace actiond::app
