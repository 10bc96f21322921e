#include "actiond/io/openni_source.hpp"

#include "actiond/core/clock.hpp"
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "openni_device.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <thread>

namespace actiond::io {
namespace {

using openni::PixelFormat;

const char* pixel_format_name(PixelFormat f) {
  switch (f) {
    case openni::PIXEL_FORMAT_DEPTH_1_MM: return "DEPTH_1_MM";
    case openni::PIXEL_FORMAT_DEPTH_100_UM: return "DEPTH_100_UM";
    case openni::PIXEL_FORMAT_SHIFT_9_2: return "SHIFT_9_2";
    case openni::PIXEL_FORMAT_SHIFT_9_3: return "SHIFT_9_3";
    case openni::PIXEL_FORMAT_RGB888: return "RGB888";
    case openni::PIXEL_FORMAT_YUV422: return "YUV422";
    case openni::PIXEL_FORMAT_GRAY8: return "GRAY8";
    case openni::PIXEL_FORMAT_GRAY16: return "GRAY16";
    case openni::PIXEL_FORMAT_JPEG: return "JPEG";
    case openni::PIXEL_FORMAT_YUYV: return "YUYV";
  }
  return "unknown";
}

std::string mode_text(const openni::VideoMode& m) {
  return std::to_string(m.getResolutionX()) + "x" + std::to_string(m.getResolutionY()) + "@" +
         std::to_string(m.getFps()) + " " + pixel_format_name(m.getPixelFormat());
}

// Rank of a pixel format we can convert (lower is better), or -1.
int depth_format_rank(PixelFormat f) {
  if (f == openni::PIXEL_FORMAT_DEPTH_1_MM) return 0;
  if (f == openni::PIXEL_FORMAT_DEPTH_100_UM) return 1;
  return -1;  // shift formats need the device's shift-to-depth table: not supported
}
int color_format_rank(PixelFormat f) {
  switch (f) {
    case openni::PIXEL_FORMAT_RGB888: return 0;
    case openni::PIXEL_FORMAT_YUV422: return 1;
    case openni::PIXEL_FORMAT_YUYV: return 2;
    case openni::PIXEL_FORMAT_GRAY8: return 3;
    default: return -1;
  }
}

float depth_unit_m(PixelFormat f) { return f == openni::PIXEL_FORMAT_DEPTH_100_UM ? 1e-4f : 1e-3f; }

// The supported mode closest to the request: resolution first, then fps, then pixel format.
bool closest_mode(const openni::SensorInfo* info, const SourceOptions& want, int (*rank)(PixelFormat),
                  openni::VideoMode& best) {
  if (!info) return false;
  const auto& modes = info->getSupportedVideoModes();
  long best_score = -1;
  for (int i = 0; i < modes.getSize(); ++i) {
    const openni::VideoMode& m = modes[i];
    const int r = rank(m.getPixelFormat());
    if (r < 0) continue;
    const long score = (std::labs(long(m.getResolutionX()) - want.width) + std::labs(long(m.getResolutionY()) - want.height)) *
                           1000L +
                       std::labs(long(m.getFps()) - want.fps) * 10L + r;
    if (best_score < 0 || score < best_score) best_score = score, best = m;
  }
  return best_score >= 0;
}

bool same_mode(const openni::VideoMode& a, const openni::VideoMode& b) {
  return a.getResolutionX() == b.getResolutionX() && a.getResolutionY() == b.getResolutionY() &&
         a.getFps() == b.getFps() && a.getPixelFormat() == b.getPixelFormat();
}

uint8_t clamp8(int v) { return static_cast<uint8_t>(v < 0 ? 0 : v > 255 ? 255 : v); }

// ITU-R BT.601 YCbCr to RGB for one pixel.
void yuv_to_rgb(int y, int u, int v, uint8_t* rgb) {
  const int c = y - 16, d = u - 128, e = v - 128;
  rgb[0] = clamp8((298 * c + 409 * e + 128) >> 8);
  rgb[1] = clamp8((298 * c - 100 * d - 208 * e + 128) >> 8);
  rgb[2] = clamp8((298 * c + 516 * d + 128) >> 8);
}

// Colour frame (any supported format) to RGB8 at its own size.
bool convert_color(const openni::VideoFrameRef& f, ColorImage& dst) {
  const int w = f.getWidth(), h = f.getHeight(), stride = f.getStrideInBytes();
  if (dst.width != w || dst.height != h) dst.resize(w, h);
  const auto* src = static_cast<const uint8_t*>(f.getData());
  const PixelFormat fmt = f.getVideoMode().getPixelFormat();
  for (int row = 0; row < h; ++row) {
    const uint8_t* s = src + size_t(row) * stride;
    uint8_t* d = dst.at(row, 0);
    switch (fmt) {
      case openni::PIXEL_FORMAT_RGB888: std::memcpy(d, s, size_t(w) * 3); break;
      case openni::PIXEL_FORMAT_GRAY8:
        for (int x = 0; x < w; ++x) d[3 * x] = d[3 * x + 1] = d[3 * x + 2] = s[x];
        break;
      case openni::PIXEL_FORMAT_YUV422:  // OpenNI's YUV422 is UYVY: U Y0 V Y1
        for (int x = 0; x + 1 < w; x += 2, s += 4) {
          yuv_to_rgb(s[1], s[0], s[2], d + 3 * x);
          yuv_to_rgb(s[3], s[0], s[2], d + 3 * x + 3);
        }
        break;
      case openni::PIXEL_FORMAT_YUYV:  // Y0 U Y1 V
        for (int x = 0; x + 1 < w; x += 2, s += 4) {
          yuv_to_rgb(s[0], s[1], s[3], d + 3 * x);
          yuv_to_rgb(s[2], s[1], s[3], d + 3 * x + 3);
        }
        break;
      default: return false;
    }
  }
  return true;
}

// Nearest-neighbour resampling of colour to the depth size, for devices that cannot register
// (the Frame contract wants equal sizes; the pixels are then only roughly aligned).
void resample_color(const ColorImage& src, int w, int h, ColorImage& dst) {
  if (dst.width != w || dst.height != h) dst.resize(w, h);
  for (int row = 0; row < h; ++row) {
    const int sr = std::min(src.height - 1, int((row + 0.5) * src.height / h));
    for (int col = 0; col < w; ++col) {
      const int sc = std::min(src.width - 1, int((col + 0.5) * src.width / w));
      std::memcpy(dst.at(row, col), src.at(sr, sc), 3);
    }
  }
}

void convert_depth(const openni::VideoFrameRef& f, DepthImage& dst) {
  const int w = f.getWidth(), h = f.getHeight(), stride = f.getStrideInBytes();
  if (dst.width != w || dst.height != h) dst.resize(w, h);
  dst.unit_m = depth_unit_m(f.getVideoMode().getPixelFormat());
  const auto* src = static_cast<const uint8_t*>(f.getData());
  for (int row = 0; row < h; ++row)
    std::memcpy(&dst.data[size_t(row) * w], src + size_t(row) * stride, size_t(w) * sizeof(uint16_t));
}

std::string read_serial(openni::Device& d) {
  char buf[ONI_MAX_STR] = {0};
  int size = sizeof(buf);
  if (d.getProperty(openni::DEVICE_PROPERTY_SERIAL_NUMBER, buf, &size) != openni::STATUS_OK) return "";
  return std::string(buf, strnlen(buf, sizeof(buf)));
}

// .oni files opened earlier in this process stay in OpenNI2's device list (its file driver
// announces each one); they are not cameras.
bool is_file_device(const openni::DeviceInfo& d) { return std::strcmp(d.getName(), "oni File") == 0; }

// Opens `target` as an OpenNI URI, or finds the connected device whose serial is `target`.
void open_device(openni::Device& device, const std::string& name, const std::string& target) {
  if (target.empty()) {
    if (device.open(openni::ANY_DEVICE) != openni::STATUS_OK)
      throw InputError(name + ": no OpenNI2 device could be opened (is a camera plugged in, and may this user "
                              "access it? see udev rules): " + openni_extended_error_cstr());
    return;
  }
  if (target == "Dummy") {
    if (device.open("Dummy") != openni::STATUS_OK)
      throw InputError(name + ": OpenNI2's Dummy device did not open (is libDummyDevice.so in OpenNI2/Drivers "
                              "next to libOpenNI2.so?): " + openni_extended_error_cstr());
    return;
  }
  openni::Array<openni::DeviceInfo> list;
  openni::OpenNI::enumerateDevices(&list);
  std::string seen;
  for (int i = 0; i < list.getSize(); ++i) {
    if (is_file_device(list[i])) continue;
    const std::string uri = list[i].getUri();
    if (uri == target) {
      if (device.open(uri.c_str()) != openni::STATUS_OK)
        throw InputError(name + ": device " + uri + " did not open: " + openni_extended_error_cstr());
      return;
    }
    openni::Device probe;
    std::string serial;
    if (probe.open(uri.c_str()) == openni::STATUS_OK) {
      serial = read_serial(probe);
      probe.close();
    }
    if (serial == target) {
      if (device.open(uri.c_str()) != openni::STATUS_OK)
        throw InputError(name + ": device " + uri + " (serial " + serial + ") did not open: " +
                         openni_extended_error_cstr());
      return;
    }
    seen += (seen.empty() ? "" : ", ") + uri + " (" + list[i].getName() + ", serial " +
            (serial.empty() ? "unreadable" : serial) + ")";
  }
  // Not listed: OpenNI2 still asks every driver whether it knows the URI (a device that answers
  // only when asked, as Dummy does, or one that was unplugged and is back).
  if (device.open(target.c_str()) == openni::STATUS_OK) return;
  throw InputError(name + ": no OpenNI2 device has the serial or URI '" + target + "' (" +
                   (seen.empty() ? std::string("no OpenNI2 devices are connected") : "connected: " + seen) +
                   "; openni://Dummy is OpenNI2's synthetic device)");
}

// Intrinsics from the depth stream's field of view (the pinhole model of OpenNI's own
// convertDepthToWorld). The Dummy device reports no field of view: we then assume the Kinect's.
CameraIntrinsics intrinsics_from_fov(openni::VideoStream& s, int w, int h, const std::string& name) {
  double hfov = s.getHorizontalFieldOfView(), vfov = s.getVerticalFieldOfView();
  if (!(hfov > 0.1 && hfov < 3.0 && vfov > 0.1 && vfov < 3.0)) {
    log::get("io")->warn("{}: no field of view reported; assuming the Kinect's 58.5 x 45.6 degrees", name);
    hfov = 58.5 * M_PI / 180.0, vfov = 45.6 * M_PI / 180.0;
  }
  CameraIntrinsics k;
  k.width = w, k.height = h;
  k.fx = w / (2.0 * std::tan(hfov / 2.0));
  k.fy = h / (2.0 * std::tan(vfov / 2.0));
  k.cx = (w - 1) / 2.0, k.cy = (h - 1) / 2.0;
  return k;
}

// Picks and sets the closest supported mode of a live stream; returns the mode in use.
openni::VideoMode configure_mode(openni::VideoStream& s, const openni::SensorInfo* info, const SourceOptions& opt,
                                 int (*rank)(PixelFormat), const std::string& what, const std::string& name) {
  auto log = log::get("io");
  openni::VideoMode cur = s.getVideoMode(), want;
  if (!closest_mode(info, opt, rank, want)) {
    log->warn("{}: no {} mode in a format we convert; keeping {}", name, what, mode_text(cur));
    return cur;
  }
  if (!same_mode(cur, want) && s.setVideoMode(want) != openni::STATUS_OK)
    log->warn("{}: {} mode {} refused ({}); keeping {}", name, what, mode_text(want), openni_extended_error_cstr(),
              mode_text(cur));
  cur = s.getVideoMode();
  log->info("{}: {} {} (asked {}x{}@{})", name, what, mode_text(cur), opt.width, opt.height, opt.fps);
  return cur;
}

}  // namespace

OpenNiSource::Impl::~Impl() {
  if (watch) openni::OpenNI::removeDeviceDisconnectedListener(watch.get());
  if (dummy) {
    // OpenNI2 2.2's Dummy driver has two races at stop, both seen as crashes in our tests:
    // (1) its frame thread sets its own "running" flag when it starts, so a stop() that comes
    //     before the thread first ran (a source closed right after opening, on a loaded machine)
    //     is lost and the thread raises frames forever into freed streams: so wait until each
    //     started stream has produced a frame, which proves its thread runs;
    // (2) stop() does not join the thread, which sleeps 33 ms between frames and may raise one
    //     more frame after the stream object is freed: so wait a few frame periods after stop().
    for (auto* s : {has_depth && depth_started ? &depth : nullptr, has_color && color_started ? &color : nullptr}) {
      if (!s) continue;
      openni::VideoStream* one[1] = {s};
      int idx = 0;
      openni::OpenNI::waitForAnyStream(one, 1, &idx, 3000);
    }
  }
  if (has_depth) depth.stop();
  if (has_color) color.stop();
  if (dummy && (has_depth || has_color)) std::this_thread::sleep_for(std::chrono::milliseconds(120));
  // Playback: OpenNI2 2.2's file driver (libOniFile, PlayerDevice) runs a player thread whose main
  // loop walks the device's list of streams without the device's lock, while destroying a stream
  // unlinks and frees that list's node, also without it. After the end of a file the thread spins
  // through that loop without pause, so destroying the streams at once made it read a freed node
  // now and then (SIGSEGV in the player thread, issue #4). With every stream stopped, the loop
  // instead sleeps 10 ms per pass and looks at the list for well under a microsecond, so the
  // streams are destroyed only after the thread has had time to notice (a paced player may first
  // finish sleeping until its next frame, up to one frame period). The window that is left is
  // that sub-microsecond look every 10 ms; nothing can close it from outside the driver. Closing
  // the device first (its close() joins the thread before it clears the list) was tried: the
  // thread then delivered a frame into streams being torn down and crashed far more often.
  if (playback && (depth_started || color_started))
    std::this_thread::sleep_for(std::chrono::milliseconds(std::max(30, int(1500.0 / std::max(1.0, fps)))));
  depth.destroy();
  color.destroy();
  device.close();
}

OpenNiSource::OpenNiSource(const SourceUri& uri, const SourceOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  auto log = log::get("io");
  m.options = options;
  m.playback = uri.scheme == "oni";
  m.name = m.playback ? uri.target : "openni://" + uri.target;
  if (uri.scheme != "oni" && uri.scheme != "openni")
    throw InputError("OpenNiSource: scheme '" + uri.scheme + "' is not openni or oni");

  if (m.playback) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(uri.target, ec))
      throw InputError(uri.target + ": no such .oni file");
    if (m.device.open(uri.target.c_str()) != openni::STATUS_OK)
      throw InputError(uri.target + ": OpenNI2 cannot play this file (not an .oni recording, or libOniFile.so "
                                    "missing from OpenNI2/Drivers): " + openni_extended_error_cstr());
  } else {
    open_device(m.device, m.name, uri.target);
    m.dummy = uri.target == "Dummy";
    m.serial = read_serial(m.device);
    m.watch = std::make_unique<DisconnectWatch>(m.device.getDeviceInfo().getUri());
    openni::OpenNI::addDeviceDisconnectedListener(m.watch.get());
  }

  if (m.device.hasSensor(openni::SENSOR_DEPTH)) {
    if (m.depth.create(m.device, openni::SENSOR_DEPTH) != openni::STATUS_OK)
      throw InputError(m.name + ": cannot create the depth stream: " + openni_extended_error_cstr());
    m.has_depth = true;
  }
  if (m.device.hasSensor(openni::SENSOR_COLOR)) {
    if (m.color.create(m.device, openni::SENSOR_COLOR) != openni::STATUS_OK)
      throw InputError(m.name + ": cannot create the colour stream: " + openni_extended_error_cstr());
    m.has_color = true;
  }
  if (!m.has_depth && !m.has_color) throw InputError(m.name + ": has neither a depth nor a colour stream");

  openni::VideoMode dmode, cmode;
  if (m.playback) {
    if (m.has_depth) dmode = m.depth.getVideoMode();
    if (m.has_color) cmode = m.color.getVideoMode();
    // OpenNI2 2.2's file player delivers no frame of a stream whose recording lacks the cropping
    // property (its PlayerStream drops every frame when the property is absent). The Recorder writes
    // it only for streams that report cropping (real PS1080/Kinect cameras do; the Dummy device
    // does not), so a recording of Dummy opens but never plays. Note it here; next() turns it into
    // a clear error if the file indeed yields nothing (we do not refuse the file up front, in case
    // a player version fills in the property later).
    for (auto* s : {m.has_depth ? &m.depth : nullptr, m.has_color ? &m.color : nullptr}) {
      if (!s) continue;
      OniCropping crop{};
      int size = sizeof(crop);
      if (s->getProperty(openni::STREAM_PROPERTY_CROPPING, &crop, &size) != openni::STATUS_OK) {
        m.missing_cropping += std::string(m.missing_cropping.empty() ? "" : " and ") +
                              (s == &m.depth ? "depth" : "colour");
      }
    }
    if (!m.missing_cropping.empty())
      log->warn("{}: the recording has no cropping property for its {} stream; OpenNI2 2.2 may play no frames "
                "of it", m.name, m.missing_cropping);
    openni::PlaybackControl* pc = m.device.getPlaybackControl();
    pc->setRepeatEnabled(options.loop);
    // Speed -1 is the player's manual mode: it reads the next frame only when we wait for one
    // (waitForAnyStream pokes it), so nothing is dropped however slow the consumer is. Speed 0
    // ("as fast as possible") would overwrite frames we have not read yet.
    pc->setSpeed(options.paced ? 1.0f : -1.0f);
    if (m.has_depth) m.depth_frames_in_file = pc->getNumberOfFrames(m.depth);
    if (m.has_color) m.color_frames_in_file = pc->getNumberOfFrames(m.color);
    // A recording the writer did not close carries "unknown" (UINT32_MAX) counts.
    if (m.depth_frames_in_file > 100000000L) m.depth_frames_in_file = -1;
    if (m.color_frames_in_file > 100000000L) m.color_frames_in_file = -1;
  } else {
    if (m.has_depth) dmode = configure_mode(m.depth, m.device.getSensorInfo(openni::SENSOR_DEPTH), options,
                                            depth_format_rank, "depth", m.name);
    if (m.has_color) cmode = configure_mode(m.color, m.device.getSensorInfo(openni::SENSOR_COLOR), options,
                                            color_format_rank, "colour", m.name);
    if (m.has_depth && m.has_color) {
      if (m.device.isImageRegistrationModeSupported(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR)) {
        m.registered = m.device.setImageRegistrationMode(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR) ==
                       openni::STATUS_OK;
        if (!m.registered)
          log->warn("{}: depth-to-colour registration failed: {}", m.name, openni_extended_error_cstr());
      } else {
        log->warn("{}: the device cannot register depth to colour; colour is only roughly aligned", m.name);
      }
      // Not on Dummy: OpenNI2 2.2's frame-sync holder and Dummy's unsynchronised threads crash
      // the process (a frame raised into a holder being replaced; seen in our tests).
      if (!m.dummy) {
        m.synced = m.device.setDepthColorSyncEnabled(true) == openni::STATUS_OK;
        if (!m.synced) log->warn("{}: depth/colour frame sync unavailable: {}", m.name, openni_extended_error_cstr());
      }
    }
  }
  if (m.has_depth && depth_format_rank(dmode.getPixelFormat()) < 0)
    throw InputError(m.name + ": depth pixel format " + pixel_format_name(dmode.getPixelFormat()) +
                     " is not supported (expected DEPTH_1_MM or DEPTH_100_UM)");
  if (m.has_color && color_format_rank(cmode.getPixelFormat()) < 0)
    throw InputError(m.name + ": colour pixel format " + pixel_format_name(cmode.getPixelFormat()) +
                     " is not supported (expected RGB888, YUV422, YUYV or GRAY8)");
  if (m.has_depth) m.depth_mode = mode_text(dmode);
  if (m.has_color) m.color_mode = mode_text(cmode);

  const openni::VideoMode& main_mode = m.has_depth ? dmode : cmode;
  m.fps = main_mode.getFps() > 0 ? main_mode.getFps() : 30.0;
  m.intrinsics = intrinsics_from_fov(m.has_depth ? m.depth : m.color, main_mode.getResolutionX(),
                                     main_mode.getResolutionY(), m.name);

  if (m.has_depth) {
    if (m.depth.start() != openni::STATUS_OK)
      throw InputError(m.name + ": cannot start the depth stream: " + openni_extended_error_cstr());
    m.depth_started = true;
  }
  if (m.has_color) {
    if (m.color.start() != openni::STATUS_OK)
      throw InputError(m.name + ": cannot start the colour stream: " + openni_extended_error_cstr());
    m.color_started = true;
  }
  m.last_frame_ns = monotonic_ns();
  log->info("{}: opened ({}{}{}{})", m.name, m.playback ? "playback" : m.dummy ? "synthetic" : "live",
            m.has_depth ? ", depth " + m.depth_mode : "", m.has_color ? ", colour " + m.color_mode : "",
            m.registered ? ", registered" : "");
}

