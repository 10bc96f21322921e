#include "actiond/io/rgbd_file.hpp"

#include "actiond/core/error.hpp"
#include "actiond/io/crc32.hpp"
#include "actiond/io/rgbd_codec.hpp"

#include <zstd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace actiond::io {
namespace {

// --- the byte layout (see README "The .rgbd container") ------------------------------------------
constexpr char kMagic[4] = {'R', 'G', 'B', 'D'};
constexpr uint32_t kVersion = 1;
constexpr char kTrailerMagic[8] = {'R', 'G', 'B', 'D', 'T', 'A', 'I', 'L'};
constexpr size_t kPreamble = 8;   // magic, u32 version
constexpr size_t kBlockHead = 8;  // u32 tag, u32 payload length
constexpr size_t kBlockCrc = 4;   // u32 CRC32 of the payload
constexpr size_t kBlockOverhead = kBlockHead + kBlockCrc;
constexpr size_t kTrailer = 16;      // u64 offset of the index block, "RGBDTAIL"
constexpr size_t kFramePrefix = 20;  // i64 timestamp, u64 index, u8 flags, u8[3] reserved
constexpr size_t kIndexEntry = 16;   // u64 offset of the frame block, i64 timestamp

constexpr uint32_t tag(const char (&s)[5]) {
  return uint32_t(uint8_t(s[0])) | uint32_t(uint8_t(s[1])) << 8 | uint32_t(uint8_t(s[2])) << 16 |
         uint32_t(uint8_t(s[3])) << 24;
}
constexpr uint32_t kTagHeader = tag("HEAD");
constexpr uint32_t kTagFrame = tag("FRAM");
constexpr uint32_t kTagAnnotation = tag("ANNO");
constexpr uint32_t kTagIndex = tag("INDX");

constexpr uint8_t kStreamDepth = 1, kStreamColor = 2;
constexpr uint8_t kFrameDepth = 1, kFrameColor = 2, kFrameAnnotation = 4;

std::string tag_name(uint32_t t) {
  std::string s;
  for (int k = 0; k < 4; ++k) {
    const char c = char((t >> (8 * k)) & 0xFF);
    s += (c >= 32 && c < 127) ? c : '?';
  }
  return s;
}

template <class T>
void put(ByteBuffer& b, T v) {
  b.append(&v, sizeof v);
}

// Bounds-checked little-endian reads from one block's payload; errors say what ran short.
struct Cursor {
  const uint8_t* p;
  const uint8_t* end;
  void need(size_t n, const char* what) const {
    if (size_t(end - p) < n) throw InputError(std::string(what) + " runs past the end of the block");
  }
  template <class T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, p, sizeof v);
    p += sizeof v;
    return v;
  }
  size_t left() const { return size_t(end - p); }
};

std::string errno_text() { return std::strerror(errno); }

bool finite_positive(double v) { return std::isfinite(v) && v > 0; }

// Validates the parts of a header that both the writer and the reader insist on; returns "" or
// what is wrong.
std::string header_problem(const RgbdHeader& h) {
  const auto& k = h.intrinsics;
  if (k.width < 1 || k.height < 1 || k.width > RgbdLimits::kMaxSide || k.height > RgbdLimits::kMaxSide)
    return "absurd dimensions " + std::to_string(k.width) + "x" + std::to_string(k.height) + " (limit " +
           std::to_string(RgbdLimits::kMaxSide) + "x" + std::to_string(RgbdLimits::kMaxSide) + ")";
  if (!finite_positive(k.fx) || !finite_positive(k.fy) || !std::isfinite(k.cx) || !std::isfinite(k.cy))
    return "bad intrinsics (fx, fy must be positive, cx, cy finite)";
  if (!finite_positive(h.depth_unit_m) || h.depth_unit_m > 1.0f)
    return "bad depth unit " + std::to_string(h.depth_unit_m) + " m (expected 0 < unit <= 1)";
  if (!finite_positive(h.fps) || h.fps > 10000)
    return "bad fps " + std::to_string(h.fps) + " (expected 0 < fps <= 10000)";
  if (h.codec != RgbdCodec::None && h.codec != RgbdCodec::Lz4 && h.codec != RgbdCodec::Zstd)
    return "unknown codec " + std::to_string(int(h.codec));
  if (h.metadata_json.size() > RgbdLimits::kMaxMetadata)
    return "metadata of " + std::to_string(h.metadata_json.size()) + " bytes (limit " +
           std::to_string(RgbdLimits::kMaxMetadata) + ")";
  return "";
}

