#include "actiond/core/error.hpp"
#include "actiond/io/pcd_reader.hpp"
#include "test_support.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>

using namespace actiond;

namespace {

void write_file(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream f(p, std::ios::binary);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}
template <class T>
void append(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof v);
}
// LZF with literal runs only: valid input for any LZF decoder, written independently of ours.
std::string lzf_literals(const std::string& raw) {
  std::string out;
  for (size_t i = 0; i < raw.size(); i += 32) {
    size_t n = std::min<size_t>(32, raw.size() - i);
    out.push_back(char(n - 1));
    out.append(raw, i, n);
  }
  return out;
}
std::string error_of(const std::string& path) {
  try {
    io::read_pcd(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("LZF decompression: literals, overlapping back references, strict bounds") {
  // "abc" literal, then a back reference of length 7 at distance 3 (overlapping: "abcabca"),
  // then an extended-length reference (len field 7 + extra byte).
  const uint8_t in[] = {2, 'a', 'b', 'c', (5 << 5) | 0, 2, (7 << 5) | 0, 3, 0};
  uint8_t out[64] = {};
  long n = io::lzf_decompress(in, sizeof in, out, sizeof out);
  // 3 literal + (5 + 2) at distance 3 + (7 + 3 + 2) at distance 1 = 22 bytes
  REQUIRE(n == 22);
  CHECK(std::string(reinterpret_cast<char*>(out), 22) == "abcabcabca" + std::string(12, 'a'));

  size_t at = 99;
  CHECK(io::lzf_decompress(in, sizeof in, out, 21, &at) == -1);  // output too small for the last run
  CHECK(at == 6);
  const uint8_t before_start[] = {0, 'a', (1 << 5) | 0, 1};  // distance 2 with 1 byte written
  CHECK(io::lzf_decompress(before_start, sizeof before_start, out, sizeof out, &at) == -1);
  CHECK(at == 2);
  const uint8_t short_literal[] = {4, 'a', 'b'};  // run of 5, only 2 bytes follow
  CHECK(io::lzf_decompress(short_literal, sizeof short_literal, out, sizeof out, &at) == -1);
  CHECK(at == 0);
  const uint8_t cut_reference[] = {0, 'a', (1 << 5)};  // distance byte missing
  CHECK(io::lzf_decompress(cut_reference, sizeof cut_reference, out, sizeof out, &at) == -1);
  CHECK(at == 2);
  const uint8_t cut_length[] = {0, 'a', (7 << 5)};  // extended length byte missing
  CHECK(io::lzf_decompress(cut_length, sizeof cut_length, out, sizeof out, &at) == -1);
}

TEST_CASE("PCD pcd-desk: organised binary_compressed Kinect frames") {
  ACTIOND_REQUIRE_DATA("pcd-desk");
  const auto dir = test::shared_data("pcd-desk");
  // Valid-point counts and values from an independent decoder (a 20-line Python LZF reader).
  struct Expect {
    const char* file;
    size_t valid;
  } frames[] = {{"frame_20121214T142255.814212.pcd", 271575},
                {"frame_20121214T142256.068683.pcd", 271395},
                {"frame_20121214T142256.332395.pcd", 271328}};
  io::PcdReader reader;
  PointCloud cloud;
  for (const auto& e : frames) {
    CAPTURE(e.file);
    reader.read((dir / e.file).string(), cloud);
    CHECK(reader.header().data == io::PcdData::BinaryCompressed);
    CHECK(reader.header().has_color());
    REQUIRE(cloud.width == 640);
    REQUIRE(cloud.height == 480);
    REQUIRE(cloud.size() == 307200);
    size_t valid = 0;
    float zmin = 1e9f, zmax = 0;
    double max_reproj = 0, sum_r = 0, sum_g = 0, sum_b = 0;
    for (int row = 0; row < 480; ++row)
      for (int col = 0; col < 640; ++col) {
        size_t i = cloud.index(row, col);
        if (!cloud.valid(i)) {
          CHECK(std::isnan(cloud.x[i]));  // invalid points are NaN in all three coordinates
          continue;
        }
        ++valid;
        zmin = std::min(zmin, cloud.z[i]), zmax = std::max(zmax, cloud.z[i]);
        // The points lie on the rays of their pixels (fx = fy = 525, centre (320, 240) as PCL's grabber has it).
        double u = 525.0 * cloud.x[i] / cloud.z[i] + 320, v = 525.0 * cloud.y[i] / cloud.z[i] + 240;
        max_reproj = std::max({max_reproj, std::abs(u - col), std::abs(v - row)});
        sum_r += cloud.r[i], sum_g += cloud.g[i], sum_b += cloud.b[i];
      }
    CHECK(valid == e.valid);
    CHECK(zmin > 0.6f);  // desk scene: 0.67 .. 1.73 m
    CHECK(zmax < 1.8f);
    CHECK(max_reproj < 0.01);
    CHECK(sum_r / valid == doctest::Approx(72.5).epsilon(0.02));  // grey-brown office colours
    CHECK(sum_g / valid == doctest::Approx(72.8).epsilon(0.02));
    CHECK(sum_b / valid == doctest::Approx(67.1).epsilon(0.02));
  }
  // The last frame read: the centre pixel, checked against the independent decoder.
  size_t c = cloud.index(240, 320);
  CHECK(cloud.z[c] == doctest::Approx(0.869f));
  CHECK(int(cloud.r[c]) == 0x7a);
  CHECK(int(cloud.g[c]) == 0x74);
  CHECK(int(cloud.b[c]) == 0x6f);
}

TEST_CASE("PCD ascii: unorganised, extra fields skipped, rgb as float bits or integer, NaN invalid") {
  auto dir = test::scratch_dir("pcd-ascii");
  // rgb 0x00ff8040 as the float with those bits (older PCL) and as the integer (newer PCL).
  char float_rgb[64];
  std::snprintf(float_rgb, sizeof float_rgb, "%.9g", double(std::bit_cast<float>(uint32_t(0x00ff8040))));
  std::string text =
      "# .PCD v0.7 - Point Cloud Data file format\n"
      "VERSION 0.7\n"
      "FIELDS x y z normal_x normal_y normal_z rgb\n"
      "SIZE 4 4 4 4 4 4 4\n"
      "TYPE F F F F F F F\n"
      "COUNT 1 1 1 1 1 1 1\n"
      "WIDTH 3\n"
      "HEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\n"
      "POINTS 3\n"
      "DATA ascii\n"
      "0.5 -0.25 1.5 0 0 1 " + std::string(float_rgb) + "\n"
      "nan nan nan 0 0 1 0\n"
      "1 2 3 0.1 0.2 0.3 16744512\n";
  write_file(dir / "a.pcd", text);
  io::PcdReader reader;
  PointCloud c;
  reader.read((dir / "a.pcd").string(), c);
  CHECK(reader.header().data == io::PcdData::Ascii);
  REQUIRE(c.size() == 3);
  CHECK(c.width == 3);
  CHECK(c.height == 1);
  CHECK(!c.organised());
  CHECK(c.x[0] == 0.5f);
  CHECK(c.y[0] == -0.25f);
  CHECK(c.z[0] == 1.5f);
  CHECK(int(c.r[0]) == 0xff);
  CHECK(int(c.g[0]) == 0x80);
  CHECK(int(c.b[0]) == 0x40);
  CHECK(!c.valid(1));
  CHECK(c.z[2] == 3.0f);
  CHECK(int(c.r[2]) == 0xff);  // 16744512 = 0xff8040
  CHECK(int(c.g[2]) == 0x80);
  CHECK(int(c.b[2]) == 0x40);

  // No colour field: colour 0; x NaN alone also makes the point invalid.
  write_file(dir / "b.pcd",
             "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA ascii\n"
             "nan 1 2\n\n4 5 6\n");
  reader.read((dir / "b.pcd").string(), c);
  CHECK(!reader.header().has_color());
  REQUIRE(c.size() == 2);
  CHECK(!c.valid(0));
  CHECK(std::isnan(c.y[0]));
  CHECK(c.valid(1));
  CHECK(int(c.r[1]) == 0);
  CHECK(c.x[1] == 4.0f);
}

TEST_CASE("PCD binary and binary_compressed: organised, mixed types, rgba") {
  auto dir = test::scratch_dir("pcd-binary");
  // 3 x 2 organised: x as double, y z float, a uint8 label, 3 padding floats ("_"), rgba uint32.
  const int w = 3, h = 2;
  auto header = [&](const char* data) {
    return std::string("VERSION 0.7\nFIELDS x y z label _ rgba\nSIZE 8 4 4 1 4 4\nTYPE F F F U F U\n"
                       "COUNT 1 1 1 1 3 1\nWIDTH 3\nHEIGHT 2\nPOINTS 6\nDATA ") +
           data + "\n";
  };
  auto px = [](int i) { return i == 4 ? std::numeric_limits<double>::quiet_NaN() : 0.1 * i; };
  auto rgba = [](int i) { return uint32_t(0xff000000u | (10 * i) << 16 | (20 * i) << 8 | (30 * i)); };
  std::string bin = header("binary");
  for (int i = 0; i < w * h; ++i) {
    append(bin, px(i));
    append(bin, float(-0.2f * i));
    append(bin, float(1.0f + i));
    append(bin, uint8_t(7));
    for (int k = 0; k < 3; ++k) append(bin, 9.0f);
    append(bin, rgba(i));
  }
  write_file(dir / "bin.pcd", bin);

  std::string raw;  // field after field
  for (int i = 0; i < w * h; ++i) append(raw, px(i));
  for (int i = 0; i < w * h; ++i) append(raw, float(-0.2f * i));
  for (int i = 0; i < w * h; ++i) append(raw, float(1.0f + i));
  for (int i = 0; i < w * h; ++i) append(raw, uint8_t(7));
  for (int i = 0; i < w * h * 3; ++i) append(raw, 9.0f);
  for (int i = 0; i < w * h; ++i) append(raw, rgba(i));
  std::string lzf = lzf_literals(raw);
  std::string comp = header("binary_compressed");
  append(comp, uint32_t(lzf.size()));
  append(comp, uint32_t(raw.size()));
  comp += lzf;
  write_file(dir / "comp.pcd", comp);

  for (const char* name : {"bin.pcd", "comp.pcd"}) {
    CAPTURE(name);
    PointCloud c = io::read_pcd((dir / name).string());
    REQUIRE(c.size() == 6);
    CHECK(c.width == 3);
    CHECK(c.height == 2);
    CHECK(c.organised());
    for (int i = 0; i < 6; ++i) {
      CAPTURE(i);
      if (i == 4) {
        CHECK(!c.valid(size_t(i)));
        continue;
      }
      CHECK(c.x[size_t(i)] == doctest::Approx(0.1 * i));
      CHECK(c.y[size_t(i)] == doctest::Approx(-0.2 * i));
      CHECK(c.z[size_t(i)] == doctest::Approx(1.0 + i));
      CHECK(int(c.r[size_t(i)]) == 10 * i);
      CHECK(int(c.g[size_t(i)]) == 20 * i);
      CHECK(int(c.b[size_t(i)]) == 30 * i);
    }
  }
}

TEST_CASE("PCD errors name the file and the line or byte offset") {
  auto dir = test::scratch_dir("pcd-errors");
  const std::string good_head = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n";
  auto check = [&](const std::string& file, const std::string& bytes, const std::string& needle) {
    CAPTURE(file);
    write_file(dir / file, bytes);
    std::string e = error_of((dir / file).string());
    CHECK_MESSAGE(e.find(file) != std::string::npos, e);
    CHECK_MESSAGE(e.find(needle) != std::string::npos, e);
  };
  CHECK(error_of((dir / "absent.pcd").string()).find("cannot open PCD file") != std::string::npos);
  check("empty.pcd", "", "without a DATA line");
  check("nodata.pcd", good_head + "POINTS 2\n", "line 8: header ends without a DATA line");
  check("unknown.pcd", "hello world\n", "line 1: unknown header key 'hello'");
  check("nofields.pcd", "WIDTH 1\nDATA ascii\n", "no FIELDS line");
  check("mismatch.pcd", "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n", "line 1: 3 FIELDS but 2 SIZE");
  check("badtype.pcd", "FIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nWIDTH 1\nDATA ascii\n", "TYPE F with SIZE 3");
  check("noz.pcd", "FIELDS x y w\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n", "lack one of x, y, z");
  check("rgb8.pcd", "FIELDS x y z rgb\nSIZE 4 4 4 8\nTYPE F F F F\nWIDTH 1\nDATA ascii\n", "must have SIZE 4");
  check("points.pcd", good_head + "POINTS 3\nDATA ascii\n", "line 8: POINTS 3 differs from WIDTH x HEIGHT");
  check("width.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH -2\nDATA ascii\n", "line 4: WIDTH expects one integer");
  check("datakind.pcd", good_head + "POINTS 2\nDATA binary_lz4\n", "line 9: DATA 'binary_lz4'");
  check("count.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 0 1\nWIDTH 1\nDATA ascii\n", "COUNT of field 'y'");
  // ascii data
  check("values.pcd", good_head + "POINTS 2\nDATA ascii\n1 2 3\n4 5\n", "line 11: expected 3 values per point, found 2");
  check("nan.pcd", good_head + "POINTS 2\nDATA ascii\n1 2 3\n4 five 6\n", "line 11: field 'y': 'five' is not a number");
  check("short.pcd", good_head + "POINTS 2\nDATA ascii\n1 2 3\n\n", "file ends after 1 of 2 ascii points");
  check("huge.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 100000\nDATA ascii\n1 2 3\n", "cannot fit");
  check("colour.pcd",
        "FIELDS x y z rgba\nSIZE 4 4 4 4\nTYPE F F F U\nWIDTH 1\nDATA ascii\n1 2 3 red\n", "'red' is not a packed colour");
  // binary data
  {
    std::string b = good_head + "POINTS 2\nDATA binary\n";
    const size_t data_at = b.size();
    b.append(20, '\0');  // 24 needed
    check("trunc.pcd", b, "byte offset " + std::to_string(data_at + 20) + ": file ends inside the binary data");
  }
  // binary_compressed data
  const std::string ch = good_head + "POINTS 2\nDATA binary_compressed\n";
  const size_t at = ch.size();
  check("nosizes.pcd", ch + "abc", "byte offset " + std::to_string(at) + ": file ends before the compressed/raw size");
  {
    std::string b = ch;
    append(b, uint32_t(4));
    append(b, uint32_t(25));
    check("rawsize.pcd", b + "0000", "byte offset " + std::to_string(at + 4) + ": raw size 25 differs");
  }
  {
    std::string b = ch;
    append(b, uint32_t(100));
    append(b, uint32_t(24));
    check("compsize.pcd", b + "0000", "compressed size 100 runs past the end");
  }
  {
    std::string b = ch;
    std::string lzf = "\x01zz\x20\x05";  // 2 literals, then a reference 6 bytes back
    append(b, uint32_t(lzf.size()));
    append(b, uint32_t(24));
    check("badref.pcd", b + lzf, "byte offset " + std::to_string(at + 8 + 3) + ": corrupt LZF data");
  }
  {
    std::string b = ch;
    std::string lzf = lzf_literals(std::string(20, 'q'));  // 20 of 24 bytes
    append(b, uint32_t(lzf.size()));
    append(b, uint32_t(24));
    check("shortlzf.pcd", b + lzf, "decompresses to 20 bytes, header says 24");
  }
  {
    std::string b = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1000000\nDATA binary_compressed\n";
    append(b, uint32_t(10));
    append(b, uint32_t(12000000));
    check("ratio.pcd", b + std::string(10, '\0'), "impossible for 10 bytes of LZF data");
  }
}