OpenNiSource::~OpenNiSource() = default;

namespace {

using Impl = OpenNiSource::Impl;

ReadStatus deliver(Impl& m, Frame& out, const DepthImage* depth, const ColorImage* color, int64_t ts_ns) {
  out.timestamp_ns = ts_ns;
  out.index = m.delivered++;
  if (depth) out.depth = *depth; else out.depth = DepthImage{};
  if (!color) {
    out.color = ColorImage{};
  } else if (depth && (color->width != depth->width || color->height != depth->height)) {
    resample_color(*color, depth->width, depth->height, out.color);
  } else {
    out.color = *color;
  }
  out.truth = Annotation{};
  m.last_frame_ns = monotonic_ns();
  return ReadStatus::Frame;
}

// One period of waiting for the next frame of any stream; false on a timeout.
bool wait_any(Impl& m, int slice_ms, openni::Status& st, openni::VideoStream*& which) {
  openni::VideoStream* streams[2];
  int n = 0;
  if (m.has_depth) streams[n++] = &m.depth;
  if (m.has_color) streams[n++] = &m.color;
  int idx = -1;
  st = openni::OpenNI::waitForAnyStream(streams, n, &idx, slice_ms);
  which = st == openni::STATUS_OK ? streams[idx] : nullptr;
  return st == openni::STATUS_OK;
}

// Playback. Frames are paired by recorded frame number, nothing is dropped while the consumer is
// slow (manual-trigger mode reads one record per wait), and the file ends when every recorded
// frame was read (or nothing more comes, for a file whose writer died and left no counts).
// OpenNI2's Recorder numbers each stream's frames from 1 at its own first recorded frame, and
// rebases its timestamps the same way; so the pairs are depth and colour frame k, as recorded.
ReadStatus next_playback(Impl& m, Frame& out, std::string& error) {
  const bool both = m.has_depth && m.has_color;
  auto pair_from_queues = [&]() -> bool {
    auto& dq = m.depth_queue;
    auto& cq = m.color_queue;
    if (!both) return !dq.empty() || !cq.empty();
    while (!dq.empty() && !cq.empty()) {
      if (dq.front().key == cq.front().key) return true;
      // A frame whose partner is not in the file (a paced player overwrote it): drop the older.
      (dq.front().key < cq.front().key ? dq : cq).pop_front();
      ++m.dropped_unpaired;
    }
    return false;
  };
  auto emit_queued = [&] {
    Impl::Queued* d = m.has_depth ? &m.depth_queue.front() : nullptr;
    Impl::Queued* c = m.has_color ? &m.color_queue.front() : nullptr;
    deliver(m, out, d ? &d->depth : nullptr, c ? &c->color : nullptr, d ? d->ts_ns : c->ts_ns);
    if (d) m.depth_queue.pop_front();
    if (c) m.color_queue.pop_front();
    return ReadStatus::Frame;
  };
  auto all_read = [&] {
    if (m.options.loop) return false;
    const bool d = !m.has_depth || (m.depth_frames_in_file >= 0 && m.last_depth_index >= m.depth_frames_in_file);
    const bool c = !m.has_color || (m.color_frames_in_file >= 0 && m.last_color_index >= m.color_frames_in_file);
    return d && c;
  };
  auto finish = [&] {
    if (pair_from_queues()) return emit_queued();
    m.ended = true;
    // Frames of the longer stream past the shorter one's end have no partner.
    m.dropped_unpaired += long(m.depth_queue.size() + m.color_queue.size());
    m.depth_queue.clear(), m.color_queue.clear();
    if (m.delivered == 0 && !m.missing_cropping.empty()) {
      m.failed = true;
      error = m.name + ": OpenNI2 played no frame: the recording has no cropping property for its " +
              m.missing_cropping +
              " stream, and OpenNI2 2.2's player drops every frame of such a stream (typical of recordings made "
              "from OpenNI2's Dummy device, which does not report cropping)";
      return ReadStatus::Error;
    }
    return ReadStatus::End;
  };

  const double period_s = 1.0 / std::max(1.0, m.fps);
  const int slice_ms = std::max(5, int(period_s * 1000.0));
  const int64_t budget_end = monotonic_ns() + int64_t(1.5 * period_s * 1e9);
  openni::VideoFrameRef frame;
  while (true) {
    if (m.interrupted.exchange(false)) return ReadStatus::Timeout;
    if (pair_from_queues()) return emit_queued();
    if (all_read()) return finish();
    openni::Status st;
    openni::VideoStream* s = nullptr;
    if (!wait_any(m, slice_ms, st, s)) {
      if (st != openni::STATUS_TIME_OUT) {
        m.failed = true;
        error = m.name + ": waiting for frames failed: " + openni_extended_error_cstr();
        return ReadStatus::Error;
      }
      const int64_t now = monotonic_ns();
      // Nothing more comes: the end of a file without counts, or a file that plays nothing even
      // when looped.
      if ((!m.options.loop || m.delivered == 0) && (now - m.last_frame_ns) * 1e-9 > std::max(2.0, 4 * period_s))
        return finish();
      if (now >= budget_end) return ReadStatus::Timeout;
      continue;
    }
    if (s->readFrame(&frame) != openni::STATUS_OK || !frame.isValid()) continue;
    const bool is_depth = s == &m.depth && m.has_depth;
    const int fi = frame.getFrameIndex();
    int& last = is_depth ? m.last_depth_index : m.last_color_index;
    int& pass = is_depth ? m.depth_pass : m.color_pass;
    if (fi <= last) {  // the number went back: the file started again
      if (!m.options.loop) return finish();  // repeat is off; guard anyway
      ++pass;
    }
    last = fi;
    Impl::Queued q;
    q.key = int64_t(pass) * (int64_t(1) << 32) + fi;
    q.ts_ns = int64_t(frame.getTimestamp()) * 1000;  // OpenNI timestamps are microseconds
    if (is_depth) {
      convert_depth(frame, q.depth);
    } else if (!convert_color(frame, q.color)) {
      continue;
    }
    (is_depth ? m.depth_queue : m.color_queue).push_back(std::move(q));
    m.last_frame_ns = monotonic_ns();
  }
}

}  // namespace

