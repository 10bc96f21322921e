#pragma once
// Measuring helpers shared by the actiond-bench subcommands.
#include <sys/types.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <vector>

namespace actiond::bench {

// Reads a daemon's stderr until it closes: the API port from its "serving on ... (port N"
// line and the last 4 KiB of the log, written under out.mu (out has mu, port and log_tail).
template <class Out>
void read_daemon_stderr(int fd, Out& out) {
  std::string buf;
  char tmp[8192];
  for (ssize_t n; (n = ::read(fd, tmp, sizeof tmp)) > 0;) {
    buf.append(tmp, size_t(n));
    std::lock_guard l(out.mu);
    if (!out.port) {
      const size_t at = buf.find("serving on ");
      const size_t p = at == std::string::npos ? at : buf.find("(port ", at);
      if (p != std::string::npos) out.port = std::atoi(buf.c_str() + p + 6);
    }
    out.log_tail = buf.substr(buf.size() > 4096 ? buf.size() - 4096 : 0);
    if (buf.size() > 65536) buf.erase(0, buf.size() - 8192);
  }
  ::close(fd);
}

// The value of an unlabelled sample in a Prometheus text page: `name VALUE`, or
// `name{name="cam-00"} VALUE` (the daemon puts its camera's name on every sample); -1 if absent.
inline double prometheus_sample(const std::string& page, const std::string& name) {
  for (size_t at = page.find("\n" + name); at != std::string::npos; at = page.find("\n" + name, at + 1)) {
    size_t v = at + 1 + name.size();
    if (v < page.size() && page[v] == '{') {
      v = page.find('}', v);
      if (v == std::string::npos) break;
      ++v;
    } else if (v >= page.size() || page[v] != ' ') {
      continue;
    }
    return std::atof(page.c_str() + v);
  }
  return -1;
}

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

// Peak resident memory (VmHWM, kB) of a process, this one by default; 0 when unknown.
inline long vm_hwm_kb(pid_t pid = 0) {
  std::string path = "/proc/self/status";
  if (pid) path = "/proc/" + std::to_string(long(pid)) + "/status";
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6);
  return 0;
}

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
