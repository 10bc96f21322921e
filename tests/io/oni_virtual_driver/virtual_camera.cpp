// A test-only OpenNI2 driver (libactiond-virtual-camera.so.0): one virtual RGB-D camera with a
// depth and a colour stream that draw the deterministic pattern of pattern.hpp at 30 fps.
//
// Why it exists: OpenNI2 2.2's .oni player drops every frame of a stream recorded without a
// cropping property, and its Recorder writes that property only for streams that report it.
// OpenNI2's own Dummy device reports no stream property but the video mode, so its recordings
// never play. This camera behaves like a real one where it matters to recording and playback: it
// reports cropping (off), mirroring (off), field of view, min/max depth and stride, accepts
// depth-to-colour registration (identity: both streams share one geometry) and frame sync (equal
// frame numbers), and its frame threads are joined at stop. So the tests can record it with
// OpenNI2's own Recorder and play the file back frame by frame, with no hand-made bytes.
//
// It is never installed: tests copy it, with libOpenNI2.so.0 and libOniFile.so.0, into a scratch
// folder laid out as OpenNI2 wants (libOpenNI2.so.0 next to OpenNI2/Drivers/) and run a child
// process with LD_LIBRARY_PATH pointing there. Written against OniDriverAPI.h, with OpenNI2's
// DummyDevice.cpp as the model of the driver API's use.
//
// ACTIOND_VIRTUAL_CAMERA_UNPLUG_AFTER=N makes the device report itself unplugged (OpenNI2's
// disconnect event) after its depth stream produced N frames, stop sending, and report itself
// plugged in again 0.3 s later.

// OniDriverAPI.h's ONI_EXPORT_DRIVER uses XnLib's allocation macros, which are not installed.
#define XN_NEW(type, ...) new type(__VA_ARGS__)
#define XN_DELETE(p) delete (p)
#include <Driver/OniDriverAPI.h>

#include "pattern.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace {

namespace vc = actiond::test::virtual_camera;

OniVideoMode mode(OniPixelFormat f, int w, int h) {
  OniVideoMode m{};
  m.pixelFormat = f, m.resolutionX = w, m.resolutionY = h, m.fps = vc::kFps;
  return m;
}

int bytes_per_pixel(OniPixelFormat f) { return f == ONI_PIXEL_FORMAT_RGB888 ? 3 : 2; }

// Copies a property value out, checking the caller's buffer size as OpenNI2 drivers do.
template <class T>
OniStatus put(void* data, int* size, const T& value) {
  if (*size != int(sizeof(T))) return ONI_STATUS_BAD_PARAMETER;
  std::memcpy(data, &value, sizeof(T));
  return ONI_STATUS_OK;
}

class VirtualStream : public oni::driver::StreamBase {
 public:
  // `on_frame` is told each frame number produced (the device counts them for the unplug option).
  VirtualStream(OniSensorType type, const OniSensorInfo& info, std::function<bool(int)> on_frame)
      : type_(type), info_(info), on_frame_(std::move(on_frame)), mode_(info.pSupportedVideoModes[0]) {}
  ~VirtualStream() override { stop(); }

  OniStatus start() override {
    if (thread_.joinable()) return ONI_STATUS_OK;
    running_ = true;
    thread_ = std::thread([this] { run(); });
    return ONI_STATUS_OK;
  }
  // Joined, unlike Dummy's threads: no frame is raised after stop() returns.
  void stop() override {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }

  OniBool isPropertySupported(int id) override {
    switch (id) {
      case ONI_STREAM_PROPERTY_VIDEO_MODE:
      case ONI_STREAM_PROPERTY_CROPPING:
      case ONI_STREAM_PROPERTY_MIRRORING:
      case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
      case ONI_STREAM_PROPERTY_VERTICAL_FOV:
      case ONI_STREAM_PROPERTY_STRIDE:
        return TRUE;
      case ONI_STREAM_PROPERTY_MAX_VALUE:
      case ONI_STREAM_PROPERTY_MIN_VALUE:
        return type_ == ONI_SENSOR_DEPTH;
      default:
        return FALSE;
    }
  }