struct IndexEntry {
  uint64_t offset;
  int64_t timestamp_ns;
};

}  // namespace

// =================================================================================================
// Writer
// =================================================================================================

struct RgbdWriter::Impl {
  std::string path;
  RgbdHeader header;
  std::FILE* file = nullptr;
  uint64_t offset = 0;  // bytes written so far
  RgbdSectionCodec codec;
  ByteBuffer payload;  // one block's payload, reused
  std::vector<IndexEntry> index;
  bool closed = false;

  [[noreturn]] void fail(const std::string& what) { throw InputError(path + ": " + what); }

  void write_bytes(const void* p, size_t n) {
    if (n && std::fwrite(p, 1, n, file) != n) fail("write failed: " + errno_text());
    offset += n;
  }
  void write_block(uint32_t t, const ByteBuffer& b) {
    uint8_t head[kBlockHead];
    const uint32_t len = uint32_t(b.size);
    std::memcpy(head, &t, 4);
    std::memcpy(head + 4, &len, 4);
    const uint32_t crc = crc32(b.data(), b.size);
    write_bytes(head, sizeof head);
    write_bytes(b.data(), b.size);
    write_bytes(&crc, 4);
  }
  void flush() {
    if (std::fflush(file) != 0) fail("write failed: " + errno_text());
  }

  void check_frame(const Frame& f) const;
  void encode_annotation(const Annotation& a);
};

void RgbdWriter::Impl::check_frame(const Frame& f) const {
  const int w = header.intrinsics.width, h = header.intrinsics.height;
  const size_t n = size_t(w) * h;
  const std::string where = path + ": frame " + std::to_string(index.size()) + ": ";
  auto size_text = [](int a, int b) { return std::to_string(a) + "x" + std::to_string(b); };
  if (!f.depth.empty()) {
    if (!header.has_depth) throw InputError(where + "has depth but the header says no depth stream");
    if (f.depth.width != w || f.depth.height != h || f.depth.data.size() != n)
      throw InputError(where + "depth is " + size_text(f.depth.width, f.depth.height) + ", the file is " +
                       size_text(w, h));
    if (f.depth.unit_m != header.depth_unit_m)
      throw InputError(where + "depth unit " + std::to_string(f.depth.unit_m) + " m, the file's is " +
                       std::to_string(header.depth_unit_m) + " m");
  }
  if (!f.color.empty()) {
    if (!header.has_color) throw InputError(where + "has colour but the header says no colour stream");
    if (f.color.width != w || f.color.height != h || f.color.data.size() != n * 3)
      throw InputError(where + "colour is " + size_text(f.color.width, f.color.height) + ", the file is " +
                       size_text(w, h));
  }
  const Annotation& a = f.truth;
  if (a.people.size() > RgbdLimits::kMaxPeople)
    throw InputError(where + std::to_string(a.people.size()) + " people (limit " +
                     std::to_string(RgbdLimits::kMaxPeople) + ")");
  for (const auto& p : a.people) {
    if (p.action.size() > RgbdLimits::kMaxActionLength)
      throw InputError(where + "action label of " + std::to_string(p.action.size()) + " bytes (limit " +
                       std::to_string(RgbdLimits::kMaxActionLength) + ")");
    if (p.joints.size() > RgbdLimits::kMaxJoints)
      throw InputError(where + std::to_string(p.joints.size()) + " joints (limit " +
                       std::to_string(RgbdLimits::kMaxJoints) + ")");
  }
  if (!a.instance.empty() && a.instance.size() != n)
    throw InputError(where + "instance ids for " + std::to_string(a.instance.size()) + " pixels, expected " +
                     std::to_string(n));
  if (!a.flow.empty() && a.flow.size() != 3 * n)
    throw InputError(where + "scene flow of " + std::to_string(a.flow.size()) + " floats, expected " +
                     std::to_string(3 * n));
}