ReadStatus OpenNiSource::next(Frame& out) {
  Impl& m = *impl_;
  if (m.failed) return ReadStatus::Error;
  if (m.ended) return ReadStatus::End;
  if (m.playback) return next_playback(m, out, error_);

  // Live: the latest depth and colour frame, paired when both have arrived (frame sync, where the
  // device has it, makes them the same exposure); a frame replaced before its partner came is
  // dropped, since a live consumer wants the newest.
  const double period_s = 1.0 / std::max(1.0, m.fps);
  const int slice_ms = std::max(5, int(period_s * 1000.0));
  const int64_t budget_end = monotonic_ns() + int64_t(1.5 * period_s * 1e9);
  openni::VideoFrameRef frame;
  while (true) {
    if (m.interrupted.exchange(false)) return ReadStatus::Timeout;
    if (m.watch && m.watch->flag) {
      m.failed = true;
      error_ = m.name + ": device disconnected (unplugged?)";
      log::get("io")->warn("{}", error_);
      return ReadStatus::Error;
    }
    openni::Status st;
    openni::VideoStream* s = nullptr;
    const bool got = wait_any(m, slice_ms, st, s);
    const int64_t now = monotonic_ns();
    if (!got) {
      if (st != openni::STATUS_TIME_OUT) {
        m.failed = true;
        error_ = m.name + ": waiting for frames failed: " + openni_extended_error_cstr();
        return ReadStatus::Error;
      }
      const double silent_s = (now - m.last_frame_ns) * 1e-9;
      if (silent_s > m.options.stall_timeout_s) {
        m.failed = true;
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.1f", silent_s);
        error_ = m.name + ": no frame for " + buf + " s (stalled)";
        log::get("io")->warn("{}", error_);
        return ReadStatus::Error;
      }
      if (now >= budget_end) return ReadStatus::Timeout;
      continue;
    }
    if (s->readFrame(&frame) != openni::STATUS_OK || !frame.isValid()) continue;
    if (s == &m.depth && m.has_depth) {
      if (m.depth_pending) ++m.dropped_unpaired;
      convert_depth(frame, m.depth_buf);
      m.depth_ts_ns = int64_t(frame.getTimestamp()) * 1000;  // OpenNI timestamps are microseconds
      m.depth_index = frame.getFrameIndex();
      m.depth_pending = true;
    } else {
      if (m.color_pending) ++m.dropped_unpaired;
      if (!convert_color(frame, m.color_buf)) continue;
      m.color_ts_ns = int64_t(frame.getTimestamp()) * 1000;
      m.color_index = frame.getFrameIndex();
      m.color_pending = true;
    }
    m.last_frame_ns = now;
    if (m.synced && m.depth_pending && m.color_pending) {
      if (m.depth_index == m.color_index) {
        m.mismatches = 0;
      } else if (++m.mismatches > 4 * int(m.fps)) {
        m.synced = false;  // a device whose depth and colour numbers never match
        log::get("io")->warn("{}: depth and colour frame numbers never match despite frame sync; pairing the "
                             "newest of each instead", m.name);
      } else {
        // Frame sync means one exposure has one number: keep the newer frame, wait for its partner.
        (m.depth_index < m.color_index ? m.depth_pending : m.color_pending) = false;
        ++m.dropped_unpaired;
        if (now >= budget_end + int64_t(period_s * 1e9)) return ReadStatus::Timeout;
        continue;
      }
    }
    if ((!m.has_depth || m.depth_pending) && (!m.has_color || m.color_pending)) {
      m.depth_pending = m.color_pending = false;
      return deliver(m, out, m.has_depth ? &m.depth_buf : nullptr, m.has_color ? &m.color_buf : nullptr,
                     m.has_depth ? m.depth_ts_ns : m.color_ts_ns);
    }
    if (now >= budget_end + int64_t(period_s * 1e9)) return ReadStatus::Timeout;  // partner is late
  }
}

