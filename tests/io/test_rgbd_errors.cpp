// .rgbd bad input: truncation at many cut points, flipped bytes, wrong magic and version, hostile
// sizes in a header or block with a valid CRC, empty files. Each gives a clear InputError naming
// the file (and the frame), never a crash (these tests run under ASan/UBSan).
#include "actiond/core/error.hpp"
#include "actiond/io/crc32.hpp"
#include "actiond/io/rgbd_file.hpp"
#include "rgbd_test_frames.hpp"
#include "test_support.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

using namespace actiond;
using actiond::test::bit_identical;
using actiond::test::make_rgbd_frame;
using actiond::test::small_rgbd_header;

namespace {

using Bytes = std::vector<uint8_t>;

// doctest's matcher takes its own string type.
doctest::Contains contains(const std::string& s) { return doctest::Contains(s.c_str()); }

Bytes load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}
void save(const std::string& path, const Bytes& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}
uint32_t u32_at(const Bytes& b, size_t at) {
  uint32_t v;
  std::memcpy(&v, &b[at], 4);
  return v;
}
void set_u32(Bytes& b, size_t at, uint32_t v) { std::memcpy(&b[at], &v, 4); }
// Recomputes the CRC of the block at `pos` (after a deliberate edit of its payload), so that the
// reader's own sanity limits, not the CRC, must catch the edit.
void fix_crc(Bytes& b, size_t pos) {
  const uint32_t len = u32_at(b, pos + 4);
  set_u32(b, pos + 8 + len, io::crc32(&b[pos + 8], len));
}

struct Recording {
  std::string path;
  std::vector<Frame> frames;
  std::vector<uint64_t> frame_end;  // file size after each frame
  uint64_t header_end = 0;          // first frame block
  uint64_t index_offset = 0;
  Bytes bytes;
};

Recording make_recording(const std::filesystem::path& dir, int n = 5) {
  Recording rec;
  rec.path = (dir / "good.rgbd").string();
  auto header = small_rgbd_header(io::RgbdCodec::Zstd);
  {
    io::RgbdWriter w(rec.path, header);
    rec.header_end = w.bytes_written();
    for (int i = 0; i < n; ++i) {
      w.write(rec.frames.emplace_back(make_rgbd_frame(header, i, true)));
      rec.frame_end.push_back(w.bytes_written());
    }
    rec.index_offset = w.bytes_written();
  }
  rec.bytes = load(rec.path);
  return rec;
}

// Opens `path` and reads every frame; returns how many read back identical to `expected`.
// Any error must be an InputError naming the file.
size_t read_all(const std::string& path, const std::vector<Frame>& expected, size_t& count) {
  io::RgbdReader r(path);
  count = r.frame_count();
  Frame f;
  size_t same = 0;
  for (size_t i = 0; i < r.frame_count(); ++i) {
    try {
      r.read(i, f);
      same += i < expected.size() && bit_identical(f, expected[i]);
    } catch (const InputError& e) {
      CHECK(std::string(e.what()).find(path + ": frame " + std::to_string(i) + ": ") == 0);
    }
  }
  return same;
}

}  // namespace

TEST_CASE("rgbd truncated at many cut points: never a crash, complete frames still read") {
  auto dir = test::scratch_dir("rgbd-truncate");
  const Recording rec = make_recording(dir);
  const auto cut = (dir / "cut.rgbd").string();
  std::vector<uint64_t> points;
  for (uint64_t p = 0; p < rec.bytes.size(); p += 97) points.push_back(p);  // mid-header, mid-frame, ...
  for (uint64_t e : rec.frame_end) points.insert(points.end(), {e - 1, e, e + 1});
  for (uint64_t p : {uint64_t(1), uint64_t(7), uint64_t(8), uint64_t(12), rec.header_end - 1, rec.header_end,
                     rec.index_offset + 5, rec.index_offset + 40, uint64_t(rec.bytes.size() - 9),
                     uint64_t(rec.bytes.size() - 1)})
    points.push_back(p);
  int opened = 0, refused = 0;
  for (uint64_t p : points) {
    if (p >= rec.bytes.size()) continue;
    CAPTURE(p);
    save(cut, Bytes(rec.bytes.begin(), rec.bytes.begin() + long(p)));
    if (p < rec.header_end) {
      // Without a complete header there is nothing to read: a clear refusal.
      CHECK_THROWS_WITH_AS(io::RgbdReader{cut}, contains(cut + ": "), InputError);
      ++refused;
      continue;
    }
    size_t complete = 0;
    while (complete < rec.frame_end.size() && rec.frame_end[complete] <= p) ++complete;
    size_t count = 0;
    const size_t same = read_all(cut, rec.frames, count);
    CHECK(count == complete);
    CHECK(same == complete);
    io::RgbdReader r(cut);
    CHECK_FALSE(r.indexed());
    if (p > rec.index_offset) {
      CHECK(r.lost_frames() == 0);  // cut in the index: every frame is there
      CHECK(r.recovery_note().find("index after them is cut off") != std::string::npos);
    } else if (p > (complete ? rec.frame_end[complete - 1] : rec.header_end)) {
      CHECK(r.lost_frames() == 1);  // cut mid-frame: the partial frame is reported
      CHECK(r.recovery_note().find("lost 1 frame (") != std::string::npos);
    }
    ++opened;
  }
  CHECK(opened > 20);
  CHECK(refused > 5);
}