void RgbdWriter::Impl::encode_annotation(const Annotation& a) {
  const size_t w = size_t(header.intrinsics.width), h = size_t(header.intrinsics.height);
  payload.clear();
  put(payload, uint32_t(a.people.size()));
  for (const auto& p : a.people) {
    put(payload, uint32_t(p.id));
    put(payload, uint16_t(p.action.size()));
    payload.append(p.action.data(), p.action.size());
    put(payload, uint16_t(p.joints.size()));
    for (const auto& j : p.joints) payload.append(j.data(), 12);
  }
  put(payload, uint8_t(a.instance.empty() ? 0 : 1));
  if (!a.instance.empty())
    codec.encode(RgbdFilter::Delta16, a.instance.data(), a.instance.size() * 2, w, h, payload);
  put(payload, uint8_t(a.flow.empty() ? 0 : 1));
  if (!a.flow.empty()) codec.encode(RgbdFilter::Planes32, a.flow.data(), a.flow.size() * 4, w, h, payload);
}

RgbdWriter::RgbdWriter(const std::string& path, const RgbdHeader& header) : impl_(new Impl) {
  auto& m = *impl_;
  m.path = path;
  m.header = header;
  try {
    if (auto problem = header_problem(header); !problem.empty()) m.fail("header: " + problem);
    if (header.codec == RgbdCodec::Zstd &&
        (header.zstd_level < ZSTD_minCLevel() || header.zstd_level > ZSTD_maxCLevel()))
      m.fail("header: zstd level " + std::to_string(header.zstd_level) + " out of range");
    m.codec.set_codec(header.codec, header.zstd_level);
    m.file = std::fopen(path.c_str(), "wb");
    if (!m.file) m.fail("cannot create: " + errno_text());
    // Preamble and header block.
    m.payload.clear();
    m.payload.append(kMagic, 4);
    put(m.payload, kVersion);
    m.write_bytes(m.payload.data(), m.payload.size);
    const auto& k = header.intrinsics;
    m.payload.clear();
    put(m.payload, uint32_t(k.width));
    put(m.payload, uint32_t(k.height));
    put(m.payload, k.fx);
    put(m.payload, k.fy);
    put(m.payload, k.cx);
    put(m.payload, k.cy);
    put(m.payload, header.depth_unit_m);
    put(m.payload, uint8_t((header.has_depth ? kStreamDepth : 0) | (header.has_color ? kStreamColor : 0)));
    put(m.payload, uint8_t(header.codec));
    put(m.payload, uint16_t(0));
    put(m.payload, int32_t(header.zstd_level));
    put(m.payload, header.fps);
    put(m.payload, uint32_t(header.metadata_json.size()));
    m.payload.append(header.metadata_json.data(), header.metadata_json.size());
    m.write_block(kTagHeader, m.payload);
    m.flush();
  } catch (...) {
    if (m.file) std::fclose(m.file);
    delete impl_;
    throw;
  }
}

RgbdWriter::~RgbdWriter() {
  try {
    close();
  } catch (const std::exception&) {
    // A destructor must not throw; the file stays readable up to its last complete frame.
  }
  delete impl_;
}

void RgbdWriter::write(const Frame& frame) {
  auto& m = *impl_;
  if (m.closed) throw std::logic_error(m.path + ": write after close");
  m.check_frame(frame);  // before writing anything, so that a refused frame leaves the file intact
  const size_t w = size_t(m.header.intrinsics.width), h = size_t(m.header.intrinsics.height);
  const bool annotated = !frame.truth.empty();
  const uint64_t frame_offset = m.offset;

  m.payload.clear();
  put(m.payload, int64_t(frame.timestamp_ns));
  put(m.payload, uint64_t(frame.index));
  put(m.payload, uint8_t((frame.depth.empty() ? 0 : kFrameDepth) | (frame.color.empty() ? 0 : kFrameColor) |
                         (annotated ? kFrameAnnotation : 0)));
  m.payload.append("\0\0\0", 3);
  if (!frame.depth.empty())
    m.codec.encode(RgbdFilter::Delta16, frame.depth.data.data(), frame.depth.data.size() * 2, w, h,
                   m.payload);
  if (!frame.color.empty())
    m.codec.encode(RgbdFilter::DeltaRgb8, frame.color.data.data(), frame.color.data.size(), w, h, m.payload);
  m.write_block(kTagFrame, m.payload);
  if (annotated) {
    m.encode_annotation(frame.truth);
    m.write_block(kTagAnnotation, m.payload);
  }
  m.flush();
  m.index.push_back({frame_offset, frame.timestamp_ns});
}

