#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <map>

#include "commands.h"
#include "softlab/core/error.h"

#ifndef SOFTLAB_VERSION
#define SOFTLAB_VERSION "unknown"
#endif

namespace softlab {

int RunSoftlab(const std::vector<std::string>& args) {
  CLI::App app{"softlab: soft-robot material calibration and sim-to-real validation"};
  app.set_version_flag("--version", std::string("softlab ") + SOFTLAB_VERSION);
  app.require_subcommand(1);
  std::map<const CLI::App*, CommandRunner> runners;
  for (auto add : {AddCaterpillarCommand, AddCaterpillarWaveCommand, AddMeshCommand, AddCalibrateCommand,
                   AddStretchCommand, AddSweepCommand, AddEvolveCommand, AddReplayCommand, AddPeriodSweepCommand, AddMocapCommand, AddValidateCommand, AddIdentifyCommand,
                   AddSynthesizeCommand, AddCompareRunsCommand, AddReduceCommand, AddDemoCommand}) {
    const size_t before = app.get_subcommands({}).size();
    CommandRunner runner = add(&app);
    runners[app.get_subcommands({}).at(before)] = runner;
  }

  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  try {
    app.parse(reversed);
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
  } catch (const UsageError& e) {
    std::cerr << "softlab: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "softlab: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace softlab
