#pragma once

namespace actiond::app {

// Parses the command line and runs the daemon; returns the process exit code.
int daemon_main(int argc, char** argv);

}  // namespace actiond::app
