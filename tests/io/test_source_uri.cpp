#include "actiond/core/error.hpp"
#include "actiond/io/source_uri.hpp"
#include "test_support.hpp"

using namespace actiond;
using io::parse_source_uri;

TEST_CASE("source URIs pick their scheme") {
  CHECK(parse_source_uri("openni://").scheme == "openni");
  CHECK(parse_source_uri("openni://").target.empty());
  CHECK(parse_source_uri("openni://1d27/0601@2/5").target == "1d27/0601@2/5");
  CHECK(parse_source_uri("openni://Dummy").target == "Dummy");
  CHECK(parse_source_uri("rec/a.oni").scheme == "oni");
  CHECK(parse_source_uri("rec/a.rgbd").scheme == "rgbd");
  CHECK(parse_source_uri("desk.pcd").scheme == "pcd");
  CHECK(parse_source_uri("tum:/data/fr1").target == "/data/fr1");
  CHECK(parse_source_uri("seq:/data/turning").scheme == "seq");
  auto s = parse_source_uri("synth:people=3,seconds=60,seed=1");
  CHECK(s.scheme == "synth");
  CHECK(s.options.at("people") == "3");
  CHECK(s.options.at("seed") == "1");
  auto q = parse_source_uri("a.rgbd?loop=1&x=y");
  CHECK(q.target == "a.rgbd");
  CHECK(q.options.at("x") == "y");
}

TEST_CASE("bad source URIs name what was expected") {
  CHECK_THROWS_WITH_AS(parse_source_uri(""), "source URI is empty", InputError);
  CHECK_THROWS_WITH_AS(parse_source_uri("video.mp4"), doctest::Contains("expected openni://"), InputError);
  CHECK_THROWS_WITH_AS(parse_source_uri("tum:"), doctest::Contains("no path given"), InputError);
  CHECK_THROWS_WITH_AS(parse_source_uri("synth:people"), doctest::Contains("'people' is not key=value"), InputError);
}

TEST_CASE("open_source reports a missing recording by name") {
  io::SourceOptions o;
  CHECK_THROWS_WITH_AS(io::open_source(parse_source_uri("/nonexistent/x.rgbd"), o),
                       doctest::Contains("/nonexistent/x.rgbd"), InputError);
}