  OniStatus getProperty(int id, void* data, int* size) override {
    std::lock_guard lock(mutex_);
    switch (id) {
      case ONI_STREAM_PROPERTY_VIDEO_MODE:
        return put(data, size, mode_);
      case ONI_STREAM_PROPERTY_CROPPING: {
        OniCropping c{};
        c.enabled = FALSE, c.width = mode_.resolutionX, c.height = mode_.resolutionY;
        return put(data, size, c);
      }
      case ONI_STREAM_PROPERTY_MIRRORING:
        return put(data, size, OniBool(FALSE));
      case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
        return put(data, size, float(vc::kHfovDeg * M_PI / 180.0));
      case ONI_STREAM_PROPERTY_VERTICAL_FOV:
        return put(data, size, float(vc::kVfovDeg * M_PI / 180.0));
      case ONI_STREAM_PROPERTY_STRIDE:
        return put(data, size, mode_.resolutionX * bytes_per_pixel(mode_.pixelFormat));
      case ONI_STREAM_PROPERTY_MAX_VALUE:
        if (type_ == ONI_SENSOR_DEPTH) return put(data, size, vc::kMaxDepthMm);
        break;
      case ONI_STREAM_PROPERTY_MIN_VALUE:
        if (type_ == ONI_SENSOR_DEPTH) return put(data, size, 0);
        break;
      default:
        break;
    }
    return ONI_STATUS_NOT_SUPPORTED;
  }

  OniStatus setProperty(int id, const void* data, int size) override {
    std::lock_guard lock(mutex_);
    if (id == ONI_STREAM_PROPERTY_VIDEO_MODE) {
      if (size != int(sizeof(OniVideoMode))) return ONI_STATUS_BAD_PARAMETER;
      if (running_) return ONI_STATUS_OUT_OF_FLOW;  // like a real sensor: not while streaming
      OniVideoMode want;
      std::memcpy(&want, data, sizeof want);
      for (int i = 0; i < info_.numSupportedVideoModes; ++i) {
        const OniVideoMode& m = info_.pSupportedVideoModes[i];
        if (m.pixelFormat == want.pixelFormat && m.resolutionX == want.resolutionX &&
            m.resolutionY == want.resolutionY && m.fps == want.fps) {
          mode_ = m;
          return ONI_STATUS_OK;
        }
      }
      return ONI_STATUS_NOT_SUPPORTED;
    }
    // Cropping and mirroring can be switched "off" (what they are), nothing else.
    if (id == ONI_STREAM_PROPERTY_CROPPING && size == int(sizeof(OniCropping)))
      return static_cast<const OniCropping*>(data)->enabled ? ONI_STATUS_NOT_SUPPORTED : ONI_STATUS_OK;
    if (id == ONI_STREAM_PROPERTY_MIRRORING && size == int(sizeof(OniBool)))
      return *static_cast<const OniBool*>(data) ? ONI_STATUS_NOT_SUPPORTED : ONI_STATUS_OK;
    return ONI_STATUS_NOT_SUPPORTED;
  }

