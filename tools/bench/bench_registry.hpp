#pragma once
// actiond-bench is one program with a subcommand per area; each area's file registers itself:
//   static actiond::bench::Register reg("rgbd", "read and write .rgbd files", bench_rgbd);
// A subcommand prints human-readable lines and, with --json FILE, writes its figures as JSON.
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace actiond::bench {

using Main = std::function<int(const std::vector<std::string>& args)>;
struct Command {
  std::string help;
  Main main;
};
inline std::map<std::string, Command>& registry() {
  static std::map<std::string, Command> r;
  return r;
}
struct Register {
  Register(const std::string& name, const std::string& help, Main m) { registry()[name] = {help, std::move(m)}; }
};

}  // namespace actiond::bench
