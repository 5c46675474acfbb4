// softlab: one executable, one subcommand per job. Exit codes: 0 success,
// 1 bad input or a failed run, 2 wrong usage. Errors are one line on stderr:
// "softlab: error: <file:line: what is wrong>".

#include <CLI/CLI.hpp>
#include <iostream>
#include <map>

#include "commands.h"
#include "softlab/core/error.h"

#ifndef SOFTLAB_VERSION
#define SOFTLAB_VERSION "unknown"
#endif

int main(int argc, char** argv) {
  CLI::App app{"softlab: soft-robot material calibration and sim-to-real validation"};
  app.set_version_flag("--version", std::string("softlab ") + SOFTLAB_VERSION);
  app.require_subcommand(1);
  std::map<const CLI::App*, softlab::CommandRunner> runners;
  for (auto add : {softlab::AddCaterpillarCommand, softlab::AddMeshCommand, softlab::AddCalibrateCommand, softlab::AddStretchCommand, softlab::AddSweepCommand,
                   softlab::AddEvolveCommand, softlab::AddReplayCommand, softlab::AddPeriodSweepCommand, softlab::AddMocapCommand,
                   softlab::AddValidateCommand,
                   softlab::AddDemoCommand}) {
    const size_t before = app.get_subcommands({}).size();
    softlab::CommandRunner runner = add(&app);
    runners[app.get_subcommands({}).at(before)] = runner;
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "softlab: error: " << e.what() << " (see softlab --help)\n";
    return 2;
  }

  try {
    for (const CLI::App* command : app.get_subcommands()) return runners.at(command)();
  } catch (const softlab::UsageError& e) {
    std::cerr << "softlab: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "softlab: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
