// .rgbd container: round trips (both codecs, annotations, NaN flow), seeking, and recovery of a
// file whose writer never closed.
#include "actiond/core/error.hpp"
#include "actiond/io/crc32.hpp"
#include "actiond/io/rgbd_file.hpp"
#include "rgbd_test_frames.hpp"
#include "test_support.hpp"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

using namespace actiond;
using actiond::test::bit_identical;
using actiond::test::make_rgbd_frame;
using actiond::test::small_rgbd_header;

TEST_CASE("rgbd round trip is bit-identical with both codecs, annotations and NaN flow") {
  auto dir = test::scratch_dir("rgbd-roundtrip");
  for (auto codec : {io::RgbdCodec::Zstd, io::RgbdCodec::Lz4, io::RgbdCodec::None}) {
    CAPTURE(int(codec));
    auto header = small_rgbd_header(codec);
    const auto path = (dir / ("c" + std::to_string(int(codec)) + ".rgbd")).string();
    std::vector<Frame> written;
    {
      io::RgbdWriter w(path, header);
      for (int i = 0; i < 12; ++i) {
        written.push_back(make_rgbd_frame(header, i, /*annotated=*/i % 3 != 2));
        w.write(written.back());
      }
      CHECK(w.frames_written() == 12);
    }  // the destructor closes
    io::RgbdReader r(path);
    CHECK(r.indexed());
    CHECK(r.recovery_note().empty());
    CHECK(r.header() == header);
    REQUIRE(r.frame_count() == 12);
    Frame f;
    for (size_t i = 0; i < 12; ++i) {
      REQUIRE(r.next(f));
      CHECK(bit_identical(f, written[i]));
      CHECK(r.timestamp_ns(i) == written[i].timestamp_ns);
    }
    CHECK_FALSE(r.next(f));
    // NaN flow survives bit-exactly, payload and sign included.
    r.read(0, f);
    REQUIRE(f.truth.flow.size() == 40 * 30 * 3);
    CHECK(std::isnan(f.truth.flow[0]));
    uint32_t bits;
    std::memcpy(&bits, &f.truth.flow[4], 4);
    CHECK(bits == 0x7FC0BEEFu);
    CHECK(std::signbit(f.truth.flow[6]));
    // A frame without truth after one with truth: the reused Frame's truth is cleared.
    r.read(2, f);
    CHECK(f.truth.empty());
  }
}

TEST_CASE("rgbd compresses smooth depth and keeps frames without a stream") {
  auto dir = test::scratch_dir("rgbd-streams");
  auto header = small_rgbd_header(io::RgbdCodec::Zstd);
  const auto path = (dir / "s.rgbd").string();
  Frame a = make_rgbd_frame(header, 0, false), b = make_rgbd_frame(header, 1, false);
  b.color = {};  // a dropped colour frame
  {
    io::RgbdWriter w(path, header);
    w.write(a);
    w.write(b);
  }
  io::RgbdReader r(path);
  Frame f;
  r.read(1, f);
  CHECK(f.color.empty());
  CHECK(f.depth == b.depth);
  r.read(0, f);  // reusing the Frame: colour comes back
  CHECK(f == a);
}

TEST_CASE("rgbd seek and random access") {
  auto dir = test::scratch_dir("rgbd-seek");
  auto header = small_rgbd_header(io::RgbdCodec::Lz4);
  const auto path = (dir / "k.rgbd").string();
  std::vector<Frame> written;
  {
    io::RgbdWriter w(path, header);
    for (int i = 0; i < 9; ++i) w.write(written.emplace_back(make_rgbd_frame(header, i, i % 2 == 0)));
    w.close();
    w.close();  // idempotent
    CHECK_THROWS_AS(w.write(written[0]), std::logic_error);
  }
  io::RgbdReader r(path);
  Frame f;
  for (size_t i : {7u, 2u, 8u, 0u, 5u}) {
    r.read(i, f);
    CHECK(bit_identical(f, written[i]));
  }
  r.seek(6);
  CHECK(r.next_index() == 6);
  REQUIRE(r.next(f));
  CHECK(bit_identical(f, written[6]));
  r.seek(9);
  CHECK_FALSE(r.next(f));
  CHECK_THROWS_WITH_AS(r.seek(10), doctest::Contains("seek to frame 10 of 9"), InputError);
  CHECK_THROWS_WITH_AS(r.read(9, f), doctest::Contains("frame 9: out of range (9 frames)"), InputError);
}

