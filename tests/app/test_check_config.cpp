// --check-config runs every check of a start (issue #24 row 6): each of these configurations was
// once called valid, and the daemon then refused it.
#include "actiond/app/config.hpp"
#include "actiond/app/daemon.hpp"
#include "test_support.hpp"

#include <doctest/doctest.h>

#include <sys/stat.h>

#include <fstream>

using namespace actiond;

namespace {

app::Config valid() {
  app::Config c;
  c.general.input = "synth:people=1";
  c.service.listen = "127.0.0.1:8080";
  return c;
}

std::string problems(const app::Config& c) {
  std::string all;
  for (auto& p : app::check_startup(c)) all += p + "\n";
  return all;
}

}  // namespace

TEST_CASE("check_startup: a good configuration passes") { CHECK(problems(valid()) == ""); }

TEST_CASE("check_startup: what the daemon refuses at start is refused here, named") {
  const auto dir = test::scratch_dir("check_config");
  auto refused = [&](app::Config c, const std::string& needle) {
    const std::string p = problems(c);
    INFO("problems: " << p);
    CHECK(p.find(needle) != std::string::npos);
  };
  app::Config c = valid();
  c.service.listen = "127.0.0.1:70000";
  refused(c, "70000");
  c = valid();
  c.service.listen = "localhost";
  refused(c, "localhost");
  c = valid();
  c.general.input = "";
  refused(c, "empty");
  c = valid();
  c.general.input = "synth:people=abc";
  refused(c, "people");
  c = valid();
  c.general.input = (dir / "missing.rgbd").string();
  refused(c, "missing.rgbd");
  c = valid();
  c.general.model = (dir / "missing.model").string();
  refused(c, "missing.model");
  {
    std::ofstream(dir / "garbage.model") << "not a model";
  }
  c = valid();
  c.general.model = (dir / "garbage.model").string();
  refused(c, "garbage.model");
  c = valid();
  c.service.token_file = (dir / "no-token").string();
  refused(c, "no-token");
  {
    std::ofstream(dir / "open-token") << "abc\n";
    std::ofstream(dir / "empty-token") << "\n";
  }
  ::chmod((dir / "open-token").c_str(), 0644);
  ::chmod((dir / "empty-token").c_str(), 0600);
  c.service.token_file = (dir / "open-token").string();
  refused(c, "0644");
  c.service.token_file = (dir / "empty-token").string();
  refused(c, "empty");
  c = valid();
  service::WebhookParams w;
  w.name = "a";
  w.url = "http://127.0.0.1:9/x";
  w.secret = "whsec_!!!";
  c.service.webhooks = {w};
  refused(c, "secret");
  w.secret = "";
  c.service.webhooks = {w, w};
  refused(c, "two endpoints");
  w.actions = {"fallling"};
  c.service.webhooks = {w};
  refused(c, "fallling");
  w.actions = {"pointing"};  // a class of the default model
  c.service.webhooks = {w};
  CHECK(problems(c) == "");
}
