#include "actiond/core/error.hpp"
#include "actiond/io/mat_file.hpp"
#include "actiond/io/msr3d.hpp"
#include "test_support.hpp"

#include <cstring>
#include <fstream>
#include <iterator>

using namespace actiond;
namespace fs = std::filesystem;

namespace {

std::vector<uint8_t> slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}
void write_bytes(const fs::path& p, const std::vector<uint8_t>& b) {
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}
template <class T>
void put(std::vector<uint8_t>& b, T v) {
  const auto* p = reinterpret_cast<const uint8_t*>(&v);
  b.insert(b.end(), p, p + sizeof v);
}
void pad8(std::vector<uint8_t>& b, size_t from) {
  while ((b.size() - from) % 8) b.push_back(0);
}

// An uncompressed level-5 MAT-file with one uint16-stored double array, written from the format
// description (independently of the reader).
std::vector<uint8_t> mat_file(const std::string& name, const std::vector<int32_t>& dims,
                              const std::vector<uint16_t>& values, int mx_class = 6) {
  std::vector<uint8_t> b(128, ' ');
  std::memcpy(b.data(), "MATLAB 5.0 MAT-file, written by test_msr3d", 42);
  b[124] = 0x00, b[125] = 0x01, b[126] = 'I', b[127] = 'M';
  std::vector<uint8_t> m;
  put(m, uint32_t(6)), put(m, uint32_t(8)), put(m, uint32_t(mx_class)), put(m, uint32_t(0));  // array flags
  put(m, uint32_t(5)), put(m, uint32_t(4 * dims.size()));
  for (int32_t d : dims) put(m, d);
  pad8(m, 0);
  put(m, uint32_t(1)), put(m, uint32_t(name.size()));
  m.insert(m.end(), name.begin(), name.end());
  pad8(m, 0);
  put(m, uint32_t(4)), put(m, uint32_t(2 * values.size()));
  for (uint16_t v : values) put(m, v);
  pad8(m, 0);
  put(b, uint32_t(14)), put(b, uint32_t(m.size()));
  b.insert(b.end(), m.begin(), m.end());
  return b;
}

