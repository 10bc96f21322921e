#pragma once
// A tool with subcommands (actiond-eval, actiond-bench): each subcommand's file registers itself
// with a setup function that declares its options on its CLI11 subcommand and returns the runner,
// which reads the parsed values:
//   static actiond::tools::Register reg("flow", "the 3D flow against the truth", setup_flow);
// (options_then below makes the usual setup from an options function and a run function).
#include "common/cli.hpp"

#include <cstdio>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <string>

namespace actiond::tools {

using Runner = std::function<int()>;
using Setup = std::function<Runner(CLI::App& sub)>;
struct Subcommand {
  std::string help;
  Setup setup;
};
inline std::map<std::string, Subcommand>& subcommands() {
  static std::map<std::string, Subcommand> r;
  return r;
}
struct Register {
  Register(const std::string& name, const std::string& help, Setup s) { subcommands()[name] = {help, std::move(s)}; }
};

// The usual setup: `add` declares the options into an Args of the subcommand's own, which `run`
// reads once the command line is parsed:
//   static Register reg("rgbd", "...", options_then(add_rgbd_options, bench_rgbd));
template <class Args>
Setup options_then(void (*add)(CLI::App&, Args&), int (*run)(const Args&)) {
  return [add, run](CLI::App& sub) -> Runner {
    auto args = std::make_shared<Args>();
    add(sub, *args);
    return [args, run] { return run(*args); };
  };
}

// The main of a tool made of registered subcommands: parses, then runs the chosen one. An
// exception from a runner is the tool's error (exit 1), printed as "TOOL SUB: what".
inline int run_subcommands(const std::string& tool, const std::string& about, int argc, char** argv) {
  CLI::App app{about, tool};
  app.require_subcommand(1);
  std::map<const CLI::App*, std::pair<std::string, Runner>> runners;
  for (auto& [name, cmd] : subcommands()) {
    CLI::App* sub = app.add_subcommand(name, cmd.help);
    runners[sub] = {name, cmd.setup(*sub)};
  }
  if (auto code = parse_args(app, argc, argv)) return *code;
  const auto& [name, run] = runners.at(app.get_subcommands().front());
  try {
    return run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s %s: %s\n", tool.c_str(), name.c_str(), e.what());
    return 1;
  }
}

}  // namespace actiond::tools
