#pragma once
// The .rgbd recording container: our own single-file format for synthetic data, recordings and
// tests. Layout and guarantees are documented in README.md ("The .rgbd container").
//   preamble:     magic "RGBD", u32 format version (1)
//   header block: intrinsics, depth unit, streams present, codec, fps, free-form JSON metadata
//   frame blocks: timestamp, depth and colour (each filtered and compressed), each optionally
//                 followed by an annotation block (ground truth: people with labels and joints,
//                 instance ids, scene flow)
//   index block at the end (offset of every frame), then a trailer pointing at the index.
// Every block carries a CRC32. The writer streams (constant memory but for the index, 16 bytes
// a frame) and writes the index on close; a file without an index (writer died) is read to its
// last complete frame.
#include "actiond/core/camera_intrinsics.hpp"
#include "actiond/core/frame.hpp"

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace actiond::io {

enum class RgbdCodec : uint8_t { None = 0, Lz4 = 1, Zstd = 2 };

struct RgbdHeader {
  CameraIntrinsics intrinsics;  // width and height are the size of every image in the file
  float depth_unit_m = 0.001f;
  bool has_depth = true;
  bool has_color = true;
  double fps = 30.0;
  RgbdCodec codec = RgbdCodec::Zstd;
  // Writer setting, kept in the header for the record (the reader does not need it). Negative
  // levels are zstd's fast levels (with Huffman-coded literals forced on, see rgbd_codec.cpp).
  // -50 is the fastest level that keeps nearly level 1's size on real Kinect frames: 3.9x smaller
  // than raw against 4.1x, at 1.6x the write speed (`actiond-bench rgbd`, README figures).
  int zstd_level = -50;
  std::string metadata_json = "{}";  // free-form (e.g. the synthetic scene's options and seed)
  bool operator==(const RgbdHeader&) const = default;
};

// Sanity limits: a header or block beyond these is rejected before anything is allocated.
struct RgbdLimits {
  static constexpr int kMaxSide = 4096;               // pixels, width and height
  static constexpr uint32_t kMaxMetadata = 1u << 20;  // bytes of metadata JSON
  static constexpr uint32_t kMaxPeople = 1024;        // per annotation
  static constexpr uint32_t kMaxActionLength = 1024;  // bytes of an action label
  static constexpr uint32_t kMaxJoints = 1024;        // per person
};

class RgbdWriter {
 public:
  // Throws InputError when the file cannot be created or the header is not valid.
  RgbdWriter(const std::string& path, const RgbdHeader& header);
  ~RgbdWriter();  // closes (writes the index) if close() was not called
  RgbdWriter(const RgbdWriter&) = delete;
  RgbdWriter& operator=(const RgbdWriter&) = delete;

  // Appends one frame (depth/colour sizes must match the header; truth is written when not empty).
  // Depth or colour may be empty in a frame (a dropped stream); a present depth must have the
  // header's unit. Each frame is flushed to the OS, so a killed writer loses at most this frame.
  // Throws InputError on a frame that does not fit the header or a failed write.
  void write(const Frame& frame);
  void close();
  size_t frames_written() const;
  uint64_t bytes_written() const;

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

  const std::string& path() const;
  const RgbdHeader& header() const;
  size_t frame_count() const;  // complete frames available
  bool indexed() const;  // false: the writer died (or the index is damaged); frames were found by scanning
  // For an unindexed file: bytes after the last complete frame and the frames they held (whole
  // or partial, counted from the block headers that are still readable); 0 when indexed.
  uint64_t lost_bytes() const;
  size_t lost_frames() const;
  // "" when indexed, else a message such as
  // "file.rgbd: no index (writer did not close); read 41 complete frames, lost 1 frame (5123 bytes)".
  std::string recovery_note() const;
  // Recorded timestamp of frame i without reading it (from the index or the scan).
  int64_t timestamp_ns(size_t i) const;

  // Reads frame i into `out` (reusing its buffers). Throws InputError "FILE: frame I: <what>"
  // when the block is corrupt (CRC mismatch, bad sizes, decompression failure).
  void read(size_t i, Frame& out);
  // Sequential reading: read(next_index()++); false at the end.
  bool next(Frame& out);
  void seek(size_t i);  // 0 <= i <= frame_count()
  size_t next_index() const;

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace actiond::io