std::string mat_error(const std::vector<uint8_t>& bytes, const std::string& var = "depth") {
  try {
    io::parse_mat_variable(bytes.data(), bytes.size(), "x.mat", var);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("MSR Action3D a01_s01_e01: 54 frames of 320x240 segmented depth") {
  ACTIOND_REQUIRE_DATA("msr-action3d");
  const auto path = test::shared_data("msr-action3d/depth/a01_s01_e01_sdepth.mat");
  // The raw array, checked against an independent reader (Python zlib + struct).
  io::MatArray a = io::read_mat_variable(path.string(), "depth");
  CHECK(a.mx_class == 6);     // double
  CHECK(a.stored_type == 4);  // stored as miUINT16
  CHECK(a.dims == std::vector<size_t>{240, 320, 54});
  CHECK(a.values[120 + 240 * 160] == 523.0f);

  io::Msr3dClip clip = io::read_msr3d_clip(path.string());
  CHECK(clip.name.action == 1);
  CHECK(clip.name.action_name() == "high_arm_wave");
  CHECK(clip.name.actor_name() == "s01");
  CHECK(clip.name.rep == 1);
  REQUIRE(clip.frames.size() == 54);
  CHECK(clip.clamped == 0);
  const Frame& f0 = clip.frames[0];
  CHECK(f0.depth.width == 320);
  CHECK(f0.depth.height == 240);
  CHECK(f0.depth.unit_m == 0.001f);
  CHECK(f0.color.empty());
  CHECK(f0.depth.at(120, 160) == 523 * 5);
  size_t valid = 0, person = 0;
  uint64_t sum = 0;
  for (size_t i = 0; i < f0.depth.data.size(); ++i) {
    valid += f0.depth.data[i] != 0, sum += f0.depth.data[i];
    person += f0.truth.instance[i];
    CHECK((f0.truth.instance[i] == 1) == (f0.depth.data[i] != 0));
  }
  CHECK(valid == 7262);
  CHECK(person == 7262);
  CHECK(sum == 3761803u * 5);
  REQUIRE(f0.truth.people.size() == 1);
  CHECK(f0.truth.people[0].id == 1);
  CHECK(f0.truth.people[0].action == "high_arm_wave");
  CHECK(clip.frames[53].timestamp_ns == int64_t(std::llround(53 * 1e9 / 15)));
  CHECK(clip.frames[53].index == 53);
  // Raw 400..556 over the clip: the person at 2.0 .. 2.8 m.
  uint16_t lo = 65535, hi = 0;
  for (const Frame& f : clip.frames)
    for (uint16_t d : f.depth.data)
      if (d) lo = std::min(lo, d), hi = std::max(hi, d);
  CHECK(lo == 2000);
  CHECK(hi == 2780);

  io::Msr3dParams p;
  p.depth_scale_mm = 200.0;  // 556 x 200 > 65535: clamped, counted
  io::Msr3dClip big = io::read_msr3d_clip(path.string(), p);
  CHECK(big.clamped > 0);
  CHECK(big.frames[0].depth.at(120, 160) == 65535);
}

TEST_CASE("MSR Action3D names") {
  auto n = io::parse_msr3d_name("/d/a20_s09_e03_sdepth.mat");
  REQUIRE(n);
  CHECK(n->action == 20);
  CHECK(n->action_name() == "pick_up_and_throw");
  CHECK(n->actor_name() == "s09");
  CHECK(n->rep == 3);
  CHECK(n->stem == "a20_s09_e03");
  CHECK(!io::parse_msr3d_name("a21_s01_e01_sdepth.mat"));
  CHECK(!io::parse_msr3d_name("a00_s01_e01_sdepth.mat"));
  CHECK(!io::parse_msr3d_name("a01_s01_e01_skeleton.txt"));
  CHECK(!io::parse_msr3d_name("a1_s01_e01_sdepth.mat"));
  CHECK(io::kMsr3dActions[11] == std::string("side_boxing"));
}

TEST_CASE("MAT-file reader: a hand-written uncompressed file, and every error path") {
  std::vector<uint16_t> v = {1, 2, 3, 4, 5, 6};
  auto good = mat_file("depth", {2, 3}, v);
  io::MatArray a = io::parse_mat_variable(good.data(), good.size(), "x.mat", "depth");
  CHECK(a.dims == std::vector<size_t>{2, 3});
  CHECK(a.values == std::vector<float>{1, 2, 3, 4, 5, 6});

  CHECK(mat_error({}).find("x.mat': byte offset 0: not a MATLAB 5 MAT-file") != std::string::npos);
  auto big_endian = good;
  big_endian[126] = 'M', big_endian[127] = 'I';
  CHECK(mat_error(big_endian).find("big-endian") != std::string::npos);
  CHECK(mat_error(good, "rgb").find("no variable 'rgb' (found: depth)") != std::string::npos);
  auto cut = good;
  cut.resize(good.size() - 9);
  CHECK(mat_error(cut).find("byte offset 128: element of type 14 claims") != std::string::npos);
  auto cut_tag = good;
  cut_tag.resize(132);
  CHECK(mat_error(cut_tag).find("byte offset 128: element tag runs past the end") != std::string::npos);
  CHECK(mat_error(mat_file("depth", {2, 4}, v)).find("real part holds 12 bytes, dimensions need 8 values") !=
        std::string::npos);
  CHECK(mat_error(mat_file("depth", {2, -3}, v)).find("negative dimension -3") != std::string::npos);
  CHECK(mat_error(mat_file("depth", {2, 3}, v, 1)).find("has MATLAB class 1") != std::string::npos);  // a cell
  auto badflags = good;
  badflags[136] = 5;  // array flags as miINT32
  CHECK(mat_error(badflags).find("byte offset 136: array flags") != std::string::npos);

  // A wrong shape for MSR, through the clip reader (the error names the file and the dimensions).
  auto dir = test::scratch_dir("msr3d-errors");
  write_bytes(dir / "a01_s01_e01_sdepth.mat", good);
  CHECK_THROWS_WITH_AS(io::read_msr3d_clip((dir / "a01_s01_e01_sdepth.mat").string()),
                       doctest::Contains("a01_s01_e01_sdepth.mat': 'depth' has dimensions 2 x 3, expected 240 x 320 x T"),
                       InputError);
  write_bytes(dir / "clip.mat", good);
  CHECK_THROWS_WITH_AS(io::read_msr3d_clip((dir / "clip.mat").string()), doctest::Contains("name is not aXX_sYY_eZZ"),
                       InputError);
  CHECK_THROWS_WITH_AS(io::read_msr3d_clip((dir / "a02_s01_e01_sdepth.mat").string()),
                       doctest::Contains("cannot open MAT-file"), InputError);
}

TEST_CASE("MAT-file reader: truncated and corrupt compressed data of a real file") {
  ACTIOND_REQUIRE_DATA("msr-action3d");
  const auto real = slurp(test::shared_data("msr-action3d/depth/a01_s03_e01_sdepth.mat"));
  REQUIRE(real.size() > 10000);
  // Cut inside the compressed element: its size no longer fits.
  std::vector<uint8_t> cut(real.begin(), real.begin() + long(real.size() / 2));
  CHECK(mat_error(cut).find("byte offset 128: element of type 15 claims") != std::string::npos);
  // A flipped byte in the middle of the zlib stream: the inflater or the Adler-32 check must catch it.
  for (size_t at : {real.size() / 3, real.size() / 2, real.size() - 6}) {
    CAPTURE(at);
    auto bad = real;
    bad[at] ^= 0x5a;
    std::string e = mat_error(bad);
    CHECK_MESSAGE((e.find("zlib stream is corrupt") != std::string::npos ||
                   e.find("fails its Adler-32 check") != std::string::npos || e.find("decompressed") != std::string::npos),
                  e);
  }
  // A corrupt zlib header.
  auto hdr = real;
  hdr[136] = 0x00;
  CHECK(mat_error(hdr).find("byte offset 136: zlib stream is corrupt") != std::string::npos);
}
