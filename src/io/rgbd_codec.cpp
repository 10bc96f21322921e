#include "actiond/io/rgbd_codec.hpp"

#include "actiond/core/error.hpp"

// The experimental zstd parameter ZSTD_c_literalCompressionMode is a plain enum value passed to
// the stable ZSTD_CCtx_setParameter: it forces Huffman-coded literals at the fast negative levels,
// which otherwise store literals raw. Filtered pixels are mostly literals (sensor and JPEG noise
// leave few long matches), so the entropy coder is what matters: on the Kinect frames level -50
// with it gives 3.9x against raw where level -50 without it gives about 2x, and level 1 4.1x at
// 0.6x the speed (measured in `actiond-bench rgbd`). The stream stays standard zstd.
#define ZSTD_STATIC_LINKING_ONLY
#include <lz4.h>
#include <zstd.h>

#include <cstring>
#include <string>

namespace actiond::io {
namespace {

inline uint16_t zigzag(uint16_t delta) { return uint16_t((delta << 1) ^ uint16_t(int16_t(delta) >> 15)); }
inline uint16_t unzigzag(uint16_t z) { return uint16_t((z >> 1) ^ uint16_t(-(z & 1))); }

void put_u32(uint8_t* p, uint32_t v) { std::memcpy(p, &v, 4); }
uint32_t get_u32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

constexpr size_t kSectionHead = 12;

}  // namespace

// --- filters ---------------------------------------------------------------------------------

void filter_delta16(const uint16_t* src, size_t width, size_t height, uint8_t* dst) {
  const size_t n = width * height;
  uint8_t* lo = dst;
  uint8_t* hi = dst + n;
  uint16_t left = 0;
  for (size_t x = 0; x < std::min(width, n); ++x) {  // first row: against the left pixel
    const uint16_t z = zigzag(uint16_t(src[x] - left));
    left = src[x];
    lo[x] = uint8_t(z), hi[x] = uint8_t(z >> 8);
  }
  for (size_t i = width; i < n; ++i) {
    const uint16_t z = zigzag(uint16_t(src[i] - src[i - width]));
    lo[i] = uint8_t(z), hi[i] = uint8_t(z >> 8);
  }
}

void unfilter_delta16(const uint8_t* src, size_t width, size_t height, uint16_t* dst) {
  const size_t n = width * height;
  const uint8_t* lo = src;
  const uint8_t* hi = src + n;
  uint16_t left = 0;
  for (size_t x = 0; x < std::min(width, n); ++x) {
    left = uint16_t(left + unzigzag(uint16_t(lo[x] | (hi[x] << 8))));
    dst[x] = left;
  }
  for (size_t i = width; i < n; ++i)
    dst[i] = uint16_t(dst[i - width] + unzigzag(uint16_t(lo[i] | (hi[i] << 8))));
}

void filter_delta_rgb8(const uint8_t* src, size_t width, size_t height, uint8_t* dst) {
  const size_t n = width * height;
  uint8_t* pr = dst;
  uint8_t* pg = dst + n;
  uint8_t* pb = dst + 2 * n;
  // Decorrelated planes first (R-G, G, B-G), then the residual against the row above in place,
  // walking rows bottom-up so that each row still sees the unmodified row above it.
  for (size_t i = 0; i < n; ++i) {
    const uint8_t g = src[3 * i + 1];
    pr[i] = uint8_t(src[3 * i] - g), pg[i] = g, pb[i] = uint8_t(src[3 * i + 2] - g);
  }
  for (uint8_t* plane : {pr, pg, pb}) {
    for (size_t y = height; y-- > 1;) {
      uint8_t* row = plane + y * width;
      const uint8_t* up = row - width;
      for (size_t x = 0; x < width; ++x) row[x] = uint8_t(row[x] - up[x]);
    }
    for (size_t x = width; x-- > 1;) plane[x] = uint8_t(plane[x] - plane[x - 1]);
  }
}

void unfilter_delta_rgb8(const uint8_t* src, size_t width, size_t height, uint8_t* dst) {
  const size_t n = width * height;
  if (n == 0) return;
  // No scratch needed: the predictor of a pixel is its decorrelated value one row up, which is
  // recovered from the RGB already written there.
  const uint8_t* pr = src;
  const uint8_t* pg = src + n;
  const uint8_t* pb = src + 2 * n;
  // Row 0: running sums along the row (decorrelated values).
  uint8_t r = 0, g = 0, b = 0;
  for (size_t x = 0; x < width; ++x) {
    r = uint8_t(r + pr[x]), g = uint8_t(g + pg[x]), b = uint8_t(b + pb[x]);
    dst[3 * x] = uint8_t(r + g), dst[3 * x + 1] = g, dst[3 * x + 2] = uint8_t(b + g);
  }
  // Rows below: decorrelated(up) + residual, where decorrelated(up) is recovered from the
  // interleaved RGB of the row above (R-G, G, B-G). All pixel-parallel.
  for (size_t y = 1; y < height; ++y) {
    const uint8_t* up = dst + (y - 1) * width * 3;
    uint8_t* row = dst + y * width * 3;
    const size_t o = y * width;
    for (size_t x = 0; x < width; ++x) {
      const uint8_t ug = up[3 * x + 1];
      const uint8_t gg = uint8_t(ug + pg[o + x]);
      const uint8_t rr = uint8_t(uint8_t(up[3 * x] - ug) + pr[o + x]);
      const uint8_t bb = uint8_t(uint8_t(up[3 * x + 2] - ug) + pb[o + x]);
      row[3 * x] = uint8_t(rr + gg), row[3 * x + 1] = gg, row[3 * x + 2] = uint8_t(bb + gg);
    }
  }
}

void filter_planes32(const void* src, size_t words, uint8_t* dst) {
  const auto* s = static_cast<const uint8_t*>(src);
  for (size_t i = 0; i < words; ++i)
    for (size_t k = 0; k < 4; ++k) dst[k * words + i] = s[4 * i + k];
}

void unfilter_planes32(const uint8_t* src, size_t words, void* dst) {
  auto* d = static_cast<uint8_t*>(dst);
  for (size_t i = 0; i < words; ++i)
    for (size_t k = 0; k < 4; ++k) d[4 * i + k] = src[k * words + i];
}

// --- buffer ----------------------------------------------------------------------------------

uint8_t* ByteBuffer::tail(size_t n) {
  if (storage.size() < size + n) storage.resize(std::max(size + n, storage.size() * 3 / 2));
  return storage.data() + size;
}

void ByteBuffer::append(const void* p, size_t n) {
  std::memcpy(tail(n), p, n);
  commit(n);
}

// --- sections --------------------------------------------------------------------------------

struct RgbdSectionCodec::Impl {
  RgbdCodec codec = RgbdCodec::Zstd;
  int level = 1;
  ZSTD_CCtx* cctx = nullptr;
  ZSTD_DCtx* dctx = nullptr;
  std::vector<uint8_t> filtered;  // scratch, grows to the largest section then stays

