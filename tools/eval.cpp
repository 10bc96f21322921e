// actiond-eval: the measurements of the method against labelled data and synthetic truth. Each
// subcommand's file (tools/eval/*.cpp) registers it (common/subcommands.hpp):
//   clips       action recognition on labelled clips: leave-one-actor-out, or a train/test split
//   continuous  action segments and frame labels on scenes with per-frame truth
//   track       people detection and tracking (CLEAR MOT, IDF1)
//   flow        the 3D flow against the true scene flow
//   cues        the global-cues recogniser's frame accuracy per class
//   falls       fall detection (falling segments and person_down)
#include "common/subcommands.hpp"

#include <cstdio>
#include <string>
#include <vector>

namespace {

// `actiond-eval --protocol P ...`, the form before the subcommands, still runs (as the subcommand
// it became, with a line on stderr): command lines of it are in scripts and in recorded results.
// Returns argv with `--protocol P` replaced by the subcommand in front; argv itself when there is
// no --protocol, and an empty vector when P is not a protocol.
std::vector<char*> from_protocol(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  for (size_t i = 1; i < args.size(); ++i) {
    const std::string a = args[i];
    const bool joined = a.starts_with("--protocol=");
    if (a != "--protocol" && !joined) continue;
    if (!joined && i + 1 == args.size()) return {};
    const std::string p = joined ? a.substr(11) : std::string(args[i + 1]);
    args.erase(args.begin() + long(i), args.begin() + long(i) + (joined ? 1 : 2));
    const char* sub = p == "loao" || p == "split" ? "clips" : p == "continuous" ? "continuous" : nullptr;
    if (!sub) return {};
    std::fprintf(stderr, "actiond-eval: --protocol %s is deprecated, use 'actiond-eval %s'%s\n", p.c_str(), sub,
                 p == "split" ? " (with --test)" : "");
    args.insert(args.begin() + 1, const_cast<char*>(sub));  // CLI11 only reads argv
    return args;
  }
  return args;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args = from_protocol(argc, argv);
  if (args.empty()) {
    std::fprintf(stderr, "actiond-eval: --protocol: expected loao, split or continuous\n");
    return 2;
  }
  return actiond::tools::run_subcommands(
      "actiond-eval", "The measurements of the method against labelled data and synthetic truth.", int(args.size()),
      args.data());
}