void RgbdWriter::close() {
  auto& m = *impl_;
  if (m.closed) return;
  m.closed = true;
  std::FILE* f = m.file;
  try {
    const uint64_t index_offset = m.offset;
    m.payload.clear();
    put(m.payload, uint64_t(m.index.size()));
    for (const auto& e : m.index) {
      put(m.payload, e.offset);
      put(m.payload, e.timestamp_ns);
    }
    m.write_block(kTagIndex, m.payload);
    m.write_bytes(&index_offset, 8);
    m.write_bytes(kTrailerMagic, 8);
    m.flush();
  } catch (...) {
    std::fclose(f);
    m.file = nullptr;
    throw;
  }
  m.file = nullptr;
  if (std::fclose(f) != 0) m.fail("close failed: " + errno_text());
}

size_t RgbdWriter::frames_written() const { return impl_->index.size(); }
uint64_t RgbdWriter::bytes_written() const { return impl_->offset; }

// =================================================================================================
// Reader
// =================================================================================================

namespace {
enum class BlockStatus { Ok, Incomplete, Corrupt };
}

struct RgbdReader::Impl {
  std::string path;
  std::FILE* file = nullptr;
  uint64_t file_size = 0;
  RgbdHeader header;
  uint64_t data_start = 0;
  std::vector<IndexEntry> frames;
  bool indexed = false;
  uint64_t lost_bytes = 0;
  size_t lost_frames = 0;
  std::string note;
  size_t next = 0;
  RgbdSectionCodec codec;
  std::vector<uint8_t> block;  // one block's payload, reused
  uint32_t block_len = 0;
  std::string why;  // what went wrong in the last read_block

  [[noreturn]] void fail(const std::string& what) const { throw InputError(path + ": " + what); }

  bool read_at(uint64_t pos, void* dst, size_t n) {
    if (pos > file_size || n > file_size - pos) return false;
    if (fseeko(file, off_t(pos), SEEK_SET) != 0) return false;
    return std::fread(dst, 1, n, file) == n;
  }

  // Reads the block at `pos` into `block`, checking its length against the file and its CRC.
  // `tag` is set whenever the block head could be read.
  BlockStatus read_block(uint64_t pos, uint32_t& tag) {
    uint8_t head[kBlockHead];
    tag = 0;
    if (pos + kBlockHead > file_size || !read_at(pos, head, kBlockHead)) {
      why = "block header cut off at byte " + std::to_string(pos);
      return BlockStatus::Incomplete;
    }
    std::memcpy(&tag, head, 4);
    std::memcpy(&block_len, head + 4, 4);
    if (tag != kTagHeader && tag != kTagFrame && tag != kTagAnnotation && tag != kTagIndex) {
      why = "unknown block tag '" + tag_name(tag) + "' at byte " + std::to_string(pos);
      return BlockStatus::Corrupt;
    }
    // The length is checked against the file before anything is allocated.
    if (uint64_t(block_len) + kBlockOverhead > file_size - pos) {
      why = tag_name(tag) + " block of " + std::to_string(block_len) + " bytes at byte " +
            std::to_string(pos) + " runs past the end of the file (" + std::to_string(file_size) + " bytes)";
      return BlockStatus::Incomplete;
    }
    if (block.size() < block_len) block.resize(block_len);
    uint32_t crc = 0;
    if (!read_at(pos + kBlockHead, block.data(), block_len) || std::fread(&crc, 1, 4, file) != 4) {
      why = "read failed at byte " + std::to_string(pos) + ": " + errno_text();
      return BlockStatus::Incomplete;
    }
#ifndef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
    // (A fuzzing build skips the check, so that mutated payloads reach the parsers behind it.)
    if (crc32(block.data(), block_len) != crc) {
      why = "CRC mismatch in the " + tag_name(tag) + " block at byte " + std::to_string(pos);
      return BlockStatus::Corrupt;
    }
#endif
    return BlockStatus::Ok;
  }

