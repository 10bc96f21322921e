#include "actiond/core/error.hpp"
#include "actiond/io/image_file.hpp"
#include "test_support.hpp"

using namespace actiond;

TEST_CASE("16-bit PNG round trip") {
  io::Image16 img{7, 5, {}};
  for (int i = 0; i < 35; ++i) img.data.push_back(uint16_t(i * 1871 + 3));
  auto p = test::scratch_dir("png16") / "d.png";
  io::write_png16(p.string(), img);
  auto back = io::read_png16(p.string());
  CHECK(back.width == 7);
  CHECK(back.height == 5);
  CHECK(back.data == img.data);
}

TEST_CASE("8-bit PNG round trip and errors") {
  io::Image8 img{4, 3, 3, std::vector<uint8_t>(36)};
  for (int i = 0; i < 36; ++i) img.data[i] = uint8_t(i * 7);
  auto dir = test::scratch_dir("png8");
  io::write_png((dir / "c.png").string(), img);
  CHECK(io::read_image8((dir / "c.png").string(), 3).data == img.data);
  CHECK_THROWS_WITH_AS(io::read_png16((dir / "c.png").string()), doctest::Contains("not a 16-bit PNG"), InputError);
  CHECK_THROWS_WITH_AS(io::read_image8((dir / "none.png").string(), 3), doctest::Contains("none.png"), InputError);
}
