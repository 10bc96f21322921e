// actiond-bench: timings and figures of the stages and the whole pipeline (never in tests).
// Each area's file (tools/bench/*.cpp) registers its subcommand (common/subcommands.hpp).
#include "common/subcommands.hpp"

int main(int argc, char** argv) {
  return actiond::tools::run_subcommands(
      "actiond-bench", "Timings and figures of the stages and the whole pipeline (never in tests).", argc,
      argv);
}
