#include "actiond/core/log.hpp"
#include "actiond/core/log_format.hpp"

#include "actiond/core/error.hpp"

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>

namespace actiond::log {
namespace {
std::mutex g_mutex;
spdlog::level::level_enum g_level = spdlog::level::info;
int g_journal = -1;  // -1: not decided yet (auto, on first use)

const char* priority_of(spdlog::level::level_enum level) {
  switch (level) {
    case spdlog::level::critical: return "<2>";
    case spdlog::level::err: return "<3>";
    case spdlog::level::warn: return "<4>";
    case spdlog::level::info: return "<6>";
    default: return "<7>";  // debug, trace
  }
}

// %* in the journal pattern: the line's priority prefix.
class JournalPriority : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&, spdlog::memory_buf_t& dest) override {
    const char* p = priority_of(msg.level);
    dest.append(p, p + 3);
  }
  std::unique_ptr<custom_flag_formatter> clone() const override { return std::make_unique<JournalPriority>(); }
};

bool journal_locked() {
  if (g_journal < 0) g_journal = stderr_is_journal() ? 1 : 0;
  return g_journal == 1;
}

std::unique_ptr<spdlog::formatter> make_formatter(bool journal) {
  auto f = std::make_unique<spdlog::pattern_formatter>();
  if (journal)
    f->add_flag<JournalPriority>('*').set_pattern("%*[%n] %v");
  else
    f->set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ [%n] %v");
  return f;
}
}  // namespace

std::shared_ptr<spdlog::logger> get(const std::string& module) {
  std::lock_guard lock(g_mutex);
  if (auto existing = spdlog::get(module)) return existing;
  auto logger = spdlog::stderr_color_mt(module);
  logger->set_level(g_level);
  logger->set_formatter(make_formatter(journal_locked()));
  return logger;
}

void set_level(const std::string& level) {
  auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off")
    throw InputError("unknown log level '" + level + "' (expected trace, debug, info, warn, error or off)");
  std::lock_guard lock(g_mutex);
  g_level = lvl;
  spdlog::apply_all([&](std::shared_ptr<spdlog::logger> l) { l->set_level(lvl); });
}

bool stderr_is_journal() {
  const char* stream = std::getenv("JOURNAL_STREAM");
  if (!stream) return false;
  unsigned long long dev = 0, ino = 0;
  if (std::sscanf(stream, "%llu:%llu", &dev, &ino) != 2) return false;
  struct stat st {};
  if (fstat(STDERR_FILENO, &st) != 0) return false;
  // Only while stderr is still that stream: a child whose stderr was redirected to a file keeps
  // the variable but not the stream (sd-daemon(3)'s advice).
  return st.st_dev == dev && st.st_ino == ino;
}

void set_format(const std::string& format) {
  bool journal;
  if (format == "journal") journal = true;
  else if (format == "text") journal = false;
  else if (format == "auto") journal = stderr_is_journal();
  else throw InputError("unknown log format '" + format + "' (expected auto, text or journal)");
  std::lock_guard lock(g_mutex);
  g_journal = journal ? 1 : 0;
  spdlog::apply_all([&](std::shared_ptr<spdlog::logger> l) { l->set_formatter(make_formatter(journal)); });
}

std::string line_prefix(spdlog::level::level_enum level) {
  std::lock_guard lock(g_mutex);
  return journal_locked() ? priority_of(level) : "";
}

}  // namespace actiond::log
