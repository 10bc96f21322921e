#pragma once
// The .rgbd recording container: our own single-file format for synthetic data, recordings and
// tests. Layout and guarantees are documented in README.md ("The .rgbd container").
//   header block: magic "RGBD", format version, intrinsics, depth unit, streams present, codec,
//                 fps, free-form JSON metadata
//   frame blocks: timestamp, depth and colour (each compressed), optional annotation (ground
//                 truth: people with labels and joints, instance ids, scene flow)
//   index block at the end (offset of every frame), then a trailer pointing at the index.
// Every block carries a CRC32. The writer streams (constant memory) and writes the index on
// close; a file without an index (writer died) is read to its last complete frame.
#include "actiond/core/camera_intrinsics.hpp"
#include "actiond/core/frame.hpp"

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace actiond::io {

enum class RgbdCodec : uint8_t { Lz4 = 1, Zstd = 2 };

struct RgbdHeader {
  CameraIntrinsics intrinsics;
  float depth_unit_m = 0.001f;
  bool has_depth = true;
  bool has_color = true;
  double fps = 30.0;
  RgbdCodec codec = RgbdCodec::Zstd;
  int zstd_level = 1;
  std::string metadata_json = "{}";  // free-form (e.g. the synthetic scene's options and seed)
};

class RgbdWriter {
 public:
  // Throws InputError when the file cannot be created.
  RgbdWriter(const std::string& path, const RgbdHeader& header);
  ~RgbdWriter();  // closes (writes the index) if close() was not called
  RgbdWriter(const RgbdWriter&) = delete;
  RgbdWriter& operator=(const RgbdWriter&) = delete;

  // Appends one frame (depth/colour sizes must match the header; truth is written when not empty).
  void write(const Frame& frame);
  void close();
  size_t frames_written() const;

 private:
  struct Impl;
  Impl* impl_;
};

class RgbdReader {
 public:
  // Reads the header and the index (or scans a file without one). Throws InputError naming the
  // file and what is wrong: wrong magic, unknown version, absurd dimensions, corrupt header.
  explicit RgbdReader(const std::string& path);
  ~RgbdReader();
  RgbdReader(const RgbdReader&) = delete;
  RgbdReader& operator=(const RgbdReader&) = delete;

  const RgbdHeader& header() const;
  size_t frame_count() const;  // complete frames available
  bool indexed() const;        // false: the writer died; frames were found by scanning
  // Bytes after the last complete frame of an unindexed file (0 when indexed), and a message
  // such as "file.rgbd: no index (writer did not close); read 41 frames, lost 1 partial frame".
  std::string recovery_note() const;

  // Reads frame i into `out` (reusing its buffers). Throws InputError naming the file and the
  // frame when the block is corrupt (CRC mismatch, bad sizes, decompression failure).
  void read(size_t i, Frame& out);
  // Sequential reading: read(next_index()++).
  bool next(Frame& out);
  void seek(size_t i);

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace actiond::io
