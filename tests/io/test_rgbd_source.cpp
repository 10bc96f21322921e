// RgbdSource: frames in order then End, loop with increasing timestamps, pacing and interrupt.
#include "actiond/core/clock.hpp"
#include "actiond/core/error.hpp"
#include "actiond/io/rgbd_source.hpp"
#include "rgbd_test_frames.hpp"
#include "test_support.hpp"

#include <filesystem>
#include <thread>

using namespace actiond;
using actiond::test::bit_identical;
using actiond::test::make_rgbd_frame;
using actiond::test::small_rgbd_header;

namespace {

// Writes n frames 40 ms apart (25 fps); frame i's timestamp is base + i * gap_ns.
std::vector<Frame> write_clip(const std::string& path, int n, int64_t gap_ns = 40'000'000,
                              double fps = 25.0) {
  auto header = small_rgbd_header(io::RgbdCodec::Lz4);
  header.fps = fps;
  std::vector<Frame> frames;
  io::RgbdWriter w(path, header);
  for (int i = 0; i < n; ++i) {
    Frame f = make_rgbd_frame(header, i, i == 1);
    f.timestamp_ns = 5'000'000'000LL + i * gap_ns;
    w.write(frames.emplace_back(std::move(f)));
  }
  return frames;
}

}  // namespace

TEST_CASE("rgbd source delivers frames in order, then End") {
  auto dir = test::scratch_dir("rgbd-source");
  const auto path = (dir / "clip.rgbd").string();
  const auto frames = write_clip(path, 4);
  io::RgbdSource src(path, io::SourceOptions{});
  CHECK(src.describe() == "rgbd:" + path + " (4 frames)");
  CHECK(src.frame_count() == 4);
  CHECK(src.intrinsics() == small_rgbd_header(io::RgbdCodec::Lz4).intrinsics);
  CHECK(src.nominal_fps() == 25.0);
  CHECK_FALSE(src.is_live());
  Frame f;
  for (int i = 0; i < 4; ++i) {
    REQUIRE(src.next(f) == io::ReadStatus::Frame);
    CHECK(bit_identical(f, frames[i]));  // index and timestamps are the recorded ones on the first pass
  }
  CHECK(src.next(f) == io::ReadStatus::End);
  CHECK(src.next(f) == io::ReadStatus::End);
  src.seek(2);
  REQUIRE(src.next(f) == io::ReadStatus::Frame);
  CHECK(f.depth == frames[2].depth);
}

TEST_CASE("rgbd source loops with timestamps that keep increasing") {
  auto dir = test::scratch_dir("rgbd-source-loop");
  const auto path = (dir / "clip.rgbd").string();
  const auto frames = write_clip(path, 3);
  io::SourceOptions opt;
  opt.loop = true;
  io::RgbdSource src(path, opt);
  Frame f;
  int64_t last = -1;
  for (int k = 0; k < 8; ++k) {
    REQUIRE(src.next(f) == io::ReadStatus::Frame);
    CHECK(f.index == uint64_t(k));
    CHECK(f.depth == frames[k % 3].depth);
    CHECK(f.truth.empty() == (k % 3 != 1));
    CHECK(f.timestamp_ns > last);
    last = f.timestamp_ns;
  }
  // Second pass starts one span (80 ms) plus one period (40 ms) after the first.
  CHECK(last == frames[1].timestamp_ns + 2 * 120'000'000LL);
}

TEST_CASE("rgbd source paces at the recorded rate and interrupt() cuts a wait short") {
  auto dir = test::scratch_dir("rgbd-source-paced");
  const auto path = (dir / "clip.rgbd").string();
  io::SourceOptions opt;
  opt.paced = true;
  Frame f;
  {
    write_clip(path, 4);  // 40 ms apart: frame 3 is due 120 ms after frame 0
    io::RgbdSource src(path, opt);
    const int64_t t0 = monotonic_ns();
    int got = 0;
    while (got < 4) {
      auto st = src.next(f);
      REQUIRE((st == io::ReadStatus::Frame || st == io::ReadStatus::Timeout));
      got += st == io::ReadStatus::Frame;
    }
    CHECK(monotonic_ns() - t0 >= 115'000'000);
  }
  {
    write_clip(path, 2, 20'000'000'000LL, 1.0);  // the second frame is due 20 s later
    io::RgbdSource src(path, opt);
    REQUIRE(src.next(f) == io::ReadStatus::Frame);
    std::thread poke([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      src.interrupt();
    });
    const int64_t t0 = monotonic_ns();
    CHECK(src.next(f) == io::ReadStatus::Timeout);
    poke.join();
    CHECK(monotonic_ns() - t0 < 1'500'000'000);  // well before the 2.1 s wait limit
  }
}

TEST_CASE("rgbd source reports a corrupt frame once and an empty recording at open") {
  auto dir = test::scratch_dir("rgbd-source-bad");
  const auto path = (dir / "clip.rgbd").string();
  auto header = small_rgbd_header(io::RgbdCodec::Zstd);
  uint64_t frame1_at = 0;
  {
    io::RgbdWriter w(path, header);
    for (int i = 0; i < 3; ++i) {
      if (i == 1) frame1_at = w.bytes_written();
      w.write(make_rgbd_frame(header, i, false));
    }
  }
  {
    std::FILE* fp = std::fopen(path.c_str(), "r+b");
    REQUIRE(fp);
    std::fseek(fp, long(frame1_at + 40), SEEK_SET);
    const int c = std::fgetc(fp);
    std::fseek(fp, long(frame1_at + 40), SEEK_SET);
    std::fputc(c ^ 0x5A, fp);
    std::fclose(fp);
  }
  io::RgbdSource src(path, io::SourceOptions{});
  Frame f;
  CHECK(src.next(f) == io::ReadStatus::Frame);
  CHECK(src.next(f) == io::ReadStatus::Error);
  CHECK(src.error().find(path + ": frame 1: CRC mismatch") == 0);
  REQUIRE(src.next(f) == io::ReadStatus::Frame);  // skipped, not retried forever
  CHECK(f.depth == make_rgbd_frame(header, 2, false).depth);
  CHECK(src.next(f) == io::ReadStatus::End);
  const auto empty = (dir / "empty.rgbd").string();
  { io::RgbdWriter w(empty, small_rgbd_header(io::RgbdCodec::Zstd)); }
  CHECK_THROWS_WITH_AS(io::RgbdSource(empty, io::SourceOptions{}),
                       doctest::Contains("empty.rgbd: no complete frame in the recording"), InputError);
}
