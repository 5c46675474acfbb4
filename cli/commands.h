#pragma once
// The subcommands of `softlab`. Each Add* registers a command and its flags on
// the app and returns a function that runs it; the function returns the exit
// code and throws softlab errors, which main() turns into one line on stderr.

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace softlab {

using CommandRunner = std::function<int()>;

/// One line of a comma-separated table file (trials.csv): its number and cells.
struct TableRow {
  int line;
  std::vector<std::string> cells;
};
/// The non-empty lines of a table file (a trailing CR dropped), the header included.
std::vector<TableRow> ReadTableRows(const std::string& path);
/// A file named in the table at `table_path`: relative to its folder unless absolute.
std::string BesideTable(const std::string& table_path, const std::string& file);

/// What the stand-in robot of `softlab synthesize mocap` differs in by
/// default from the model it is given (its --friction-scale, --force-scale
/// and --stiffness-scale): the demo's "real" robot.
constexpr double kStandInFrictionScale = 0.6;
constexpr double kStandInForceScale = 0.8;
constexpr double kStandInStiffnessScale = 1.3;

struct MocapData;  // validate/mocap.h
/// ReadMocapFile, with what its reader accepted but warned about printed on
/// stderr ("softlab: warning: PATH: ..."); mocap and validate read logs so.
MocapData ReadMocapLog(const std::string& path);

CommandRunner AddStretchCommand(CLI::App* app);
CommandRunner AddSweepCommand(CLI::App* app);
CommandRunner AddMeshCommand(CLI::App* app);
CommandRunner AddCalibrateCommand(CLI::App* app);
CommandRunner AddDemoCommand(CLI::App* app);
CommandRunner AddEvolveCommand(CLI::App* app);
CommandRunner AddReplayCommand(CLI::App* app);
CommandRunner AddPeriodSweepCommand(CLI::App* app);
CommandRunner AddMocapCommand(CLI::App* app);
CommandRunner AddValidateCommand(CLI::App* app);
CommandRunner AddIdentifyCommand(CLI::App* app);
CommandRunner AddCaterpillarCommand(CLI::App* app);
CommandRunner AddCaterpillarWaveCommand(CLI::App* app);
CommandRunner AddSynthesizeCommand(CLI::App* app);
CommandRunner AddCompareRunsCommand(CLI::App* app);
CommandRunner AddReduceCommand(CLI::App* app);

/// Parses `args` (without the program name) and runs the command: the exit
/// code, with errors printed as one line on stderr.
int RunSoftlab(const std::vector<std::string>& args);

}  // namespace softlab
