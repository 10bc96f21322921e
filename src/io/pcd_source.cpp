#include "actiond/io/pcd_source.hpp"

#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "uri_option.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

namespace fs = std::filesystem;

namespace actiond::io {

PcdSourceParams PcdSourceParams::from_uri(const std::map<std::string, std::string>& o) {
  PcdSourceParams p;
  const std::string src = "pcd source";
  p.fps = detail::uri_number(o, "fps", p.fps, 0.001, 10000, src);
  p.times_from_names = detail::uri_number(o, "times_from_names", p.times_from_names, 0, 1, src) != 0;
  p.max_fit_rms_px = detail::uri_number(o, "max_fit_rms_px", p.max_fit_rms_px, 0, 1e6, src);
  return p;
}

std::optional<PinholeFit> fit_pinhole(const PointCloud& c) {
  if (!c.organised()) return std::nullopt;
  // Sums for the two independent 1-D regressions col ~ x/z and row ~ y/z.
  double n = 0, sa = 0, saa = 0, su = 0, sau = 0, sb = 0, sbb = 0, sv = 0, sbv = 0;
  for (int row = 0; row < c.height; ++row)
    for (int col = 0; col < c.width; ++col) {
      const size_t i = c.index(row, col);
      if (!c.valid(i) || !(c.z[i] > 0)) continue;
      const double a = double(c.x[i]) / c.z[i], b = double(c.y[i]) / c.z[i];
      n += 1, sa += a, saa += a * a, su += col, sau += a * col;
      sb += b, sbb += b * b, sv += row, sbv += b * row;
    }
  if (n < 100) return std::nullopt;
  const double va = saa - sa * sa / n, vb = sbb - sb * sb / n;
  if (!(va > 1e-12 * n) || !(vb > 1e-12 * n)) return std::nullopt;
  PinholeFit fit;
  CameraIntrinsics& k = fit.intrinsics;
  k.width = c.width, k.height = c.height;
  k.fx = (sau - sa * su / n) / va, k.cx = (su - k.fx * sa) / n;
  k.fy = (sbv - sb * sv / n) / vb, k.cy = (sv - k.fy * sb) / n;
  double ss = 0;
  for (int row = 0; row < c.height; ++row)
    for (int col = 0; col < c.width; ++col) {
      const size_t i = c.index(row, col);
      if (!c.valid(i) || !(c.z[i] > 0)) continue;
      const double du = k.fx * c.x[i] / c.z[i] + k.cx - col, dv = k.fy * c.y[i] / c.z[i] + k.cy - row;
      ss += du * du + dv * dv;
    }
  fit.rms_px = std::sqrt(ss / (2 * n));
  fit.points = size_t(n);
  if (!k.valid()) return std::nullopt;
  return fit;
}

std::optional<int64_t> pcd_name_time_ns(const std::string& filename) {
  // ...YYYYMMDDTHHMMSS[.ffffff].pcd
  const std::string name = fs::path(filename).filename().string();
  if (name.size() < 19 || name.compare(name.size() - 4, 4, ".pcd") != 0) return std::nullopt;
  const std::string stem = name.substr(0, name.size() - 4);
  const size_t t = stem.rfind('T');
  if (t == std::string::npos || t < 8 || stem.size() < t + 7) return std::nullopt;
  auto digits = [&](size_t at, size_t len, long& v) {
    v = 0;
    for (size_t k = at; k < at + len; ++k) {
      if (stem[k] < '0' || stem[k] > '9') return false;
      v = v * 10 + (stem[k] - '0');
    }
    return true;
  };
  long y, mo, d, h, mi, s, frac = 0;
  if (!digits(t - 8, 4, y) || !digits(t - 4, 2, mo) || !digits(t - 2, 2, d) || !digits(t + 1, 2, h) ||
      !digits(t + 3, 2, mi) || !digits(t + 5, 2, s))
    return std::nullopt;
  size_t rest = t + 7;
  long frac_digits = 0;
  if (rest < stem.size()) {
    if (stem[rest] != '.' || stem.size() - rest - 1 > 9 || stem.size() - rest - 1 == 0) return std::nullopt;
    frac_digits = long(stem.size() - rest - 1);
    if (!digits(rest + 1, size_t(frac_digits), frac)) return std::nullopt;
  }
  using namespace std::chrono;
  const year_month_day ymd{year{int(y)}, month{unsigned(mo)}, day{unsigned(d)}};
  if (!ymd.ok() || h > 23 || mi > 59 || s > 60) return std::nullopt;
  for (long k = frac_digits; k < 9; ++k) frac *= 10;
  const auto tp = sys_days{ymd} + hours{h} + minutes{mi} + seconds{s};
  return duration_cast<nanoseconds>(tp.time_since_epoch()).count() + frac;
}

PcdSource::PcdSource(const std::string& path_or_dir, const SourceOptions& options, const PcdSourceParams& params)
    : path_(path_or_dir), options_(options), params_(params) {
  std::error_code ec;
  if (fs::is_directory(path_or_dir, ec)) {
    for (const auto& e : fs::directory_iterator(path_or_dir, ec))
      if (e.is_regular_file() && e.path().extension() == ".pcd") files_.push_back(e.path().string());
    if (ec) throw InputError("PCD folder '" + path_or_dir + "': cannot list it: " + ec.message());
    std::sort(files_.begin(), files_.end());
    if (files_.empty()) throw InputError("PCD folder '" + path_or_dir + "': no .pcd files in it");
  } else if (fs::is_regular_file(path_or_dir, ec)) {
    files_.push_back(path_or_dir);
  } else {
    throw InputError("PCD source '" + path_or_dir + "': no such file or folder");
  }
  if (!(params.fps > 0)) throw InputError("PCD source '" + path_or_dir + "': fps must be > 0");

  // Times from PCL grabber names when every file has one and they increase; else index / fps.
  if (params.times_from_names) {
    std::vector<int64_t> t;
    for (const auto& f : files_)
      if (auto v = pcd_name_time_ns(f)) t.push_back(*v);
    bool ok = t.size() == files_.size();
    for (size_t i = 1; ok && i < t.size(); ++i) ok = t[i] > t[i - 1];
    if (ok)
      for (int64_t v : t) times_ns_.push_back(v - t[0]);
  }
  if (times_ns_.empty())
    for (size_t i = 0; i < files_.size(); ++i) times_ns_.push_back(int64_t(std::llround(double(i) * 1e9 / params.fps)));

  // The first cloud fixes the camera.
  reader_.read(files_[0], cloud_);
  intrinsics_ = params.unorganised_intrinsics;
  std::string how = "unorganised: projected with the default intrinsics";
  if (cloud_.organised()) {
    if (auto fit = fit_pinhole(cloud_); fit && fit->rms_px <= params.max_fit_rms_px) {
      intrinsics_ = fit->intrinsics, grid_ = true, fit_rms_px_ = fit->rms_px;
      how = fmt::format("organised, fitted fx {:.2f} fy {:.2f} cx {:.2f} cy {:.2f} (rms {:.3f} px over {} points)",
                        intrinsics_.fx, intrinsics_.fy, intrinsics_.cx, intrinsics_.cy, fit->rms_px, fit->points);
    } else {
      fit_rms_px_ = fit ? fit->rms_px : -1;
      how = fit ? fmt::format("organised but off a pinhole grid (rms {:.2f} px): projected", fit->rms_px)
                : "organised but too few valid points to fit a camera: projected";
    }
  }
  if (!intrinsics_.valid()) throw InputError("PCD source '" + path_or_dir + "': the default intrinsics are invalid");
  log::get("io")->info("PCD source {}: {} files, {}x{}, {}", path_or_dir, files_.size(), cloud_.width, cloud_.height,
                       how);
}

double PcdSource::nominal_fps() const {
  if (times_ns_.size() > 1 && times_ns_.back() > 0) return double(times_ns_.size() - 1) * 1e9 / times_ns_.back();
  return params_.fps;
}

std::string PcdSource::describe() const { return path_ + " (" + std::to_string(files_.size()) + " PCD files)"; }

void PcdSource::seek(size_t i) {
  pos_ = std::min(i, files_.size());
  loop_offset_ns_ = 0;
  pacer_.reset();
}

ReadStatus PcdSource::next(Frame& out) {
  if (pos_ >= files_.size()) {
    if (!options_.loop) return ReadStatus::End;
    loop_offset_ns_ += times_ns_.back() + int64_t(std::llround(1e9 / nominal_fps()));
    pos_ = 0;
  }
  const int64_t t = times_ns_[pos_] + loop_offset_ns_;
  if (options_.paced && !pacer_.wait_until(t, int64_t(2e9 / nominal_fps()) + 100000000)) return ReadStatus::Timeout;
  const std::string& file = files_[pos_++];
  try {
    reader_.read(file, cloud_);
    to_frame(cloud_, reader_.header().has_color(), file, out);
  } catch (const InputError& e) {
    error_ = e.what();
    return ReadStatus::Error;
  }
  out.timestamp_ns = t;
  out.index = delivered_++;
  return ReadStatus::Frame;
}

void PcdSource::to_frame(const PointCloud& c, bool has_color, const std::string& file, Frame& out) {
  const int w = intrinsics_.width, h = intrinsics_.height;
  out.depth.width = w, out.depth.height = h, out.depth.unit_m = 0.001f;
  out.depth.data.assign(size_t(w) * h, 0);
  if (has_color) {
    out.color.width = w, out.color.height = h;
    out.color.data.assign(size_t(w) * h * 3, 0);
  } else {
    out.color = ColorImage{};
  }
  out.truth = Annotation{};
  // Millimetres; beyond the uint16 range (65.5 m) a point is dropped, not clamped onto a false surface.
  auto depth_mm = [](float z) -> uint16_t {
    if (!(z > 0)) return 0;
    const float mm = std::round(z * 1000.0f);
    return mm >= 1.0f && mm <= 65535.0f ? uint16_t(mm) : 0;
  };
  auto put_color = [&](size_t pixel, size_t i) {
    uint8_t* p = &out.color.data[pixel * 3];
    p[0] = c.r[i], p[1] = c.g[i], p[2] = c.b[i];
  };
  if (grid_) {
    if (c.width != w || c.height != h)
      throw InputError("PCD file '" + file + "': " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                       " cloud in a sequence of " + std::to_string(w) + "x" + std::to_string(h) + " clouds");
    for (size_t i = 0; i < c.size(); ++i) {
      if (!c.valid(i)) continue;
      out.depth.data[i] = depth_mm(c.z[i]);
      if (has_color && out.depth.data[i]) put_color(i, i);
    }
    return;
  }
  // Projection with a z-buffer: the nearest point wins its pixel.
  zbuffer_.assign(size_t(w) * h, std::numeric_limits<float>::infinity());
  const auto& k = intrinsics_;
  for (size_t i = 0; i < c.size(); ++i) {
    if (!c.valid(i) || !(c.z[i] > 0)) continue;
    const double u = k.fx * c.x[i] / c.z[i] + k.cx, v = k.fy * c.y[i] / c.z[i] + k.cy;
    const double col = std::floor(u + 0.5), row = std::floor(v + 0.5);
    if (!(col >= 0 && col < w && row >= 0 && row < h)) continue;
    const size_t pixel = size_t(row) * w + size_t(col);
    const uint16_t mm = depth_mm(c.z[i]);
    if (!mm || !(c.z[i] < zbuffer_[pixel])) continue;
    zbuffer_[pixel] = c.z[i];
    out.depth.data[pixel] = mm;
    if (has_color) put_color(pixel, i);
  }
}

}  // namespace actiond::io
