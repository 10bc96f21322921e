#include "actiond/app/background_file.hpp"
#include "actiond/perception/background_model.hpp"

#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

using namespace actiond;
using namespace actiond::perception;

namespace {
// A model that has learned a wall whose depth grows from left to right (2-4 m), QVGA, stride 1.
struct Learned {
  CameraIntrinsics k = CameraIntrinsics{}.scaled(320, 240);
  CloudBuilder builder{k};
  BackgroundModel model{BackgroundParams{}, builder, 1};
  Learned() {
    Frame f;
    f.depth.resize(k.width, k.height);
    for (int v = 0; v < k.height; ++v)
      for (int u = 0; u < k.width; ++u) f.depth.data[size_t(v) * k.width + u] = uint16_t(2000 + 6 * u);
    for (int i = 0; i < 40; ++i) model.update(f, i / 30.0);
  }
};
std::filesystem::path temp_file(const char* name) {
  return std::filesystem::temp_directory_path() / (std::to_string(::getpid()) + "-" + name);
}
}  // namespace

TEST_CASE("background file: saved and loaded back bit for bit; a corrupt, short or foreign file is refused") {
  Learned a;
  REQUIRE(a.model.known() == size_t(320 * 240));
  const std::string path = temp_file("background.bin").string();
  REQUIRE(app::save_background(path, a.model, "openni://") == "");

  Learned b;
  b.model.reset();
  REQUIRE(b.model.known() == 0);
  CHECK(app::load_background(path, b.model, "openni://") == "");
  REQUIRE(b.model.known() == a.model.known());
  for (size_t i = 0; i < a.model.depth().size(); i += 97) CHECK(b.model.depth()[i] == a.model.depth()[i]);

  // Another input (another camera or recording): a fresh start, said so.
  b.model.reset();
  CHECK(app::load_background(path, b.model, "cam2.rgbd").find("learned from input 'openni://'") != std::string::npos);
  CHECK(b.model.known() == 0);

  // Another resolution (the same file, a model with another grid).
  CloudBuilder qqvga(CameraIntrinsics{}.scaled(160, 120));
  BackgroundModel small(BackgroundParams{}, qqvga, 1);
  CHECK(app::load_background(path, small, "openni://").find("160x120") != std::string::npos);
  CHECK(small.known() == 0);

  // One flipped byte in the middle: the CRC finds it.
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(1000);
    f.put('\x5a');
  }
  CHECK(app::load_background(path, b.model, "openni://").find("corrupt") != std::string::npos);
  CHECK(b.model.known() == 0);
  // Truncated, and not a background file at all.
  std::filesystem::resize_file(path, 100);
  CHECK(app::load_background(path, b.model, "openni://").find("not a background file") != std::string::npos);
  { std::ofstream(path) << "hello"; }
  CHECK(app::load_background(path, b.model, "openni://").find("ACTDBG1") != std::string::npos);
  std::filesystem::remove(path);
  CHECK(app::load_background(path, b.model, "openni://").find("no saved background") != std::string::npos);
  CHECK(b.model.known() == 0);

  // Where it goes: the configured path, else the service manager's state directory, else nowhere.
  BackgroundParams p;
  p.path = "/tmp/x.bin";
  CHECK(app::resolve_background_path(p) == "/tmp/x.bin");
  p.path = "none";
  CHECK(app::resolve_background_path(p) == "");
  p.path = "";
  ::setenv("STATE_DIRECTORY", "/var/lib/actiond:/other", 1);
  CHECK(app::resolve_background_path(p) == "/var/lib/actiond/background.bin");
  ::unsetenv("STATE_DIRECTORY");
  CHECK(app::resolve_background_path(p) == "");
}