  void read_preamble_and_header();
  bool load_index(std::string& problem);
  void scan(const std::string& reason);
  void decode_frame(size_t i, Frame& out);
  void decode_annotation(Cursor c, Annotation& a);
};

void RgbdReader::Impl::read_preamble_and_header() {
  if (file_size == 0) fail("empty file (not a .rgbd recording)");
  uint8_t pre[kPreamble];
  if (file_size < kPreamble || !read_at(0, pre, kPreamble))
    fail("too short (" + std::to_string(file_size) + " bytes) to be a .rgbd recording");
  if (std::memcmp(pre, kMagic, 4) != 0) {
    std::string shown;
    for (int k = 0; k < 4; ++k) shown += (pre[k] >= 32 && pre[k] < 127) ? char(pre[k]) : '?';
    fail("not a .rgbd file (starts with '" + shown + "', expected 'RGBD')");
  }
  uint32_t version;
  std::memcpy(&version, pre + 4, 4);
  if (version != kVersion)
    fail("unknown .rgbd format version " + std::to_string(version) + " (this build reads version " +
         std::to_string(kVersion) + ")");
  uint32_t t;
  const BlockStatus st = read_block(kPreamble, t);
  if (st == BlockStatus::Incomplete) fail("header: truncated (" + why + ")");
  if (st == BlockStatus::Corrupt) fail("header: " + why);
  if (t != kTagHeader) fail("header: expected a HEAD block, found '" + tag_name(t) + "'");
  try {
    Cursor c{block.data(), block.data() + block_len};
    auto& k = header.intrinsics;
    const uint32_t w = c.get<uint32_t>("width"), h = c.get<uint32_t>("height");
    // Clamp before converting to int so that a hostile 0xFFFFFFFF is reported, not wrapped.
    k.width = int(std::min<uint32_t>(w, 1u << 30));
    k.height = int(std::min<uint32_t>(h, 1u << 30));
    k.fx = c.get<double>("fx"), k.fy = c.get<double>("fy");
    k.cx = c.get<double>("cx"), k.cy = c.get<double>("cy");
    header.depth_unit_m = c.get<float>("depth unit");
    const uint8_t streams = c.get<uint8_t>("streams");
    if (streams & ~(kStreamDepth | kStreamColor))
      throw InputError("unknown stream flags " + std::to_string(streams));
    header.has_depth = streams & kStreamDepth;
    header.has_color = streams & kStreamColor;
    header.codec = RgbdCodec(c.get<uint8_t>("codec"));
    c.get<uint16_t>("reserved");
    header.zstd_level = c.get<int32_t>("zstd level");
    header.fps = c.get<double>("fps");
    const uint32_t meta = c.get<uint32_t>("metadata length");
    if (meta > RgbdLimits::kMaxMetadata)
      throw InputError("metadata of " + std::to_string(meta) + " bytes (limit " +
                       std::to_string(RgbdLimits::kMaxMetadata) + ")");
    c.need(meta, "metadata");
    header.metadata_json.assign(reinterpret_cast<const char*>(c.p), meta);
    c.p += meta;
    if (c.left() != 0) throw InputError(std::to_string(c.left()) + " unexpected bytes at the end");
    if (auto problem = header_problem(header); !problem.empty()) throw InputError(problem);
  } catch (const InputError& e) {
    fail(std::string("header: ") + e.what());
  }
  data_start = kPreamble + kBlockOverhead + block_len;
}