 private:
  void run() {
    OniVideoMode m;
    {
      std::lock_guard lock(mutex_);
      m = mode_;
    }
    const auto period = std::chrono::microseconds(vc::kPeriodUs);
    auto next = std::chrono::steady_clock::now() + period;
    for (uint32_t n = 1; running_; ++n, next += period) {
      std::this_thread::sleep_until(next);
      if (!running_ || !on_frame_(int(n))) break;
      OniFrame* f = getServices().acquireFrame();
      if (!f) continue;
      const int w = m.resolutionX, h = m.resolutionY, bpp = bytes_per_pixel(m.pixelFormat);
      f->sensorType = type_;
      f->videoMode = m;
      f->width = w, f->height = h, f->stride = w * bpp;
      f->croppingEnabled = FALSE, f->cropOriginX = f->cropOriginY = 0;
      f->frameIndex = int(n);
      f->timestamp = n * vc::kPeriodUs;
      f->dataSize = w * h * bpp;
      if (type_ == ONI_SENSOR_DEPTH) {
        auto* d = static_cast<uint16_t*>(f->data);
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x) d[y * w + x] = vc::depth_at(n, x, y);
      } else {
        auto* c = static_cast<uint8_t*>(f->data);
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x) vc::color_at(n, x, y, c + 3 * (y * w + x));
      }
      raiseNewFrame(f);
      getServices().releaseFrame(f);
    }
  }

  const OniSensorType type_;
  const OniSensorInfo& info_;
  const std::function<bool(int)> on_frame_;
  std::mutex mutex_;
  OniVideoMode mode_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

class VirtualDevice : public oni::driver::DeviceBase {
 public:
  // `unplug` reports the device disconnected (the driver's callback into OpenNI2).
  VirtualDevice(std::function<void()> unplug) : unplug_(std::move(unplug)) {
    if (const char* s = std::getenv("ACTIOND_VIRTUAL_CAMERA_UNPLUG_AFTER")) unplug_after_ = std::atoi(s);
    depth_modes_ = {mode(ONI_PIXEL_FORMAT_DEPTH_1_MM, 320, 240), mode(ONI_PIXEL_FORMAT_DEPTH_1_MM, 640, 480)};
    color_modes_ = {mode(ONI_PIXEL_FORMAT_RGB888, 320, 240), mode(ONI_PIXEL_FORMAT_RGB888, 640, 480)};
    sensors_[0] = {ONI_SENSOR_DEPTH, int(depth_modes_.size()), depth_modes_.data()};
    sensors_[1] = {ONI_SENSOR_COLOR, int(color_modes_.size()), color_modes_.data()};
  }

  OniStatus getSensorInfoList(OniSensorInfo** sensors, int* count) override {
    *sensors = sensors_;
    *count = 2;
    return ONI_STATUS_OK;
  }

  oni::driver::StreamBase* createStream(OniSensorType type) override {
    const OniSensorInfo* info = type == ONI_SENSOR_DEPTH   ? &sensors_[0]
                                : type == ONI_SENSOR_COLOR ? &sensors_[1]
                                                           : nullptr;
    if (!info) return nullptr;
    const bool depth = type == ONI_SENSOR_DEPTH;
    return new VirtualStream(type, *info, [this, depth](int n) {
      if (unplug_after_ <= 0) return true;
      if (n <= unplug_after_) return true;
      if (depth && !unplugged_.exchange(true)) unplug_();
      return false;
    });
  }
  void destroyStream(oni::driver::StreamBase* s) override { delete s; }

  OniBool isPropertySupported(int id) override {
    return id == ONI_DEVICE_PROPERTY_SERIAL_NUMBER || id == ONI_DEVICE_PROPERTY_DRIVER_VERSION ||
           id == ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION;
  }
  OniStatus getProperty(int id, void* data, int* size) override {
    switch (id) {
      case ONI_DEVICE_PROPERTY_SERIAL_NUMBER: {
        const int n = int(std::strlen(vc::kSerial)) + 1;
        if (*size < n) return ONI_STATUS_BAD_PARAMETER;
        std::memcpy(data, vc::kSerial, size_t(n));
        *size = n;
        return ONI_STATUS_OK;
      }
      case ONI_DEVICE_PROPERTY_DRIVER_VERSION:
        return put(data, size, OniVersion{1, 0, 0, 0});
      case ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION:
        return put(data, size, registration_.load());
      default:
        return ONI_STATUS_NOT_SUPPORTED;
    }
  }
  OniStatus setProperty(int id, const void* data, int size) override {
    if (id != ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION || size != int(sizeof(OniImageRegistrationMode)))
      return ONI_STATUS_NOT_SUPPORTED;
    const auto m = *static_cast<const OniImageRegistrationMode*>(data);
    if (!isImageRegistrationModeSupported(m)) return ONI_STATUS_NOT_SUPPORTED;
    registration_ = m;
    return ONI_STATUS_OK;
  }
  // Both streams share one geometry, so registering depth to colour is the identity.
  OniBool isImageRegistrationModeSupported(OniImageRegistrationMode m) override {
    return m == ONI_IMAGE_REGISTRATION_OFF || m == ONI_IMAGE_REGISTRATION_DEPTH_TO_COLOR;
  }

