#include "actiond/io/image_sequence_source.hpp"

#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/io/image_file.hpp"
#include "actiond/io/intrinsics_file.hpp"
#include "uri_option.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

namespace fs = std::filesystem;

namespace actiond::io {
namespace {

bool all_digits(const std::string& s) {
  return !s.empty() && s.size() <= 19 && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}
std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(uint8_t(c)));
  return s;
}

}  // namespace

ImageSequenceParams ImageSequenceParams::from_uri(const std::map<std::string, std::string>& o) {
  ImageSequenceParams p;
  const std::string src = "seq source";
  p.fps = detail::uri_number(o, "fps", p.fps, 0.001, 10000, src);
  p.number_unit_s = detail::uri_number(o, "number_unit_s", p.number_unit_s, 0, 1e6, src);
  p.depth_unit_m = float(detail::uri_number(o, "depth_unit_m", p.depth_unit_m, 1e-6, 1, src));
  p.mask_threshold = int(detail::uri_number(o, "mask_threshold", p.mask_threshold, 1, 255, src));
  return p;
}

ImageSequenceSource::ImageSequenceSource(const std::string& dir, const SourceOptions& options,
                                         const ImageSequenceParams& params)
    : dir_(dir), options_(options), params_(params) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError("image sequence '" + dir + "': not a folder");
  if (!(params.fps > 0) || params.number_unit_s < 0)
    throw InputError("image sequence '" + dir + "': fps must be > 0 and number_unit_s >= 0");
  std::map<std::string, Item> by_stem;
  std::map<std::string, std::string> cameras;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    const std::string ext = lower(entry.path().extension().string());
    std::string stem = entry.path().stem().string();
    std::string role;
    if (size_t us = stem.rfind('_'); us != std::string::npos) role = stem.substr(us + 1), stem = stem.substr(0, us);
    if (!all_digits(stem)) continue;
    const std::string path = entry.path().string();
    const bool image = ext == ".png" || ext == ".jpg" || ext == ".jpeg";
    if (role.empty() && image) {
      by_stem[stem].color = path;
    } else if (role == "depth" && ext == ".png") {
      by_stem[stem].depth = path;
    } else if (role == "mask" && image) {
      by_stem[stem].mask = path;
    } else if (role == "camera" && ext == ".xml") {
      cameras[stem] = path;
    }
  }
  if (ec) throw InputError("image sequence '" + dir + "': cannot list the folder: " + ec.message());
  size_t n_color = 0, n_mask = 0;
  for (auto& [stem, item] : by_stem) {
    if (item.depth.empty())
      throw InputError("image sequence '" + dir + "': " + fs::path(item.color.empty() ? item.mask : item.color)
                                                                .filename()
                                                                .string() +
                       " has no " + stem + "_depth.png");
    item.number = std::stoull(stem);
    n_color += !item.color.empty(), n_mask += !item.mask.empty();
    items_.push_back(item);
  }
  if (items_.empty())
    throw InputError("image sequence '" + dir + "': no frames (expected NNNN_depth.png with NNNN.jpg or .png)");
  std::sort(items_.begin(), items_.end(), [](const Item& a, const Item& b) {
    return a.number != b.number ? a.number < b.number : a.depth < b.depth;
  });
  for (size_t i = 1; i < items_.size(); ++i)
    if (items_[i].number == items_[i - 1].number)
      throw InputError("image sequence '" + dir + "': two frames numbered " + std::to_string(items_[i].number) + " (" +
                       fs::path(items_[i - 1].depth).filename().string() + ", " +
                       fs::path(items_[i].depth).filename().string() + ")");
  // Either every frame has colour (a mask) or none: a hole is a broken copy, not a feature.
  auto require_all = [&](size_t count, std::string Item::*member, const char* what) {
    if (count == 0 || count == items_.size()) return;
    for (const Item& it : items_)
      if ((it.*member).empty())
        throw InputError("image sequence '" + dir + "': " + std::to_string(count) + " of " +
                         std::to_string(items_.size()) + " frames have a " + what + " image, but " +
                         fs::path(it.depth).filename().string() + " has none");
  };
  require_all(n_color, &Item::color, "colour");
  require_all(n_mask, &Item::mask, "mask");
  has_color_ = n_color > 0, has_masks_ = n_mask > 0;

  // The first frame fixes the size; every other frame must match it.
  const Image16 first = read_png16(items_[0].depth);
  if (first.width <= 0 || first.height <= 0) throw InputError("image sequence: '" + items_[0].depth + "' is empty");
  const std::string stem0 = fs::path(items_[0].depth).stem().string();
  const std::string cam0 = stem0.substr(0, stem0.rfind('_'));
  auto existing = [&](const char* name) {
    fs::path p = fs::path(dir) / name;
    return fs::exists(p) ? p.string() : std::string();
  };
  std::string source;
  if (auto it = cameras.find(cam0); it != cameras.end()) {
    intrinsics_ = read_opencv_intrinsics_xml(it->second, "intrinsic", first.width, first.height);
    source = it->second;
  } else if (std::string p = existing("camera.xml"); !p.empty() || !(p = existing("intrinsics.xml")).empty()) {
    intrinsics_ = read_opencv_intrinsics_xml(p, "intrinsic", first.width, first.height);
    source = p;
  } else if (std::string q = existing("intrinsics.json"); !q.empty() || !(q = existing("camera.json")).empty()) {
    intrinsics_ = read_intrinsics_json(q);
    source = q;
    if (intrinsics_.width != first.width || intrinsics_.height != first.height)
      throw InputError("image sequence '" + dir + "': " + q + " is for " + std::to_string(intrinsics_.width) + "x" +
                       std::to_string(intrinsics_.height) + " images, the depth images are " +
                       std::to_string(first.width) + "x" + std::to_string(first.height));
  } else {
    intrinsics_ = CameraIntrinsics{}.scaled(first.width, first.height);
    source = "Kinect nominal defaults";
  }
  log::get("io")->info("image sequence {}: {} frames {}x{}{}{}, intrinsics from {}", dir, items_.size(), first.width,
                       first.height, has_color_ ? ", colour" : "", has_masks_ ? ", person masks" : "", source);
}

