// What the four tools (dem-sim, dem-analyze, dem-replay, dem-bench) share: the version they
// report with --version and the log records as run.program_version, and the conventions of
// their command lines. Here because events/ is the one library every tool links.
#pragma once
#include <CLI/CLI.hpp>
#include <iostream>
#include <string>

namespace dem {

// "0.1.0 (abc123def456)": the project version and the commit built (-dirty: with changes not
// committed). Generated at build time by cmake/version.cmake.
const char* program_version();

namespace cli {

// Adds --version and parses. Returns -1 to go on, or the status to exit with: 0 after --help
// or --version, 2 for every usage error (an unknown option, a missing argument, a value out of
// range), with CLI11's message and a pointer to --help.
inline int parse(CLI::App& app, int argc, char** argv) {
  app.set_version_flag("--version", std::string(app.get_name()) + " " + program_version(),
                       "print the version and the commit it was built from");
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << app.get_name() << ": " << e.what() << " (see " << app.get_name() << " --help)\n";
    return 2;
  }
  return -1;
}

}  // namespace cli
}  // namespace dem
