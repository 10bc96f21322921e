// actiond-bench: timings and figures of the stages and the whole pipeline (never in tests).
#include "bench/bench_registry.hpp"

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  auto& reg = actiond::bench::registry();
  if (argc < 2 || std::string(argv[1]) == "--help") {
    std::printf("usage: actiond-bench COMMAND [options]\n\ncommands:\n");
    for (auto& [name, cmd] : reg) std::printf("  %-12s %s\n", name.c_str(), cmd.help.c_str());
    return argc < 2 ? 2 : 0;
  }
  auto it = reg.find(argv[1]);
  if (it == reg.end()) {
    std::fprintf(stderr, "actiond-bench: unknown command '%s' (see --help)\n", argv[1]);
    return 2;
  }
  try {
    return it->second.main(std::vector<std::string>(argv + 2, argv + argc));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "actiond-bench %s: %s\n", argv[1], e.what());
    return 1;
  }
}
