// journald priority prefixes on stderr (log.hpp): what `journalctl -p warning` filters on.
#include "actiond/core/error.hpp"
#include "actiond/core/log.hpp"
#include "actiond/core/log_format.hpp"
#include "test_support.hpp"

#include <sys/stat.h>
#include <fcntl.h>
#include <unistd.h>

#include <cstdlib>
#include <sstream>

using namespace actiond;

namespace {
// Runs `body` with stderr (fd 2) going to `file`; returns what was written.
template <class F>
std::string capture_stderr(const std::filesystem::path& file, F body) {
  std::fflush(stderr);
  const int saved = dup(STDERR_FILENO);
  const int fd = open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  dup2(fd, STDERR_FILENO);
  close(fd);
  body();
  std::fflush(stderr);
  dup2(saved, STDERR_FILENO);
  close(saved);
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

TEST_CASE("log: the journal format prefixes each line with its syslog priority, the text format does not") {
  const auto dir = test::scratch_dir("log-format");
  auto logger = log::get("logtest");
  log::set_format("journal");
  const std::string journal = capture_stderr(dir / "journal.txt", [&] {
    logger->warn("camera lost");
    logger->error("cannot open");
    logger->info("model loaded");
    logger->flush();
  });
  CHECK(journal == "<4>[logtest] camera lost\n<3>[logtest] cannot open\n<6>[logtest] model loaded\n");
  CHECK(log::line_prefix(spdlog::level::err) == "<3>");
  log::set_format("text");
  const std::string text = capture_stderr(dir / "text.txt", [&] {
    logger->warn("camera lost");
    logger->flush();
  });
  CHECK(text.find("warning [logtest] camera lost\n") != std::string::npos);
  CHECK(text.front() != '<');
  CHECK(log::line_prefix(spdlog::level::err).empty());
  CHECK_THROWS_WITH_AS(log::set_format("syslog"), doctest::Contains("unknown log format 'syslog'"), InputError);
}

TEST_CASE("log: auto picks the journal format only while stderr is the stream JOURNAL_STREAM names") {
  const auto dir = test::scratch_dir("log-auto");
  std::string lines;
  const std::string out = capture_stderr(dir / "err.txt", [&] {
    struct stat st {};
    fstat(STDERR_FILENO, &st);
    const std::string mine = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
    setenv("JOURNAL_STREAM", mine.c_str(), 1);
    CHECK(log::stderr_is_journal());
    log::set_format("auto");
    log::get("logtest")->warn("under systemd");
    log::get("logtest")->flush();
    setenv("JOURNAL_STREAM", (std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino + 1)).c_str(), 1);
    CHECK_FALSE(log::stderr_is_journal());  // stderr redirected elsewhere: not the journal
    setenv("JOURNAL_STREAM", "garbage", 1);
    CHECK_FALSE(log::stderr_is_journal());
    unsetenv("JOURNAL_STREAM");
    CHECK_FALSE(log::stderr_is_journal());
    log::set_format("auto");
    log::get("logtest")->warn("on a terminal");
    log::get("logtest")->flush();
  });
  CHECK(out.starts_with("<4>[logtest] under systemd\n"));
  CHECK(out.find("warning [logtest] on a terminal") != std::string::npos);
  log::set_format("text");
}