  uint8_t* scratch(size_t n) {
    if (filtered.size() < n) filtered.resize(n);
    return filtered.data();
  }
};

RgbdSectionCodec::RgbdSectionCodec() : impl_(new Impl) {
  impl_->cctx = ZSTD_createCCtx();
  impl_->dctx = ZSTD_createDCtx();
  set_codec(RgbdCodec::Zstd, 1);
}

RgbdSectionCodec::~RgbdSectionCodec() {
  ZSTD_freeCCtx(impl_->cctx);
  ZSTD_freeDCtx(impl_->dctx);
  delete impl_;
}

void RgbdSectionCodec::set_codec(RgbdCodec codec, int zstd_level) {
  impl_->codec = codec;
  impl_->level = zstd_level;
  if (codec == RgbdCodec::Zstd) {
    ZSTD_CCtx_reset(impl_->cctx, ZSTD_reset_session_and_parameters);
    ZSTD_CCtx_setParameter(impl_->cctx, ZSTD_c_compressionLevel, zstd_level);
    ZSTD_CCtx_setParameter(impl_->cctx, ZSTD_c_literalCompressionMode, ZSTD_ps_enable);
  }
}

void RgbdSectionCodec::encode(RgbdFilter filter, const void* pixels, size_t raw_bytes, size_t width,
                              size_t height, ByteBuffer& out) {
  const uint8_t* filtered = static_cast<const uint8_t*>(pixels);
  switch (filter) {
    case RgbdFilter::None:
      break;
    case RgbdFilter::Delta16:
      filter_delta16(static_cast<const uint16_t*>(pixels), width, height, impl_->scratch(raw_bytes));
      filtered = impl_->filtered.data();
      break;
    case RgbdFilter::DeltaRgb8:
      filter_delta_rgb8(static_cast<const uint8_t*>(pixels), width, height, impl_->scratch(raw_bytes));
      filtered = impl_->filtered.data();
      break;
    case RgbdFilter::Planes32:
      filter_planes32(pixels, raw_bytes / 4, impl_->scratch(raw_bytes));
      filtered = impl_->filtered.data();
      break;
  }
  RgbdCodec codec = impl_->codec;
  size_t bound = raw_bytes;
  if (codec == RgbdCodec::Zstd) bound = ZSTD_compressBound(raw_bytes);
  if (codec == RgbdCodec::Lz4) bound = size_t(LZ4_compressBound(int(raw_bytes)));
  uint8_t* head = out.tail(kSectionHead + std::max(bound, raw_bytes));
  uint8_t* body = head + kSectionHead;
  size_t stored = 0;
  if (codec == RgbdCodec::Zstd) {
    stored = ZSTD_compress2(impl_->cctx, body, bound, filtered, raw_bytes);
    if (ZSTD_isError(stored)) stored = raw_bytes + 1;  // fall back to storing (cannot really happen)
  } else if (codec == RgbdCodec::Lz4) {
    const int n = LZ4_compress_default(reinterpret_cast<const char*>(filtered), reinterpret_cast<char*>(body),
                                       int(raw_bytes), int(bound));
    stored = n > 0 ? size_t(n) : raw_bytes + 1;
  }
  if (codec == RgbdCodec::None || stored >= raw_bytes) {
    codec = RgbdCodec::None;
    stored = raw_bytes;
    std::memcpy(body, filtered, raw_bytes);
  }
  head[0] = uint8_t(codec);
  head[1] = uint8_t(filter);
  head[2] = head[3] = 0;
  put_u32(head + 4, uint32_t(raw_bytes));
  put_u32(head + 8, uint32_t(stored));
  out.commit(kSectionHead + stored);
}

void RgbdSectionCodec::check_head(const uint8_t* p, const uint8_t* end, size_t raw_bytes) {
  if (end < p || size_t(end - p) < kSectionHead) throw InputError("section header runs past the block");
  const uint8_t codec = p[0];
  const uint32_t raw = get_u32(p + 4), stored = get_u32(p + 8);
  if (raw != raw_bytes)
    throw InputError("section holds " + std::to_string(raw) + " bytes, expected " +
                     std::to_string(raw_bytes));
  if (stored > size_t(end - p) - kSectionHead)
    throw InputError("section of " + std::to_string(stored) + " bytes runs past the block");
  if (codec > uint8_t(RgbdCodec::Zstd)) throw InputError("unknown codec " + std::to_string(codec));
  if (codec == uint8_t(RgbdCodec::Zstd)) {
    const unsigned long long declared = ZSTD_getFrameContentSize(p + kSectionHead, stored);
    if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared != raw_bytes)
      throw InputError(declared == ZSTD_CONTENTSIZE_ERROR
                           ? std::string("zstd: not a zstd frame")
                           : "zstd frame declares " + std::to_string(declared) + " bytes, expected " +
                                 std::to_string(raw_bytes));
  }
}

