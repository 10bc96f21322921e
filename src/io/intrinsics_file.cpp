#include "actiond/io/intrinsics_file.hpp"

#include "actiond/core/error.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

namespace actiond::io {
namespace {

std::string slurp(const std::string& path, const char* what) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(std::string("cannot open ") + what + " '" + path + "'");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void check(const CameraIntrinsics& k, const std::string& path) {
  if (!k.valid() || k.width > 100000 || k.height > 100000 || !std::isfinite(k.fx) || !std::isfinite(k.fy) ||
      !std::isfinite(k.cx) || !std::isfinite(k.cy))
    throw InputError("intrinsics file '" + path + "': expected width, height, fx, fy > 0 (got " +
                     std::to_string(k.width) + "x" + std::to_string(k.height) + ", fx " + std::to_string(k.fx) +
                     ", fy " + std::to_string(k.fy) + ")");
}

}  // namespace

CameraIntrinsics read_intrinsics_json(const std::string& path) {
  const std::string text = slurp(path, "intrinsics file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError("intrinsics file '" + path + "': not valid JSON: " + e.what());
  }
  CameraIntrinsics k;
  try {
    if (!j.is_object()) throw InputError("intrinsics file '" + path + "': expected a JSON object");
    // Sizes read as numbers and range-checked before the conversion to int.
    auto size = [&](const char* key) {
      const double v = j.at(key).get<double>();
      if (!(v >= 1 && v <= 100000) || v != std::floor(v))
        throw InputError("intrinsics file '" + path + "': " + key + " must be a whole number in [1, 100000]");
      return int(v);
    };
    k.width = size("width");
    k.height = size("height");
    if (j.contains("intrinsic_matrix")) {
      auto m = j.at("intrinsic_matrix").get<std::vector<double>>();
      if (m.size() != 9)
        throw InputError("intrinsics file '" + path + "': intrinsic_matrix has " + std::to_string(m.size()) +
                         " values, expected 9 (3x3 column-major)");
      k.fx = m[0], k.fy = m[4], k.cx = m[6], k.cy = m[7];  // column-major, as Open3D writes it
    } else {
      k.fx = j.at("fx").get<double>(), k.fy = j.at("fy").get<double>();
      k.cx = j.at("cx").get<double>(), k.cy = j.at("cy").get<double>();
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError("intrinsics file '" + path +
                     "': expected width, height and intrinsic_matrix (or fx, fy, cx, cy): " + e.what());
  }
  check(k, path);
  return k;
}

CameraIntrinsics read_opencv_intrinsics_xml(const std::string& path, const std::string& key, int width,
                                            int height) {
  const std::string text = slurp(path, "camera file");
  const std::string open = "<" + key;
  size_t at = text.find(open);
  while (at != std::string::npos && text.size() > at + open.size() && text[at + open.size()] != '>' &&
         text[at + open.size()] != ' ')
    at = text.find(open, at + 1);  // skip longer names that start with the key
  if (at == std::string::npos) throw InputError("camera file '" + path + "': no <" + key + "> matrix");
  const size_t end = text.find("</" + key + ">", at);
  if (end == std::string::npos) throw InputError("camera file '" + path + "': <" + key + "> is not closed");
  const std::string node = text.substr(at, end - at);
  auto inner = [&](const std::string& tag) -> std::string {
    size_t a = node.find("<" + tag + ">"), b = node.find("</" + tag + ">");
    if (a == std::string::npos || b == std::string::npos || b < a)
      throw InputError("camera file '" + path + "': <" + key + "> has no <" + tag + ">");
    return node.substr(a + tag.size() + 2, b - a - tag.size() - 2);
  };
  const std::string rows = inner("rows"), cols = inner("cols");
  int nr = 0, nc = 0;
  std::istringstream(rows) >> nr;
  std::istringstream(cols) >> nc;
  if (nr != 3 || nc != 3)
    throw InputError("camera file '" + path + "': <" + key + "> is " + rows + "x" + cols + ", expected 3x3");
  std::istringstream data(inner("data"));
  std::vector<double> m;
  double v;
  while (data >> v) m.push_back(v);
  if (m.size() != 9 || !data.eof())
    throw InputError("camera file '" + path + "': <" + key + "> data holds " + std::to_string(m.size()) +
                     " numbers before any junk, expected 9");
  CameraIntrinsics k{width, height, m[0], m[4], m[2], m[5]};  // row-major
  check(k, path);
  return k;
}

}  // namespace actiond::io
