#include "actiond/io/oni_recorder.hpp"

#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "openni_device.hpp"

namespace actiond::io {

struct OniRecorder::Impl {
  OpenNiRuntime runtime;
  openni::Recorder recorder;
  bool open = false;
};

OniRecorder::OniRecorder(OpenNiSource& source, const std::string& path, bool lossy_color)
    : impl_(std::make_unique<Impl>()), path_(path) {
  OpenNiSource::Impl& s = source.impl();
  if (impl_->recorder.create(path.c_str()) != openni::STATUS_OK)
    throw InputError(path + ": OpenNI2 cannot create the recording: " + openni_extended_error_cstr());
  impl_->open = true;
  if (s.has_depth && impl_->recorder.attach(s.depth, false) != openni::STATUS_OK)
    throw InputError(path + ": cannot record the depth stream: " + openni_extended_error_cstr());
  if (s.has_color && impl_->recorder.attach(s.color, lossy_color) != openni::STATUS_OK)
    throw InputError(path + ": cannot record the colour stream: " + openni_extended_error_cstr());
  if (impl_->recorder.start() != openni::STATUS_OK)
    throw InputError(path + ": cannot start recording: " + openni_extended_error_cstr());
  log::get("io")->info("{}: recording {}", path, source.describe());
}

OniRecorder::~OniRecorder() { close(); }

void OniRecorder::close() {
  if (!impl_ || !impl_->open) return;
  impl_->recorder.stop();
  // destroy() detaches the streams and joins OpenNI's writer thread, which finishes the file.
  impl_->recorder.destroy();
  impl_->open = false;
  log::get("io")->info("{}: recording closed", path_);
}

}  // namespace actiond::io