bool RgbdReader::Impl::load_index(std::string& problem) {
  if (file_size < data_start + kBlockOverhead + 8 + kTrailer) {
    problem = "no index (writer did not close)";
    return false;
  }
  uint8_t trailer[kTrailer];
  if (!read_at(file_size - kTrailer, trailer, kTrailer) || std::memcmp(trailer + 8, kTrailerMagic, 8) != 0) {
    problem = "no index (writer did not close)";
    return false;
  }
  uint64_t index_offset;
  std::memcpy(&index_offset, trailer, 8);
  if (index_offset < data_start || index_offset > file_size - kTrailer - kBlockOverhead - 8) {
    problem = "index damaged (trailer points at byte " + std::to_string(index_offset) + ")";
    return false;
  }
  uint32_t t;
  if (read_block(index_offset, t) != BlockStatus::Ok) {
    problem = "index damaged (" + why + ")";
    return false;
  }
  if (t != kTagIndex || index_offset + kBlockOverhead + block_len + kTrailer != file_size) {
    problem = "index damaged (no INDX block ending at the trailer where the trailer points)";
    return false;
  }
  uint64_t count;
  std::memcpy(&count, block.data(), 8);
  if (block_len < 8 || (block_len - 8) % kIndexEntry != 0 || count != (block_len - 8) / kIndexEntry) {
    problem = "index damaged (entry count does not match its size)";
    return false;
  }
  frames.resize(count);
  uint64_t min_next = data_start;
  for (size_t i = 0; i < count; ++i) {
    std::memcpy(&frames[i].offset, block.data() + 8 + i * kIndexEntry, 8);
    std::memcpy(&frames[i].timestamp_ns, block.data() + 16 + i * kIndexEntry, 8);
    // Frame blocks are at least a block head and a frame prefix apart, in order, before the index.
    if (frames[i].offset < min_next || frames[i].offset + kBlockOverhead + kFramePrefix > index_offset) {
      problem = "index damaged (frame " + std::to_string(i) + " at byte " + std::to_string(frames[i].offset) +
                " is out of order or out of the file)";
      frames.clear();
      return false;
    }
    min_next = frames[i].offset + kBlockOverhead + kFramePrefix;
  }
  return true;
}

void RgbdReader::Impl::scan(const std::string& reason) {
  frames.clear();
  uint64_t pos = data_start;
  uint64_t good_end = data_start;  // end of the last complete frame
  std::string stop;                // why the scan ended before the end of the file
  bool index_reached = false;
  while (pos < file_size) {
    uint32_t t;
    BlockStatus st = read_block(pos, t);
    if (st == BlockStatus::Incomplete && t == 0) {
      // Fewer than 8 bytes left: are they the start of the index block's tag?
      uint8_t rest[4] = {};
      const size_t n = size_t(std::min<uint64_t>(4, file_size - pos));
      if (read_at(pos, rest, n) && std::memcmp(rest, "INDX", n) == 0) t = kTagIndex;
    }
    if (t == kTagIndex) {
      // Every frame before it is complete; the index (or the trailer after it) is cut or damaged.
      index_reached = true;
      break;
    }
    if (st != BlockStatus::Ok || t != kTagFrame || block_len < kFramePrefix) {
      stop =
          st == BlockStatus::Ok ? "unexpected " + tag_name(t) + " block at byte " + std::to_string(pos) : why;
      break;
    }
    IndexEntry e{pos, 0};
    std::memcpy(&e.timestamp_ns, block.data(), 8);
    const bool annotated = block[16] & kFrameAnnotation;
    uint64_t end = pos + kBlockOverhead + block_len;
    if (annotated) {
      st = read_block(end, t);
      if (st != BlockStatus::Ok || t != kTagAnnotation) {
        stop = st == BlockStatus::Ok ? "expected an ANNO block at byte " + std::to_string(end) : why;
        break;
      }
      end += kBlockOverhead + block_len;
    }
    frames.push_back(e);
    pos = good_end = end;
  }
  if (!index_reached) {
    lost_bytes = file_size - good_end;
    // Count the frames in the lost bytes from the block heads that are still readable (a damaged
    // length ends the count early, so this is a lower bound, at least 1 when bytes were lost).
    uint64_t p = good_end;
    uint8_t head[kBlockHead];
    while (p + kBlockHead <= file_size && read_at(p, head, kBlockHead)) {
      uint32_t t, len;
      std::memcpy(&t, head, 4);
      std::memcpy(&len, head + 4, 4);
      if (t == kTagFrame)
        ++lost_frames;
      else if (t != kTagAnnotation)
        break;
      p += kBlockOverhead + uint64_t(len);
    }
    if (lost_bytes > 0 && lost_frames == 0) lost_frames = 1;
  }
  note = path + ": " + reason + "; read " + std::to_string(frames.size()) + " complete frames";
  if (index_reached) note += " (the index after them is cut off or damaged)";
  if (lost_bytes > 0)
    note += ", lost " + std::to_string(lost_frames) + (lost_frames == 1 ? " frame (" : " frames (") +
            std::to_string(lost_bytes) + " bytes: " + stop + ")";
}

