// softlab mocap info|export: what a motion-capture file holds, and its
// trajectories as plain CSV in metres.

#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/validate/mocap_files.h"

namespace softlab {

MocapData ReadMocapLog(const std::string& path) {
  MocapData data = ReadMocapFile(path);
  for (const std::string& warning : data.warnings) std::cerr << "softlab: warning: " << path << ": " << warning << "\n";
  return data;
}

CommandRunner AddMocapCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand("mocap", "Inspect or convert motion-capture logs (C3D, Vicon Nexus CSV, trace.csv)");
  command->require_subcommand(1);
  CLI::App* info = command->add_subcommand("info", "Rate, frames, markers, units, processor and gaps per marker");
  CLI::App* export_ = command->add_subcommand(
      "export", "Trajectories as CSV: frame,time_s,<label>_x,<label>_y,<label>_z,... in metres, gaps empty");
  struct Args {
    std::string input;
    bool json{false};
    std::string output;
  };
  auto args = std::make_shared<Args>();
  info->add_option("log", args->input, "LOG.c3d or LOG.csv")->required();
  info->add_flag("--json", args->json, "print JSON instead of text");
  export_->add_option("log", args->input, "LOG.c3d or LOG.csv")->required();
  export_->add_option("-o,--output", args->output, "OUT.csv")->required();

  return [args, export_]() {
    if (export_->parsed()) CheckWritable(args->output);
    const MocapData data = ReadMocapLog(args->input);
    if (export_->parsed()) {
      WriteFileAtomic(args->output, MocapCsv(data));
      std::cout << "mocap export: " << data.num_frames() << " frames of " << data.num_markers() << " markers -> "
                << args->output << "\n";
      return 0;
    }
    nlohmann::ordered_json markers = nlohmann::ordered_json::array();
    for (int m = 0; m < data.num_markers(); ++m) {
      markers.push_back({{"label", data.labels[m]},
                         {"description", m < static_cast<int>(data.descriptions.size()) ? data.descriptions[m] : ""},
                         {"units", data.units[m]},
                         {"gaps", data.CountGaps(m)}});
    }
    const nlohmann::ordered_json json = {{"file", args->input},
                                         {"format", data.format},
                                         {"processor", data.processor.empty() ? nullptr : nlohmann::ordered_json(data.processor)},
                                         {"data", data.format == "c3d" ? (data.floating_point ? "float" : "integer") : "text"},
                                         {"rate_hz", data.rate_hz},
                                         {"frames", data.num_frames()},
                                         {"frames_promised", data.promised_frames >= 0
                                                                 ? nlohmann::ordered_json(data.promised_frames)
                                                                 : nlohmann::ordered_json(nullptr)},
                                         {"first_frame", data.first_frame},
                                         {"duration_s", data.num_frames() / data.rate_hz},
                                         {"analog_channels", data.analog_channels},
                                         {"markers", markers},
                                         {"warnings", data.warnings}};
    if (args->json) {
      std::cout << json.dump(2) << "\n";
      return 0;
    }
    std::cout << args->input << ": " << data.format << (data.processor.empty() ? "" : " (" + data.processor + ", " +
                                                        json["data"].get<std::string>() + ")")
              << ", " << FormatNumber(data.rate_hz) << " Hz, " << data.num_frames() << " frames"
              << (data.promised_frames >= 0 ? " (of " + std::to_string(data.promised_frames) + " promised)" : "")
              << " from frame "
              << data.first_frame << ", " << data.num_markers() << " markers, " << data.analog_channels
              << " analog channels\n";
    for (int m = 0; m < data.num_markers(); ++m) {
      std::cout << "  " << data.labels[m] << "  [" << data.units[m] << "]  gaps " << data.CountGaps(m) << "\n";
    }
    return 0;
  };
}

}  // namespace softlab
