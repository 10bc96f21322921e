#pragma once
// Shared test helpers: paths to the source tree and to ../shared/data, and a way to skip a test
// with a message when a real data set is absent (CI without ../shared must still pass).
#include <doctest/doctest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

namespace actiond::test {

inline std::filesystem::path source_dir() { return ACTIOND_SOURCE_DIR; }
inline std::filesystem::path binary_dir() { return ACTIOND_BINARY_DIR; }
inline std::filesystem::path shared_data(const std::string& rel) {
  return std::filesystem::path(ACTIOND_SHARED_DIR) / "data" / rel;
}
// A fresh scratch directory per call, under the build tree.
inline std::filesystem::path scratch_dir(const std::string& name) {
  auto p = binary_dir() / "test-scratch" / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

// Writes a text fixture file.
inline void write_text(const std::filesystem::path& p, const std::string& s) { std::ofstream(p) << s; }
// Seconds elapsed since t0 on the steady clock.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace actiond::test

// Skips the rest of the current test case, with a message, when a data folder is absent.
#define ACTIOND_REQUIRE_DATA(rel)                                                             \
  do {                                                                                        \
    if (!std::filesystem::exists(actiond::test::shared_data(rel))) {                          \
      MESSAGE("SKIP: " << actiond::test::shared_data(rel).string() << " is absent");          \
      return;                                                                                 \
    }                                                                                         \
  } while (0)
