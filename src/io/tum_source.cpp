#include "actiond/io/tum_source.hpp"

#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/io/image_file.hpp"
#include "actiond/io/intrinsics_file.hpp"
#include "uri_option.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;

namespace actiond::io {

TumParams TumParams::from_uri(const std::map<std::string, std::string>& o) {
  TumParams p;
  p.max_difference_s = detail::uri_number(o, "max_difference_s", p.max_difference_s, 0, 10, "tum source");
  p.depth_unit_m = float(detail::uri_number(o, "depth_unit_m", p.depth_unit_m, 1e-7, 1, "tum source"));
  return p;
}

std::vector<TumEntry> read_tum_list(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw InputError("TUM list '" + path + "': cannot open it");
  std::vector<TumEntry> out;
  std::string line;
  size_t line_no = 0;
  while (std::getline(f, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream ss(line);
    std::string stamp, file, extra;
    ss >> stamp >> file;
    TumEntry e;
    auto r = std::from_chars(stamp.data(), stamp.data() + stamp.size(), e.t);
    if (r.ec != std::errc() || r.ptr != stamp.data() + stamp.size() || !(e.t >= 0 && e.t < 9e9) ||
        file.empty() || (ss >> extra))
      throw InputError("TUM list '" + path + "': line " + std::to_string(line_no) +
                       ": expected 'timestamp filename', found '" + line + "'");
    e.file = file;
    out.push_back(std::move(e));
  }
  if (f.bad()) throw InputError("TUM list '" + path + "': read error");
  std::stable_sort(out.begin(), out.end(), [](const TumEntry& a, const TumEntry& b) { return a.t < b.t; });
  return out;
}

std::vector<std::pair<size_t, size_t>> associate_tum(const std::vector<TumEntry>& rgb,
                                                     const std::vector<TumEntry>& depth, double max_difference_s) {
  // Candidates within the window (both lists are sorted by time), closest first, each image once.
  struct Candidate {
    double diff;
    size_t r, d;
  };
  std::vector<Candidate> cand;
  size_t lo = 0;
  for (size_t r = 0; r < rgb.size(); ++r) {
    while (lo < depth.size() && depth[lo].t < rgb[r].t - max_difference_s) ++lo;
    for (size_t d = lo; d < depth.size() && depth[d].t <= rgb[r].t + max_difference_s; ++d) {
      const double diff = std::abs(rgb[r].t - depth[d].t);
      if (diff < max_difference_s || (max_difference_s == 0 && diff == 0)) cand.push_back({diff, r, d});
    }
  }
  std::stable_sort(cand.begin(), cand.end(), [](const Candidate& a, const Candidate& b) { return a.diff < b.diff; });
  std::vector<char> used_r(rgb.size(), 0), used_d(depth.size(), 0);
  std::vector<std::pair<size_t, size_t>> out;
  for (const auto& c : cand)
    if (!used_r[c.r] && !used_d[c.d]) used_r[c.r] = used_d[c.d] = 1, out.push_back({c.r, c.d});
  std::sort(out.begin(), out.end(), [](auto& a, auto& b) { return a.second < b.second; });
  return out;
}

TumSource::TumSource(const std::string& dir, const SourceOptions& options, const TumParams& params)
    : dir_(dir), options_(options), params_(params) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError("TUM folder '" + dir + "': not a folder");
  const fs::path root(dir);
  if (!fs::exists(root / "depth.txt")) throw InputError("TUM folder '" + dir + "': no depth.txt");
  const auto depth = read_tum_list((root / "depth.txt").string());
  if (depth.empty()) throw InputError("TUM list '" + (root / "depth.txt").string() + "': no entries");
  has_color_ = fs::exists(root / "rgb.txt");
  if (has_color_) {
    const auto rgb = read_tum_list((root / "rgb.txt").string());
    for (auto [r, d] : associate_tum(rgb, depth, params.max_difference_s))
      frames_.push_back({depth[d].t, (root / depth[d].file).string(), (root / rgb[r].file).string()});
    if (frames_.empty())
      throw InputError("TUM folder '" + dir + "': no rgb and depth images within " +
                       std::to_string(params.max_difference_s) + " s of each other (" + std::to_string(rgb.size()) +
                       " rgb, " + std::to_string(depth.size()) + " depth entries)");
  } else {
    for (const auto& e : depth) frames_.push_back({e.t, (root / e.file).string(), ""});
  }
  const Image16 first = read_png16(frames_[0].depth);

  // Intrinsics: a file in the folder, else the camera named by the folder, else the ROS default.
  for (const char* name : {"camera_primesense.json", "camera.json", "intrinsics.json", "camera_intrinsics.json"})
    if (fs::exists(root / name)) {
      intrinsics_ = read_intrinsics_json((root / name).string());
      intrinsics_source_ = (root / name).string();
      if (intrinsics_.width != first.width || intrinsics_.height != first.height)
        throw InputError("TUM folder '" + dir + "': " + name + " is for " + std::to_string(intrinsics_.width) + "x" +
                         std::to_string(intrinsics_.height) + " images, " + frames_[0].depth + " is " +
                         std::to_string(first.width) + "x" + std::to_string(first.height));
      break;
    }
  if (intrinsics_source_.empty()) {
    const std::string folder = fs::absolute(root).lexically_normal().string();
    struct Known {
      const char* key;
      CameraIntrinsics k;
    } known[] = {{"freiburg1", {640, 480, 517.3, 516.5, 318.6, 255.3}},
                 {"freiburg2", {640, 480, 520.9, 521.0, 325.1, 249.7}},
                 {"freiburg3", {640, 480, 535.4, 539.2, 320.1, 247.6}}};
    intrinsics_ = CameraIntrinsics{640, 480, 525.0, 525.0, 319.5, 239.5};
    intrinsics_source_ = "ROS default (TUM's advice for registered depth)";
    for (const auto& kn : known)
      if (folder.find(kn.key) != std::string::npos) intrinsics_ = kn.k, intrinsics_source_ = std::string("TUM ") + kn.key;
    if (first.width != 640 || first.height != 480) intrinsics_ = intrinsics_.scaled(first.width, first.height);
  }
  log::get("io")->info("TUM folder {}: {} frames{}, intrinsics from {}", dir, frames_.size(),
                       has_color_ ? " (rgb + depth)" : " (depth only)", intrinsics_source_);
}

double TumSource::nominal_fps() const {
  if (frames_.size() > 1 && frames_.back().t > frames_.front().t)
    return double(frames_.size() - 1) / (frames_.back().t - frames_.front().t);
  return 30.0;  // the TUM sensor rate
}

std::string TumSource::describe() const { return "tum:" + dir_ + " (" + std::to_string(frames_.size()) + " frames)"; }

void TumSource::seek(size_t i) {
  pos_ = std::min(i, frames_.size());
  loop_offset_ns_ = 0;
  pacer_.reset();
}

ReadStatus TumSource::next(Frame& out) {
  if (pos_ >= frames_.size()) {
    if (!options_.loop) return ReadStatus::End;
    loop_offset_ns_ += int64_t(std::llround((frames_.back().t - frames_.front().t) * 1e9 + 1e9 / nominal_fps()));
    pos_ = 0;
  }
  const Item& item = frames_[pos_++];
  const int64_t t = int64_t(std::llround(item.t * 1e9)) + loop_offset_ns_;
  if (options_.paced && !pacer_.wait_until(t, int64_t(2e9 / nominal_fps()) + 100000000)) {
    --pos_;
    return ReadStatus::Timeout;
  }
  try {
    Image16 depth = read_png16(item.depth);
    if (depth.width != intrinsics_.width || depth.height != intrinsics_.height)
      throw InputError("TUM depth image '" + item.depth + "' is " + std::to_string(depth.width) + "x" +
                       std::to_string(depth.height) + ", expected " + std::to_string(intrinsics_.width) + "x" +
                       std::to_string(intrinsics_.height));
    out.depth.width = depth.width, out.depth.height = depth.height, out.depth.unit_m = params_.depth_unit_m;
    out.depth.data.swap(depth.data);
    if (has_color_) {
      Image8 color = read_image8(item.color, 3);
      if (color.width != depth.width || color.height != depth.height)
        throw InputError("TUM colour image '" + item.color + "' is " + std::to_string(color.width) + "x" +
                         std::to_string(color.height) + ", its depth image " + std::to_string(depth.width) + "x" +
                         std::to_string(depth.height));
      out.color.width = color.width, out.color.height = color.height;
      out.color.data.swap(color.data);
    } else {
      out.color = ColorImage{};
    }
  } catch (const InputError& e) {
    error_ = e.what();
    return ReadStatus::Error;
  }
  out.truth = Annotation{};
  out.timestamp_ns = t;
  out.index = delivered_++;
  return ReadStatus::Frame;
}

}  // namespace actiond::io
