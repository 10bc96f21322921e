#pragma once
// Records an OpenNI2 source (camera, Dummy device or playback) to an .oni file with OpenNI2's own
// openni::Recorder attached to the source's depth and colour streams. The recorder is fed by the
// driver as frames arrive, so the source's next() must keep being called (it drains the streams).
// Caveat of OpenNI2 2.2: recordings of a stream that does not report cropping (the Dummy device)
// are written but play back no frames; real cameras report it, and so does the test-only virtual
// camera (tests/io/oni_virtual_driver), which the playback tests record (README, OpenNI2 section).
#include "actiond/io/openni_source.hpp"

#include <memory>
#include <string>

namespace actiond::io {

class OniRecorder {
 public:
  // Attaches to every stream of `source` and starts recording. Depth is stored losslessly
  // (OpenNI's 16z codec); colour losslessly too unless `lossy_color` (JPEG). Throws InputError
  // naming the file and OpenNI2's error when the file cannot be created.
  OniRecorder(OpenNiSource& source, const std::string& path, bool lossy_color = false);
  ~OniRecorder();  // closes if close() was not called
  OniRecorder(const OniRecorder&) = delete;
  OniRecorder& operator=(const OniRecorder&) = delete;

  // Stops recording and finishes the file (OpenNI2 writes its seek tables and end record here).
  void close();
  const std::string& path() const { return path_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
};

}  // namespace actiond::io
