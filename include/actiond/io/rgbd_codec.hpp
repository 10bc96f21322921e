#pragma once
// How one image-like stream of a .rgbd block is stored: a reversible filter that turns the
// pixels into small, similar bytes, then lz4 or zstd. Measured on the kinect-person-turning
// frames (README "The .rgbd container"): the filters make depth about 9-10x and colour about 2.8x
// smaller than raw with zstd, where plain zstd gives 9x and 1.5x.
//
// Section layout (little-endian): u8 codec, u8 filter, u16 reserved (0), u32 raw_bytes,
// u32 stored_bytes, stored bytes. raw_bytes is the size of the pixels before filtering.
#include "actiond/io/rgbd_file.hpp"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace actiond::io {

enum class RgbdFilter : uint8_t {
  None = 0,
  // uint16 per pixel (depth, instance ids): residual against the pixel above (the pixel to the
  // left in the first row), zigzag-coded so that small steps either way are small numbers, then
  // split into a plane of low bytes and a plane of high bytes (mostly zero).
  Delta16 = 1,
  // RGB8: R-G, G, B-G (colour decorrelation, as in lossless JPEG-LS / PNG practice), three planes,
  // each as a residual against the pixel above. Both directions vectorise (no serial chain).
  DeltaRgb8 = 2,
  // 4-byte words (float32 scene flow): four byte planes (sign/exponent bytes together). Bits are
  // only moved, so NaN payloads survive exactly.
  Planes32 = 3,
};

// Filters over whole images; `dst` has the same byte size as the pixels.
void filter_delta16(const uint16_t* src, size_t width, size_t height, uint8_t* dst);
void unfilter_delta16(const uint8_t* src, size_t width, size_t height, uint16_t* dst);
void filter_delta_rgb8(const uint8_t* src, size_t width, size_t height, uint8_t* dst);
void unfilter_delta_rgb8(const uint8_t* src, size_t width, size_t height, uint8_t* dst);
void filter_planes32(const void* src, size_t words, uint8_t* dst);
void unfilter_planes32(const uint8_t* src, size_t words, void* dst);

// A growable byte buffer that keeps its storage between frames (no per-frame allocation and no
// zero-fill of bytes that are about to be overwritten, unlike vector::resize).
struct ByteBuffer {
  std::vector<uint8_t> storage;
  size_t size = 0;
  void clear() { size = 0; }
  uint8_t* tail(size_t n);  // room for n more bytes at the end (not yet counted)
  void commit(size_t n) { size += n; }
  void append(const void* p, size_t n);
  const uint8_t* data() const { return storage.data(); }
};

// Encodes and decodes sections, owning the compression contexts and the filter scratch.
class RgbdSectionCodec {
 public:
  RgbdSectionCodec();
  ~RgbdSectionCodec();
  RgbdSectionCodec(const RgbdSectionCodec&) = delete;
  RgbdSectionCodec& operator=(const RgbdSectionCodec&) = delete;

  // codec None stores the filtered bytes as they are. zstd_level: any zstd level, including the
  // fast negative ones.
  void set_codec(RgbdCodec codec, int zstd_level);

  // Appends one section holding `raw_bytes` of pixels (`width` x `height` pixels for the image
  // filters, `raw_bytes / 4` words for Planes32). When compression does not help, the filtered
  // bytes are stored uncompressed (codec None), so a section is never larger than raw + 12.
  void encode(RgbdFilter filter, const void* pixels, size_t raw_bytes, size_t width, size_t height,
              ByteBuffer& out);

  // Checks the head of the section at `cursor` (raw size as expected, stored bytes inside the
  // block, a known codec, and for zstd the frame's declared size) so that the caller allocates
  // the pixels only for a plausible section. Throws InputError like decode().
  static void check_head(const uint8_t* cursor, const uint8_t* end, size_t raw_bytes);

  // Decodes the section starting at `*cursor` (not past `end`) into `pixels`, which must hold
  // exactly `raw_bytes`; the stored filter must be `filter` or None. Advances `*cursor`.
  // Throws InputError with a message saying what is wrong (the caller adds file and frame).
  void decode(const uint8_t** cursor, const uint8_t* end, RgbdFilter filter, void* pixels, size_t raw_bytes,
              size_t width, size_t height);

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace actiond::io