TEST_CASE("rgbd flipped bytes: CRC errors name the file and the frame") {
  auto dir = test::scratch_dir("rgbd-flip");
  const Recording rec = make_recording(dir);
  const auto bad = (dir / "bad.rgbd").string();
  Frame f;

  SUBCASE("in a frame block of an indexed file") {
    Bytes b = rec.bytes;
    b[rec.frame_end[1] + 40] ^= 0x10;  // inside frame 2's FRAM payload
    save(bad, b);
    io::RgbdReader r(bad);
    CHECK(r.indexed());
    CHECK(r.frame_count() == 5);
    CHECK_THROWS_WITH_AS(r.read(2, f), contains(bad + ": frame 2: CRC mismatch in the FRAM block at byte"),
                         InputError);
    r.read(3, f);  // the others are fine
    CHECK(bit_identical(f, rec.frames[3]));
    r.seek(2);
    CHECK_THROWS_AS(r.next(f), InputError);
    REQUIRE(r.next(f));  // reported once, then skipped
    CHECK(f.index == 3);
  }
  SUBCASE("in an annotation block") {
    Bytes b = rec.bytes;
    b[rec.frame_end[2] - 10] ^= 0x01;  // frame 2's ANNO payload (the block ends 4 CRC bytes later)
    save(bad, b);
    io::RgbdReader r(bad);
    CHECK_THROWS_WITH_AS(r.read(2, f),
                         contains(bad + ": frame 2: annotation: CRC mismatch in the ANNO block"), InputError);
  }
  SUBCASE("in the header") {
    Bytes b = rec.bytes;
    b[30] ^= 0x80;
    save(bad, b);
    CHECK_THROWS_WITH_AS(io::RgbdReader{bad}, contains(bad + ": header: CRC mismatch in the HEAD block"),
                         InputError);
  }
  SUBCASE("in the index: falls back to a scan") {
    Bytes b = rec.bytes;
    b[rec.index_offset + 20] ^= 0x04;
    save(bad, b);
    io::RgbdReader r(bad);
    CHECK_FALSE(r.indexed());
    CHECK(r.frame_count() == 5);
    CHECK(r.recovery_note().find("index damaged (CRC mismatch in the INDX block") != std::string::npos);
    r.read(4, f);
    CHECK(bit_identical(f, rec.frames[4]));
  }
  SUBCASE("in a frame of an unindexed file: the scan stops before it") {
    Bytes b(rec.bytes.begin(), rec.bytes.begin() + long(rec.frame_end[4]));  // no index
    b[rec.frame_end[2] + 30] ^= 0x40;                                        // frame 3
    save(bad, b);
    io::RgbdReader r(bad);
    CHECK(r.frame_count() == 3);
    CHECK(r.lost_frames() == 2);
    CHECK(r.lost_bytes() == rec.frame_end[4] - rec.frame_end[2]);
    CHECK(r.recovery_note().find("read 3 complete frames, lost 2 frames (") != std::string::npos);
    CHECK(r.recovery_note().find("CRC mismatch in the FRAM block") != std::string::npos);
  }
  SUBCASE("every 13th byte flipped in turn: only InputErrors, never a crash") {
    size_t errors = 0, opened = 0;
    for (size_t at = 0; at < rec.bytes.size(); at += 13) {
      Bytes b = rec.bytes;
      b[at] ^= 0xA5;
      save(bad, b);
      try {
        size_t count = 0;
        const size_t same = read_all(bad, rec.frames, count);
        CHECK(same <= count);
        CHECK(same >= 4);  // one flip damages at most one frame (or the index, then all are rescanned)
        ++opened;
      } catch (const InputError& e) {
        CHECK(std::string(e.what()).find(bad + ": ") == 0);
        ++errors;
      }
    }
    CHECK(errors > 0);  // flips in the preamble or header
    CHECK(opened > errors);
  }
}

