// actiond: the daemon's entry point. Everything it does lives in the app module.
#include "actiond/app/daemon_main.hpp"

int main(int argc, char** argv) { return actiond::app::daemon_main(argc, argv); }