double ImageSequenceSource::nominal_fps() const {
  if (params_.number_unit_s > 0 && items_.size() > 1) {
    double span = double(items_.back().number - items_.front().number) * params_.number_unit_s;
    if (span > 0) return double(items_.size() - 1) / span;
  }
  return params_.fps;
}

std::string ImageSequenceSource::describe() const {
  return "seq:" + dir_ + " (" + std::to_string(items_.size()) + " frames)";
}

int64_t ImageSequenceSource::timestamp_ns(size_t i) const {
  const double t = params_.number_unit_s > 0 ? double(items_[i].number) * params_.number_unit_s
                                             : double(items_[i].number) / params_.fps;
  return int64_t(std::llround(t * 1e9)) + loop_offset_ns_;
}

void ImageSequenceSource::seek(size_t i) {
  pos_ = std::min(i, items_.size());
  loop_offset_ns_ = 0;
  pacer_.reset();
}

ReadStatus ImageSequenceSource::next(Frame& out) {
  if (pos_ >= items_.size()) {
    if (!options_.loop) return ReadStatus::End;
    // Times continue across the restart: one sequence span plus one frame period.
    const double period_ns = 1e9 / nominal_fps();
    loop_offset_ns_ += timestamp_ns(items_.size() - 1) - timestamp_ns(0) + int64_t(period_ns);
    pos_ = 0;
  }
  const int64_t t = timestamp_ns(pos_);
  if (options_.paced && !pacer_.wait_until(t, int64_t(2e9 / nominal_fps()) + 100000000)) return ReadStatus::Timeout;
  try {
    read_item(items_[pos_], out);
  } catch (const InputError& e) {
    error_ = e.what();
    ++pos_;  // a bad file is skipped on the next call, not retried forever
    return ReadStatus::Error;
  }
  out.timestamp_ns = t;
  out.index = delivered_++;
  ++pos_;
  return ReadStatus::Frame;
}

void ImageSequenceSource::read_item(const Item& item, Frame& out) {
  const int w = intrinsics_.width, h = intrinsics_.height;
  auto check_size = [&](const std::string& path, int iw, int ih) {
    if (iw != w || ih != h)
      throw InputError("image sequence: '" + path + "' is " + std::to_string(iw) + "x" + std::to_string(ih) +
                       ", the sequence is " + std::to_string(w) + "x" + std::to_string(h));
  };
  Image16 depth = read_png16(item.depth);
  check_size(item.depth, depth.width, depth.height);
  out.depth.width = w, out.depth.height = h, out.depth.unit_m = params_.depth_unit_m;
  out.depth.data.swap(depth.data);
  if (has_color_) {
    Image8 color = read_image8(item.color, 3);
    check_size(item.color, color.width, color.height);
    out.color.width = w, out.color.height = h;
    out.color.data.swap(color.data);
  } else {
    out.color = ColorImage{};
  }
  out.truth.people.clear();
  out.truth.flow.clear();
  out.truth.instance.clear();
  if (has_masks_) {
    Image8 mask = read_image8(item.mask, 1);
    check_size(item.mask, mask.width, mask.height);
    out.truth.instance.resize(mask.data.size());
    bool any = false;
    for (size_t i = 0; i < mask.data.size(); ++i) {
      const bool person = mask.data[i] >= params_.mask_threshold;  // JPEG ringing stays below the threshold
      out.truth.instance[i] = person;
      any |= person;
    }
    if (any) out.truth.people.push_back(PersonTruth{1, "", {}});
  }
}

}  // namespace actiond::io