void RgbdSectionCodec::decode(const uint8_t** cursor, const uint8_t* end, RgbdFilter filter, void* pixels,
                              size_t raw_bytes, size_t width, size_t height) {
  const uint8_t* p = *cursor;
  check_head(p, end, raw_bytes);
  const uint8_t codec = p[0], stored_filter = p[1];
  const uint32_t raw = get_u32(p + 4), stored = get_u32(p + 8);
  if (stored_filter != uint8_t(filter) && stored_filter != uint8_t(RgbdFilter::None))
    throw InputError("unknown filter " + std::to_string(stored_filter));
  const uint8_t* body = p + kSectionHead;
  const bool filtered = stored_filter != uint8_t(RgbdFilter::None);
  uint8_t* dst = filtered ? impl_->scratch(raw_bytes) : static_cast<uint8_t*>(pixels);
  if (codec == uint8_t(RgbdCodec::None)) {
    if (stored != raw)
      throw InputError("stored section of " + std::to_string(stored) + " bytes, expected " +
                       std::to_string(raw));
    std::memcpy(dst, body, raw);
  } else if (codec == uint8_t(RgbdCodec::Zstd)) {
    const size_t n = ZSTD_decompressDCtx(impl_->dctx, dst, raw_bytes, body, stored);
    if (ZSTD_isError(n)) throw InputError(std::string("zstd: ") + ZSTD_getErrorName(n));
    if (n != raw_bytes)
      throw InputError("zstd gave " + std::to_string(n) + " bytes, expected " + std::to_string(raw));
  } else if (codec == uint8_t(RgbdCodec::Lz4)) {
    const int n = LZ4_decompress_safe(reinterpret_cast<const char*>(body), reinterpret_cast<char*>(dst),
                                      int(stored), int(raw_bytes));
    if (n < 0 || size_t(n) != raw_bytes) throw InputError("lz4: corrupt data");
  } else {
    throw InputError("unknown codec " + std::to_string(codec));
  }
  if (filtered) {
    switch (filter) {
      case RgbdFilter::None:
        break;
      case RgbdFilter::Delta16:
        unfilter_delta16(dst, width, height, static_cast<uint16_t*>(pixels));
        break;
      case RgbdFilter::DeltaRgb8:
        unfilter_delta_rgb8(dst, width, height, static_cast<uint8_t*>(pixels));
        break;
      case RgbdFilter::Planes32:
        unfilter_planes32(dst, raw_bytes / 4, pixels);
        break;
    }
  }
  *cursor = body + stored;
}

}  // namespace actiond::io