TEST_CASE("rgbd wrong magic, unknown version, empty and short files") {
  auto dir = test::scratch_dir("rgbd-magic");
  const Recording rec = make_recording(dir, 2);
  const auto bad = (dir / "bad.rgbd").string();
  Bytes b = rec.bytes;
  std::memcpy(b.data(), "RIFF", 4);
  save(bad, b);
  CHECK_THROWS_WITH_AS(io::RgbdReader{bad},
                       contains(bad + ": not a .rgbd file (starts with 'RIFF', expected 'RGBD')"),
                       InputError);
  b = rec.bytes;
  set_u32(b, 4, 2);
  save(bad, b);
  CHECK_THROWS_WITH_AS(io::RgbdReader{bad},
                       contains(bad + ": unknown .rgbd format version 2 (this build reads version 1)"),
                       InputError);
  save(bad, {});
  CHECK_THROWS_WITH_AS(io::RgbdReader{bad}, contains(bad + ": empty file (not a .rgbd recording)"),
                       InputError);
  save(bad, {'R', 'G', 'B'});
  CHECK_THROWS_WITH_AS(io::RgbdReader{bad}, contains(bad + ": too short (3 bytes)"), InputError);
  CHECK_THROWS_WITH_AS(io::RgbdReader{(dir / "absent.rgbd").string()}, contains("absent.rgbd: cannot open"),
                       InputError);
}

TEST_CASE("rgbd hostile sizes with valid CRCs are refused before allocating") {
  auto dir = test::scratch_dir("rgbd-hostile");
  const Recording rec = make_recording(dir, 2);
  const auto bad = (dir / "bad.rgbd").string();
  const size_t head = 8, payload = head + 8;  // header block and its payload
  Frame f;

  SUBCASE("huge dimensions") {
    Bytes b = rec.bytes;
    set_u32(b, payload, 100000);
    fix_crc(b, head);
    save(bad, b);
    CHECK_THROWS_WITH_AS(io::RgbdReader{bad},
                         contains(bad + ": header: absurd dimensions 100000x30 (limit 4096x4096)"),
                         InputError);
    set_u32(b, payload, 0xFFFFFFFFu);
    set_u32(b, payload + 4, 0xFFFFFFFFu);
    fix_crc(b, head);
    save(bad, b);
    CHECK_THROWS_WITH_AS(io::RgbdReader{bad}, contains("absurd dimensions"), InputError);
  }
  SUBCASE("huge metadata length") {
    Bytes b = rec.bytes;
    const size_t meta_len_at = payload + 8 + 32 + 4 + 4 + 4 + 8;
    set_u32(b, meta_len_at, 0xFFFFFFF0u);
    fix_crc(b, head);
    save(bad, b);
    CHECK_THROWS_WITH_AS(io::RgbdReader{bad},
                         contains(bad + ": header: metadata of 4294967280 bytes (limit 1048576)"),
                         InputError);
  }
  SUBCASE("a block claiming 4 GB") {
    Bytes b = rec.bytes;
    set_u32(b, rec.header_end + 4, 0xFFFFFF00u);  // frame 0's length
    save(bad, b);
    io::RgbdReader r(bad);  // the index still points at frame 0
    CHECK_THROWS_WITH_AS(r.read(0, f), contains(bad + ": frame 0: FRAM block of 4294967040 bytes at byte"),
                         InputError);
    r.read(1, f);
    CHECK(bit_identical(f, rec.frames[1]));
  }
  SUBCASE("a billion people, a huge label, a huge joint count") {
    const size_t anno = rec.header_end + 12 + u32_at(rec.bytes, rec.header_end + 4);  // frame 0's ANNO block
    REQUIRE(std::memcmp(&rec.bytes[anno], "ANNO", 4) == 0);
    Bytes b = rec.bytes;
    set_u32(b, anno + 8, 1'000'000'000u);
    fix_crc(b, anno);
    save(bad, b);
    {
      io::RgbdReader r(bad);
      CHECK_THROWS_WITH_AS(r.read(0, f), contains(bad + ": frame 0: 1000000000 people (limit 1024)"),
                           InputError);
    }
    b = rec.bytes;
    b[anno + 8 + 4 + 4] = 0xFF, b[anno + 8 + 4 + 5] = 0xFF;  // person 0's action length
    fix_crc(b, anno);
    save(bad, b);
    {
      io::RgbdReader r(bad);
      CHECK_THROWS_WITH_AS(r.read(0, f), contains("frame 0: action label of 65535 bytes (limit 1024)"),
                           InputError);
    }
    b = rec.bytes;
    const size_t joints_at = anno + 8 + 4 + 4 + 2 + rec.frames[0].truth.people[0].action.size();
    b[joints_at] = 0x00, b[joints_at + 1] = 0x04;  // 1024 joints: within the limit, but not in the block
    fix_crc(b, anno);
    save(bad, b);
    {
      io::RgbdReader r(bad);
      CHECK_THROWS_WITH_AS(r.read(0, f), contains("frame 0: joints runs past the end of the block"),
                           InputError);
    }
  }
  SUBCASE("a section claiming another raw size") {
    Bytes b = rec.bytes;
    const size_t depth_section = rec.header_end + 8 + 20;  // after the frame prefix
    set_u32(b, depth_section + 4, 7);
    fix_crc(b, rec.header_end);
    save(bad, b);
    io::RgbdReader r(bad);
    CHECK_THROWS_WITH_AS(r.read(0, f), contains("frame 0: section holds 7 bytes, expected 2400"), InputError);
  }
}