 private:
  std::function<void()> unplug_;
  int unplug_after_ = 0;
  std::atomic<bool> unplugged_{false};
  std::vector<OniVideoMode> depth_modes_, color_modes_;
  OniSensorInfo sensors_[2];
  std::atomic<OniImageRegistrationMode> registration_{ONI_IMAGE_REGISTRATION_OFF};
};

class VirtualDriver : public oni::driver::DriverBase {
 public:
  explicit VirtualDriver(OniDriverServices* services) : DriverBase(services) {
    info_ = OniDeviceInfo{};
    std::strncpy(info_.uri, vc::kUri, sizeof info_.uri - 1);
    std::strncpy(info_.vendor, "actiond tests", sizeof info_.vendor - 1);
    std::strncpy(info_.name, vc::kName, sizeof info_.name - 1);
  }

  // Announced at once, like a camera that is plugged in: OpenNI2 lists it, openni:// opens it.
  OniStatus initialize(oni::driver::DeviceConnectedCallback connected,
                       oni::driver::DeviceDisconnectedCallback disconnected,
                       oni::driver::DeviceStateChangedCallback state_changed, void* cookie) override {
    DriverBase::initialize(connected, disconnected, state_changed, cookie);
    deviceConnected(&info_);
    return ONI_STATUS_OK;
  }

  oni::driver::DeviceBase* deviceOpen(const char* uri, const char* /*mode*/) override {
    std::lock_guard lock(mutex_);
    if (std::strcmp(uri, vc::kUri) != 0) return nullptr;
    if (!device_) device_ = new VirtualDevice([this] { unplug(); });
    return device_;
  }
  void deviceClose(oni::driver::DeviceBase* d) override {
    std::lock_guard lock(mutex_);
    if (d == device_) delete device_, device_ = nullptr;
  }
  OniStatus tryDevice(const char* uri) override {
    return std::strcmp(uri, vc::kUri) == 0 ? ONI_STATUS_OK : ONI_STATUS_ERROR;
  }
  ~VirtualDriver() override {
    if (replug_.joinable()) replug_.join();
  }
  void shutdown() override {
    if (replug_.joinable()) replug_.join();
    std::lock_guard lock(mutex_);
    delete device_, device_ = nullptr;
  }

  // Frame sync: OpenNI2's core pairs frames with equal numbers, which both streams produce, so
  // the driver needs no state; a non-null handle says "supported".
  void* enableFrameSync(oni::driver::StreamBase** /*streams*/, int /*count*/) override { return this; }
  void disableFrameSync(void* /*group*/) override {}

 private:
  OniDeviceInfo info_;
  std::mutex mutex_;
  VirtualDevice* device_ = nullptr;
  std::thread replug_;

  // Reported unplugged (from a frame thread), then plugged in again 0.3 s later, as a USB camera
  // would be: OpenNI2 2.2 brings a lost device back only on the driver's "connected" event.
  void unplug() {
    deviceDisconnected(&info_);
    if (replug_.joinable()) replug_.join();  // the previous replug, long finished
    replug_ = std::thread([this] {
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      deviceConnected(&info_);
    });
  }
};

}  // namespace

ONI_EXPORT_DRIVER(VirtualDriver)
