#pragma once
// Measuring helpers shared by the actiond-bench subcommands.
#include <sys/types.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace actiond::bench {

// CPU time of the calling thread: on a shared machine wall time includes other processes' turns.
inline double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

inline double wall_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The q-quantile (0..1) of `v`, nearest rank; 0 for no values.
inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5))];
}

// A "Field:   N kB" line of /proc/PID/status (this process when pid is 0), in kB; 0 if absent.
inline long proc_status_kb(pid_t pid, const char* field) {
  std::ifstream f(pid ? "/proc/" + std::to_string(long(pid)) + "/status" : std::string("/proc/self/status"));
  const std::string key = std::string(field) + ":";
  for (std::string line; std::getline(f, line);)
    if (line.rfind(key, 0) == 0) return std::atol(line.c_str() + key.size());
  return 0;
}
inline long vm_hwm_kb(pid_t pid = 0) { return proc_status_kb(pid, "VmHWM"); }  // peak resident
inline long vm_rss_kb(pid_t pid = 0) { return proc_status_kb(pid, "VmRSS"); }  // resident now

// The real data sets (../shared/data, with its README.md): `given`, else $ACTIOND_DATA, else
// beside the source tree seen from the working directory (the repository root or a build
// folder in it) or from this executable's folder; "" when none is found.
inline std::string find_shared_data(const std::string& given = "") {
  namespace fs = std::filesystem;
  std::vector<fs::path> c;
  if (!given.empty()) c.push_back(given);
  if (const char* env = std::getenv("ACTIOND_DATA")) c.push_back(env);
  for (const char* rel : {"../shared/data", "../../shared/data", "/work/shared/data"}) c.push_back(rel);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec).parent_path();
  if (!ec) c.push_back(exe / "../../shared/data"), c.push_back(exe / "../shared/data");
  for (const auto& d : c)
    if (fs::exists(d / "README.md")) return d.lexically_normal().string();
  return "";
}

}  // namespace actiond::bench
