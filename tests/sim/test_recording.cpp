// Files written by actiond-synth: manifests, .rgbd contents with ground truth and metadata,
// byte-identical output for the same seed, the live SynthSource.
#include "actiond/core/error.hpp"
#include "actiond/io/rgbd_file.hpp"
#include "actiond/sim/recording.hpp"
#include "actiond/sim/synth_source.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <iterator>
#include <string>

using namespace actiond::sim;
namespace fs = std::filesystem;
using Options = std::map<std::string, std::string>;

namespace {
std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
}  // namespace

TEST_CASE("a dataset folder has a manifest whose clips match the files") {
  const fs::path dir = actiond::test::scratch_dir("sim-dataset");
  DatasetOptions o;
  o.actions = "standing,pointing";
  o.actors = 2;
  o.reps = 1;
  o.seed = 3;
  o.out = dir.string();
  o.width = 320, o.height = 240;
  o.preview = true;
  const WriteSummary s = write_dataset(o);
  CHECK(s.clips == 4);
  const nlohmann::json m = nlohmann::json::parse(slurp(dir / "manifest.json"));
  REQUIRE(m["clips"].size() == 4);
  size_t total = 0;
  for (const auto& c : m["clips"]) {
    const std::string path = c["path"];
    CHECK(path.find('/') == std::string::npos);  // relative to the manifest
    const std::string actor = c["actor"];
    CHECK((actor == "a01" || actor == "a02"));
    CHECK(c["rep"] == 1);
    actiond::io::RgbdReader r((dir / path).string());
    CHECK(r.frame_count() == c["frames"].get<size_t>());
    CHECK(r.frame_count() >= 28);  // at least about a second
    const auto meta = nlohmann::json::parse(r.header().metadata_json);
    CHECK(meta["seed"] == 3);
    CHECK(meta["camera"]["height_m"].get<double>() >= 0.95);
    CHECK(meta["camera"]["tilt_deg"].get<double>() <= 31.0);
    CHECK(meta["camera"]["ground_plane_camera"].size() == 4);
    actiond::Frame f;
    REQUIRE(r.next(f));
    REQUIRE(f.truth.people.size() == 1);
    CHECK(f.truth.people[0].action == c["action"].get<std::string>());
    CHECK(f.truth.instance.size() == size_t(320 * 240));
    CHECK(f.depth.unit_m == doctest::Approx(0.001));
    // The true ground plane from the metadata fits the joints of the feet.
    const auto g = meta["camera"]["ground_plane_camera"];
    const Eigen::Vector3f n(g[0].get<float>(), g[1].get<float>(), g[2].get<float>());
    const float ankle = n.dot(f.truth.people[0].joints[AnkleLeft]) + g[3].get<float>();
    CHECK(ankle == doctest::Approx(0.07).epsilon(0.5));
    CHECK(fs::exists(dir / (path.substr(0, path.size() - 5) + ".png")));
    total += r.frame_count();
  }
  CHECK(total == s.frames);
}

TEST_CASE("the same seed writes byte-identical files") {
  const fs::path a = actiond::test::scratch_dir("sim-det-a"), b = actiond::test::scratch_dir("sim-det-b");
  for (const fs::path& d : {a, b}) {
    SceneOptions o;
    o.people = 2;
    o.seconds = 1.0;
    o.seed = 11;
    o.out = (d / "scene.rgbd").string();
    o.width = 320, o.height = 240;
    write_scene(o);
  }
  const std::string fa = slurp(a / "scene.rgbd"), fb = slurp(b / "scene.rgbd");
  CHECK(fa.size() > 10000);
  CHECK(fa == fb);
  CHECK(slurp(a / "manifest.json") == slurp(b / "manifest.json"));
}

TEST_CASE("a scene manifest lists each person's ground-truth segments") {
  const fs::path dir = actiond::test::scratch_dir("sim-scene");
  SceneOptions o;
  o.people = 3;
  o.seconds = 8;
  o.seed = 2;
  o.out = (dir / "s.rgbd").string();
  o.width = 320, o.height = 240;
  const WriteSummary s = write_scene(o);
  const nlohmann::json m = nlohmann::json::parse(slurp(dir / "manifest.json"));
  REQUIRE(m["clips"].size() == 1);
  const auto& c = m["clips"][0];
  CHECK(c["path"] == "s.rgbd");
  CHECK(c["frames"].get<size_t>() == s.frames);
  REQUIRE(c["people"].size() == 3);
  for (const auto& [id, segs] : c["people"].items()) {
    REQUIRE(segs.size() >= 1);
    CHECK(segs[0]["start_frame"] == 0);
    CHECK(segs.back()["end_frame"].get<size_t>() == s.frames);
    for (size_t i = 0; i + 1 < segs.size(); ++i) CHECK(segs[i]["end_frame"] == segs[i + 1]["start_frame"]);
    for (const auto& seg : segs) CHECK(parse_action(seg["action"].get<std::string>()).has_value());
  }
  // A second scene beside it joins the same manifest.
  o.out = (dir / "t.rgbd").string();
  o.seconds = 1;
  write_scene(o);
  CHECK(nlohmann::json::parse(slurp(dir / "manifest.json"))["clips"].size() == 2);
}

TEST_CASE("bad options are named") {
  DatasetOptions o;
  o.out = actiond::test::scratch_dir("sim-bad").string();
  o.actions = "thesis5";
  CHECK_THROWS_WITH(write_dataset(o), doctest::Contains("thesis5"));
  CHECK_THROWS_WITH(intrinsics_for_size("800x600"), doctest::Contains("800x600"));
  CHECK_THROWS_WITH(SynthSource(Options{{"people", "many"}}), doctest::Contains("people"));
  CHECK_THROWS_WITH(SynthSource(Options{{"colour", "red"}}), doctest::Contains("colour"));
}

TEST_CASE("SynthSource renders a live scene, ends after `seconds`, and can run endlessly") {
  SynthSource src({{"people", "2"}, {"seconds", "0.5"}, {"seed", "4"}, {"size", "320x240"}});
  CHECK(src.is_live());
  CHECK(src.intrinsics().width == 320);
  actiond::Frame f;
  int n = 0;
  while (src.next(f) == actiond::io::ReadStatus::Frame) ++n;
  CHECK(n >= 13);
  CHECK(n <= 15);
  SynthSource endless({{"people", "1"}, {"seconds", "0"}, {"size", "320x240"}, {"fps", "1"}});
  for (int i = 0; i < 50; ++i) REQUIRE(endless.next(f) == actiond::io::ReadStatus::Frame);  // 50 s of scene time
  CHECK(f.timestamp_ns > 45'000'000'000LL);
}