void RgbdReader::Impl::decode_annotation(Cursor c, Annotation& a) {
  const size_t w = size_t(header.intrinsics.width), h = size_t(header.intrinsics.height);
  const uint32_t people = c.get<uint32_t>("people count");
  if (people > RgbdLimits::kMaxPeople)
    throw InputError(std::to_string(people) + " people (limit " + std::to_string(RgbdLimits::kMaxPeople) +
                     ")");
  c.need(size_t(people) * 8, "people");  // each person takes at least 8 bytes
  a.people.resize(people);
  for (auto& p : a.people) {
    p.id = c.get<uint32_t>("person id");
    const uint16_t len = c.get<uint16_t>("action length");
    if (len > RgbdLimits::kMaxActionLength)
      throw InputError("action label of " + std::to_string(len) + " bytes (limit " +
                       std::to_string(RgbdLimits::kMaxActionLength) + ")");
    c.need(len, "action label");
    p.action.assign(reinterpret_cast<const char*>(c.p), len);
    c.p += len;
    const uint16_t joints = c.get<uint16_t>("joint count");
    if (joints > RgbdLimits::kMaxJoints)
      throw InputError(std::to_string(joints) + " joints (limit " + std::to_string(RgbdLimits::kMaxJoints) +
                       ")");
    c.need(size_t(joints) * 12, "joints");
    p.joints.resize(joints);
    for (auto& j : p.joints) {
      std::memcpy(j.data(), c.p, 12);
      c.p += 12;
    }
  }
  if (c.get<uint8_t>("instance flag")) {
    RgbdSectionCodec::check_head(c.p, c.end, w * h * 2);  // before allocating
    a.instance.resize(w * h);
    codec.decode(&c.p, c.end, RgbdFilter::Delta16, a.instance.data(), w * h * 2, w, h);
  } else {
    a.instance.clear();
  }
  if (c.get<uint8_t>("flow flag")) {
    RgbdSectionCodec::check_head(c.p, c.end, w * h * 12);
    a.flow.resize(w * h * 3);
    codec.decode(&c.p, c.end, RgbdFilter::Planes32, a.flow.data(), w * h * 12, w, h);
  } else {
    a.flow.clear();
  }
  if (c.left() != 0)
    throw InputError(std::to_string(c.left()) + " unexpected bytes at the end of the annotation");
}