TEST_CASE("rgbd writer refuses frames that do not fit the header, leaving the file intact") {
  auto dir = test::scratch_dir("rgbd-refuse");
  auto header = small_rgbd_header(io::RgbdCodec::Zstd);
  const auto path = (dir / "r.rgbd").string();
  Frame good = make_rgbd_frame(header, 0, true);
  {
    io::RgbdWriter w(path, header);
    w.write(good);
    Frame bad = good;
    bad.depth.resize(header.intrinsics.width + 1, header.intrinsics.height);
    CHECK_THROWS_WITH_AS(w.write(bad), doctest::Contains("frame 1: depth is 41x30, the file is 40x30"),
                         InputError);
    bad = good;
    bad.depth.unit_m = 0.0002f;
    CHECK_THROWS_WITH_AS(w.write(bad), doctest::Contains("depth unit"), InputError);
    bad = good;
    bad.truth.flow.pop_back();
    CHECK_THROWS_WITH_AS(w.write(bad), doctest::Contains("scene flow of 3599 floats, expected 3600"),
                         InputError);
    bad = good;
    bad.truth.people[0].action.assign(2000, 'x');
    CHECK_THROWS_WITH_AS(w.write(bad), doctest::Contains("action label of 2000 bytes (limit 1024)"),
                         InputError);
    w.write(good);
  }
  io::RgbdReader r(path);
  CHECK(r.indexed());
  CHECK(r.frame_count() == 2);
  auto bad_header = header;
  bad_header.intrinsics.width = 5000;
  CHECK_THROWS_WITH_AS(io::RgbdWriter((dir / "h.rgbd").string(), bad_header),
                       doctest::Contains("absurd dimensions 5000x30"), InputError);
  CHECK_THROWS_WITH_AS(io::RgbdWriter((dir / "no-such-dir" / "x.rgbd").string(), header),
                       doctest::Contains("cannot create"), InputError);
}

TEST_CASE("rgbd file whose writer died is read to its last complete frame") {
  auto dir = test::scratch_dir("rgbd-died");
  auto header = small_rgbd_header(io::RgbdCodec::Zstd);
  const auto full = (dir / "full.rgbd").string();
  std::vector<Frame> written;
  std::vector<uint64_t> ends;  // file size after each frame
  {
    io::RgbdWriter w(full, header);
    for (int i = 0; i < 5; ++i) {
      w.write(written.emplace_back(make_rgbd_frame(header, i, true)));
      ends.push_back(w.bytes_written());
    }
  }
  // Cut right after frame 3 (no index: the writer died between frames).
  const auto cut = (dir / "cut.rgbd").string();
  std::filesystem::copy_file(full, cut);
  std::filesystem::resize_file(cut, ends[3]);
  {
    io::RgbdReader r(cut);
    CHECK_FALSE(r.indexed());
    CHECK(r.frame_count() == 4);
    CHECK(r.lost_bytes() == 0);
    CHECK(r.recovery_note() == cut + ": no index (writer did not close); read 4 complete frames");
    Frame f;
    r.read(3, f);
    CHECK(bit_identical(f, written[3]));
  }
  // Cut in the middle of frame 4.
  std::filesystem::resize_file(cut, ends[3] + (ends[4] - ends[3]) / 2);
  {
    io::RgbdReader r(cut);
    CHECK(r.frame_count() == 4);
    CHECK(r.lost_frames() == 1);
    CHECK(r.lost_bytes() == (ends[4] - ends[3]) / 2);
    CHECK(r.recovery_note().find("read 4 complete frames, lost 1 frame (" + std::to_string(r.lost_bytes()) +
                                 " bytes") != std::string::npos);
  }
}

TEST_CASE("rgbd CRC32 is the standard IEEE one (zlib, PNG)") {
  CHECK(io::crc32("123456789", 9) == 0xCBF43926u);
  CHECK(io::crc32("", 0) == 0u);
  // Continuation over pieces gives the CRC of the whole, across the 8-byte fast path.
  const std::string s = "The quick brown fox jumps over the lazy dog";
  CHECK(io::crc32(s.data(), s.size()) == 0x414FA339u);
  CHECK(io::crc32(s.data() + 11, s.size() - 11, io::crc32(s.data(), 11)) == 0x414FA339u);
}
