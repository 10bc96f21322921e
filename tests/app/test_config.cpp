#include "actiond/app/config.hpp"
#include "actiond/app/config_reference.hpp"
#include "actiond/app/daemon.hpp"
#include "actiond/core/error.hpp"
#include "actiond/recognition/action_model.hpp"
#include "recognition/thesis_setting.hpp"
#include "test_support.hpp"

#include <fstream>
#include <sstream>

using namespace actiond;
using namespace actiond::app;

namespace {
std::string read_text(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
std::string load_error(const std::string& text) {
  Config c;
  try {
    make_option_table(c).load_string(text, "test.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("the shipped config file is the dump of the compiled-in defaults") {
  CHECK(read_text(test::source_dir() / "config/actiond.toml") == default_config_text());
}

TEST_CASE("docs/configuration.md is the reference generated from the option table") {
  Config d;
  CHECK(read_text(test::source_dir() / "docs/configuration.md") == config_reference_markdown(make_option_table(d)));
}

TEST_CASE("the shipped config file reads the camera: an installed box never publishes synthetic people") {
  const Config c = load_config((test::source_dir() / "config/actiond.toml").string());
  CHECK(c.general.input == "openni://");
  CHECK(c.general.log_format == "auto");
}

TEST_CASE("the shipped config file loads and changes nothing") {
  Config c = load_config((test::source_dir() / "config/actiond.toml").string());
  Config d;
  CHECK(make_option_table(c).values() == make_option_table(d).values());
}

TEST_CASE("the MSR Action3D setting (config/msr3d.toml) loads and sets what the README measured") {
  Config c = load_config((test::source_dir() / "config/msr3d.toml").string());
  const auto& r = c.recognition;
  CHECK(r.descriptor.features == recognition::Features::dmm);
  CHECK(r.window.pooling == recognition::Pooling::hog);
  CHECK(r.window.pyramid_split == recognition::PyramidSplit::energy);
  CHECK(r.classifier.type == recognition::ClassifierType::kelm);
  CHECK(r.classifier.augment_turn_deg == 15.0);
  CHECK(c.perception.voxel.flow_leaf == doctest::Approx(0.01));
  CHECK(c.tracking.confirm_hits == Config{}.tracking.confirm_hits);  // the rest: defaults
}

namespace {
// The shipped model of a config fits that config.
void check_shipped_model(const Config& c, const std::string& name, recognition::ClassifierType type) {
  const auto model_path = test::source_dir() / "models" / name;
  if (!std::filesystem::exists(model_path)) {
    MESSAGE("SKIP: " << model_path.string() << " is absent");
    return;
  }
  const auto m = recognition::ActionModel::load(model_path.string());
  CHECK_NOTHROW(m.check_fits(c.recognition, model_path.string()));
  CHECK(m.classes.size() == 7);  // the six thesis actions and the transition class
  CHECK(m.class_index(recognition::kTransitionClass) == 6);
  CHECK(m.classifier_params.type == type);
}
}  // namespace

TEST_CASE("the defaults are the continuous DMM setting the README measured, and the default model fits them") {
  const Config c;
  const auto& r = c.recognition;
  CHECK(r.descriptor.features == recognition::Features::dmm);
  CHECK(r.window.length == 12);
  CHECK(r.window.train_sampling == recognition::Sampling::sliding);
  CHECK(r.window.pooling == recognition::Pooling::hog);
  CHECK(r.classifier.type == recognition::ClassifierType::kelm);
  // agree 20, release 25, speed-based locomotion since 2026-12-21 (docs/recognition.md)
  CHECK(r.segmenter.agree_frames == 20);
  CHECK(r.segmenter.release_frames == 25);
  CHECK(r.segmenter.locomotion_cue == recognition::LocomotionCue::speed);
  CHECK(r.segmenter.label_time == recognition::LabelTime::window);
  CHECK(r.segmenter.start_from == recognition::StartFrom::gap);
  CHECK(c.general.model.empty());  // the default model: models/scenes-dmm.model (test_model_locator)
  check_shipped_model(c, "scenes-dmm.model", recognition::ClassifierType::kelm);
}

TEST_CASE("the thesis's flow setting (config/thesis6.toml) loads, and its shipped model fits it") {
  const Config c = load_config((test::source_dir() / "config/thesis6.toml").string());
  const auto& r = c.recognition;
  CHECK(r.descriptor.features == recognition::Features::mean);
  CHECK(r.descriptor.nx * r.descriptor.ny * r.descriptor.nz == 36);
  CHECK(r.window.length == 10);
  CHECK(r.window.pooling == recognition::Pooling::concat);
  CHECK(r.classifier.type == recognition::ClassifierType::knn);
  CHECK(r.segmenter.agree_frames == 16);
  CHECK(r.segmenter.start_from == recognition::StartFrom::run);
  CHECK(c.perception.voxel.flow_leaf == Config{}.perception.voxel.flow_leaf);  // the rest: defaults
  CHECK(r.descriptor == test::thesis_descriptor());  // what the recognition tests call the thesis setting
  CHECK(r.window == test::thesis_window());
  CHECK(c.general.model == "thesis6.model");  // the shipped model, found by name
  check_shipped_model(c, "thesis6.model", recognition::ClassifierType::knn);
}

TEST_CASE("the demo (config/demo.toml) recognises with the defaults and serves on loopback") {
  const Config demo = load_config((test::source_dir() / "config/demo.toml").string());
  const Config d;
  CHECK(demo.general.model == d.general.model);
  CHECK(demo.recognition.descriptor == d.recognition.descriptor);
  CHECK(demo.recognition.window == d.recognition.window);
  CHECK(demo.service.listen == "127.0.0.1:8080");
  CHECK(demo.general.input == "build/demo/scene.rgbd");  // its own input: tools/demo's recording
}

TEST_CASE("a file may set a subset; the rest keep their defaults") {
  Config c;
  make_option_table(c).load_string("input = \"tum:/x\"\n[source]\nfps = 15\n", "t");
  CHECK(c.general.input == "tum:/x");
  CHECK(c.source.fps == 15);
  CHECK(c.source.width == 640);
}

TEST_CASE("a command-line override SECTION.KEY=VALUE: numbers and booleans as TOML, bare words as strings") {
  Config c;
  auto t = make_option_table(c);
  t.load_override("source.fps=15");
  t.load_override("recognition.classifier.type=lda");
  t.load_override("recognition.descriptor.occupancy=false");
  CHECK(c.source.fps == 15);
  CHECK(c.recognition.classifier.type == recognition::ClassifierType::lda);
  CHECK_FALSE(c.recognition.descriptor.occupancy);
  CHECK_THROWS_WITH_AS(t.load_override("fps15"), doctest::Contains("expected SECTION.KEY=VALUE (or KEY=VALUE for a top-level key)"), InputError);
  CHECK_THROWS_WITH_AS(t.load_override("recognition.classifier.type=sneeze"), doctest::Contains("--set"), InputError);
}

TEST_CASE("unknown keys, wrong types and out-of-range values name file, line and key") {
  CHECK(load_error("[source]\nfps = 15\nfsp = 3\n") == "invalid configuration:\n  test.toml:3: source.fsp: unknown option");
  CHECK(load_error("[source]\nfps = \"30\"\n").find("test.toml:2: source.fps: expected an integer, got a string") != std::string::npos);
  CHECK(load_error("[source]\nfps = 1000\n").find("test.toml:2: source.fps: 1000 is out of range [1, 120]") != std::string::npos);
  CHECK(load_error("[sorce]\nfps = 1\n").find("test.toml:1: sorce: unknown") != std::string::npos);
  CHECK(load_error("log_level = \"loud\"\n").find("'loud' is not one of trace") != std::string::npos);
  // A recognition choice is an enum in the code and its name in the file.
  CHECK(load_error("[recognition.classifier]\ntype = \"sneeze\"\n") ==
        "invalid configuration:\n  test.toml:2: recognition.classifier.type: 'sneeze' is not one of nn, knn, gmm, lda, "
        "crc, svm, kelm");
  CHECK(load_error("[recognition.window]\npooling = 3\n").find("recognition.window.pooling: expected a string, got an integer") !=
        std::string::npos);
  CHECK(load_error("[source\n").find("test.toml:1:") != std::string::npos);
}

TEST_CASE("every problem is reported at once") {
  std::string e = load_error("[source]\nfps = 0\nwidth = 1\n");
  CHECK(e.find("source.fps") != std::string::npos);
  CHECK(e.find("source.width") != std::string::npos);
}

TEST_CASE("a missing file is a clear error") {
  CHECK_THROWS_WITH_AS(load_config("/nonexistent/actiond.toml"),
                       doctest::Contains("/nonexistent/actiond.toml"), InputError);
}

TEST_CASE("the daemon's configuration: the file, then --set in order, then --input, --model and --log-level") {
  RunOptions run;
  run.config_path = (test::source_dir() / "config/thesis6.toml").string();
  run.overrides = {"recognition.segmenter.agree_frames=20", "recognition.segmenter.agree_frames=18",
                   "service.listen=\"127.0.0.1:9000\""};
  run.input = "synth:people=3,seconds=60";
  run.log_level = "debug";
  const Config c = effective_config(run);
  CHECK(c.recognition.descriptor.features == recognition::Features::mean);  // from the file
  CHECK(c.recognition.segmenter.agree_frames == 18);   // the last --set wins
  CHECK(c.service.listen == "127.0.0.1:9000");
  CHECK(c.general.input == "synth:people=3,seconds=60");
  CHECK(c.general.model == "thesis6.model");  // not overridden
  CHECK(c.general.log_level == "debug");
  // The same options give the same configuration again (what a SIGHUP reload compares).
  CHECK(make_option_table(const_cast<Config&>(c)).values() == [&] {
    Config again = effective_config(run);
    return make_option_table(again).values();
  }());
  // A bad override names itself.
  run.overrides.push_back("recognition.segmenter.agree_frame=3");
  CHECK_THROWS_WITH_AS(effective_config(run), doctest::Contains("agree_frame"), InputError);
  run.overrides.pop_back();
  run.log_level = "loud";
  CHECK_THROWS_WITH_AS(effective_config(run), doctest::Contains("loud"), InputError);
}