void RgbdReader::Impl::decode_frame(size_t i, Frame& out) {
  const uint64_t pos = frames[i].offset;
  uint32_t t;
  if (read_block(pos, t) != BlockStatus::Ok) throw InputError(why);
  if (t != kTagFrame)
    throw InputError("expected a FRAM block at byte " + std::to_string(pos) + ", found '" + tag_name(t) +
                     "'");
  const size_t w = size_t(header.intrinsics.width), h = size_t(header.intrinsics.height);
  Cursor c{block.data(), block.data() + block_len};
  out.timestamp_ns = c.get<int64_t>("timestamp");
  out.index = c.get<uint64_t>("frame index");
  const uint8_t flags = c.get<uint8_t>("frame flags");
  c.need(3, "reserved bytes");
  c.p += 3;
  if (flags & ~(kFrameDepth | kFrameColor | kFrameAnnotation))
    throw InputError("unknown frame flags " + std::to_string(flags));
  out.depth.unit_m = header.depth_unit_m;
  if (flags & kFrameDepth) {
    if (!header.has_depth) throw InputError("depth in a file without a depth stream");
    RgbdSectionCodec::check_head(c.p, c.end, w * h * 2);  // before allocating
    out.depth.width = int(w), out.depth.height = int(h);
    out.depth.data.resize(w * h);
    codec.decode(&c.p, c.end, RgbdFilter::Delta16, out.depth.data.data(), w * h * 2, w, h);
  } else {
    out.depth.width = out.depth.height = 0;
    out.depth.data.clear();
  }
  if (flags & kFrameColor) {
    if (!header.has_color) throw InputError("colour in a file without a colour stream");
    RgbdSectionCodec::check_head(c.p, c.end, w * h * 3);
    out.color.width = int(w), out.color.height = int(h);
    out.color.data.resize(w * h * 3);
    codec.decode(&c.p, c.end, RgbdFilter::DeltaRgb8, out.color.data.data(), w * h * 3, w, h);
  } else {
    out.color.width = out.color.height = 0;
    out.color.data.clear();
  }
  if (c.left() != 0)
    throw InputError(std::to_string(c.left()) + " unexpected bytes at the end of the frame block");
  if (flags & kFrameAnnotation) {
    const uint64_t apos = pos + kBlockOverhead + block_len;
    if (read_block(apos, t) != BlockStatus::Ok) throw InputError("annotation: " + why);
    if (t != kTagAnnotation)
      throw InputError("expected an ANNO block at byte " + std::to_string(apos) + ", found '" + tag_name(t) +
                       "'");
    decode_annotation(Cursor{block.data(), block.data() + block_len}, out.truth);
  } else {
    out.truth.people.clear();
    out.truth.instance.clear();
    out.truth.flow.clear();
  }
}

RgbdReader::RgbdReader(const std::string& path) : impl_(new Impl) {
  auto& m = *impl_;
  m.path = path;
  try {
    m.file = std::fopen(path.c_str(), "rb");
    if (!m.file) m.fail("cannot open: " + errno_text());
    if (fseeko(m.file, 0, SEEK_END) != 0) m.fail("cannot seek: " + errno_text());
    const off_t size = ftello(m.file);
    if (size < 0) m.fail("cannot tell its size: " + errno_text());
    m.file_size = uint64_t(size);
    m.read_preamble_and_header();
    std::string problem;
    m.indexed = m.load_index(problem);
    if (!m.indexed) m.scan(problem);
  } catch (...) {
    if (m.file) std::fclose(m.file);
    delete impl_;
    throw;
  }
}

RgbdReader::~RgbdReader() {
  if (impl_->file) std::fclose(impl_->file);
  delete impl_;
}

const std::string& RgbdReader::path() const { return impl_->path; }
const RgbdHeader& RgbdReader::header() const { return impl_->header; }
size_t RgbdReader::frame_count() const { return impl_->frames.size(); }
bool RgbdReader::indexed() const { return impl_->indexed; }
uint64_t RgbdReader::lost_bytes() const { return impl_->lost_bytes; }
size_t RgbdReader::lost_frames() const { return impl_->lost_frames; }
std::string RgbdReader::recovery_note() const { return impl_->note; }
size_t RgbdReader::next_index() const { return impl_->next; }

int64_t RgbdReader::timestamp_ns(size_t i) const {
  if (i >= impl_->frames.size())
    impl_->fail("frame " + std::to_string(i) + ": out of range (" + std::to_string(impl_->frames.size()) +
                " frames)");
  return impl_->frames[i].timestamp_ns;
}

void RgbdReader::read(size_t i, Frame& out) {
  auto& m = *impl_;
  if (i >= m.frames.size())
    m.fail("frame " + std::to_string(i) + ": out of range (" + std::to_string(m.frames.size()) + " frames)");
  try {
    m.decode_frame(i, out);
  } catch (const InputError& e) {
    m.fail("frame " + std::to_string(i) + ": " + e.what());
  }
}

bool RgbdReader::next(Frame& out) {
  if (impl_->next >= impl_->frames.size()) return false;
  read(impl_->next++, out);  // advances first: a corrupt frame is reported once, then skipped
  return true;
}

void RgbdReader::seek(size_t i) {
  if (i > impl_->frames.size())
    impl_->fail("seek to frame " + std::to_string(i) + " of " + std::to_string(impl_->frames.size()));
  impl_->next = i;
}

}  // namespace actiond::io