CameraIntrinsics OpenNiSource::intrinsics() const { return impl_->intrinsics; }
double OpenNiSource::nominal_fps() const { return impl_->fps; }
bool OpenNiSource::is_live() const { return !impl_->playback; }
long OpenNiSource::frame_count() const {
  const Impl& m = *impl_;
  if (!m.playback) return -1;
  if (m.has_depth && m.has_color) {  // pairs: the shorter stream's count
    if (m.depth_frames_in_file < 0 || m.color_frames_in_file < 0) return -1;
    return std::min(m.depth_frames_in_file, m.color_frames_in_file);
  }
  return m.has_depth ? m.depth_frames_in_file : m.color_frames_in_file;
}
void OpenNiSource::interrupt() { impl_->interrupted = true; }
bool OpenNiSource::is_playback() const { return impl_->playback; }
bool OpenNiSource::has_depth() const { return impl_->has_depth; }
bool OpenNiSource::has_color() const { return impl_->has_color; }
bool OpenNiSource::registered() const { return impl_->registered; }
std::string OpenNiSource::depth_mode() const { return impl_->depth_mode; }
std::string OpenNiSource::color_mode() const { return impl_->color_mode; }
long OpenNiSource::dropped_unpaired() const { return impl_->dropped_unpaired; }

std::string OpenNiSource::describe() const {
  const Impl& m = *impl_;
  std::string d = (m.playback ? "oni:" : "") + m.name + " (";
  d += m.playback ? "playback" : m.dummy ? "OpenNI2 Dummy device" : "OpenNI2 camera";
  if (!m.serial.empty()) d += ", serial " + m.serial;
  if (m.has_depth) d += ", depth " + m.depth_mode;
  if (m.has_color) d += ", colour " + m.color_mode;
  if (m.playback && frame_count() >= 0) d += ", " + std::to_string(frame_count()) + " frames";
  return d + ")";
}

std::string list_openni_devices() {
  OpenNiRuntime runtime;
  openni::Array<openni::DeviceInfo> list;
  openni::OpenNI::enumerateDevices(&list);
  std::string out;
  for (int i = 0; i < list.getSize(); ++i)
    if (!is_file_device(list[i]))
      out += std::string(list[i].getUri()) + "  " + list[i].getName() + "  " + list[i].getVendor() + "\n";
  return out;
}

}  // namespace actiond::io
