#pragma once
// How the daemon's stderr lines look (log.cpp). text: "TIME LEVEL [module] message", for a
// terminal or a file. journal: "<P>[module] message", P the syslog priority (sd-daemon(3): <3>
// error, <4> warning, <6> info, <7> debug), which journald reads off each line of a service's
// stderr, so that `journalctl -p warning -u actiond` selects by level (journald adds the time).
// auto: journal when stderr is the journal's stream (systemd sets JOURNAL_STREAM to its
// device:inode), text otherwise.
#include <spdlog/common.h>

#include <string>

namespace actiond::log {

// "auto", "text" or "journal"; applies to every logger, now and later. Throws InputError on
// another name.
void set_format(const std::string& format);
// Whether stderr is connected to the journal, by JOURNAL_STREAM (what "auto" picks).
bool stderr_is_journal();
// The "<P>" prefix of a line at `level` in the current format ("" in text): for the few lines
// written to stderr without a logger (the daemon's fatal errors).
std::string line_prefix(spdlog::level::level_enum level);

}  // namespace actiond::log
