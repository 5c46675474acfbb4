// softlab caterpillar-shape: the parametric caterpillar as an OBJ surface (for
// softlab mesh) and the soft-robot file that names its muscles' anchors.
// softlab caterpillar-wave: the hand-made peristaltic wave on a soft robot,
// the reference an evolved gait is measured against.

#include <cstdio>
#include <iostream>

#include "commands.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/units.h"
#include "softlab/evolve/spiking_network.h"
#include "softlab/meshing/surface_io.h"
#include "robot_flags.h"
#include "softlab/core/json.h"
#include "softlab/sim/peristaltic_wave.h"
#include "softlab/sim/soft_robot.h"

namespace softlab {

CommandRunner AddCaterpillarCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "caterpillar-shape", "Write the parametric caterpillar: its surface as OBJ (millimetres, for softlab mesh "
                           "--units mm) and its soft-robot file (16 muscles for 5 segments, markers, controller)");
  struct Args {
    std::string obj;
    std::string robot_file;
    std::string mesh_file{"caterpillar.vtk"};
    int segments{0};
    std::string segment_length, gap, height, width, neck_height, neck_width, anchor_depth, anchor_size;
  };
  auto args = std::make_shared<Args>();
  const CaterpillarShape defaults;
  args->segments = defaults.segments;
  auto mm = [](double m) { return FormatNumber(m * 1e3) + "mm"; };
  args->segment_length = mm(defaults.segment_length_m);
  args->gap = mm(defaults.gap_m);
  args->height = mm(defaults.height_m);
  args->width = mm(defaults.width_m);
  args->neck_height = mm(defaults.neck_height_m);
  args->neck_width = mm(defaults.neck_width_m);
  args->anchor_depth = mm(defaults.anchor_depth_m);
  args->anchor_size = mm(defaults.anchor_size_m);
  command->add_option("-o,--output", args->obj, "surface .obj (coordinates in mm)")->required();
  command->add_option("--robot-file", args->robot_file, "soft-robot .json (softlab.soft_robot/1)")->required();
  command->add_option("--mesh-file", args->mesh_file, "tet mesh the robot file names, relative to it")
      ->capture_default_str();
  command->add_option("--segments", args->segments, "body segments (muscles: 4 per gap)")->capture_default_str();
  command->add_option("--segment-length", args->segment_length, "along x (m, cm, mm)")->capture_default_str();
  command->add_option("--gap", args->gap, "between segments (m, cm, mm)")->capture_default_str();
  command->add_option("--height", args->height, "segment height (m, cm, mm)")->capture_default_str();
  command->add_option("--width", args->width, "segment width (m, cm, mm)")->capture_default_str();
  command->add_option("--neck-height", args->neck_height, "neck across a gap (m, cm, mm)")->capture_default_str();
  command->add_option("--neck-width", args->neck_width, "neck across a gap (m, cm, mm)")->capture_default_str();
  command->add_option("--anchor-depth", args->anchor_depth, "muscle anchors reach this far into a segment")
      ->capture_default_str();
  command->add_option("--anchor-size", args->anchor_size, "muscle anchors' height and width")->capture_default_str();

  return [args]() {
    CheckWritable(args->obj);
    CheckWritable(args->robot_file);
    CaterpillarShape shape;
    shape.segments = args->segments;
    auto length = [](const std::string& text, const char* flag) { return ParseQuantity(text, Dimension::kLength, flag); };
    shape.segment_length_m = length(args->segment_length, "--segment-length");
    shape.gap_m = length(args->gap, "--gap");
    shape.height_m = length(args->height, "--height");
    shape.width_m = length(args->width, "--width");
    shape.neck_height_m = length(args->neck_height, "--neck-height");
    shape.neck_width_m = length(args->neck_width, "--neck-width");
    shape.anchor_depth_m = length(args->anchor_depth, "--anchor-depth");
    shape.anchor_size_m = length(args->anchor_size, "--anchor-size");
    const SurfaceMesh surface = MakeCaterpillarSurface(shape);
    Json robot = CaterpillarRobotJson(shape, args->mesh_file);
    robot["controller"] = SnnOptionsJson(SnnOptions());
    WriteFileAtomic(args->obj, ObjText(surface, 1e-3,
                                       "softlab caterpillar: " + std::to_string(shape.segments) +
                                           " segments; units: mm (softlab mesh --units mm)"));
    WriteFileAtomic(args->robot_file, robot.dump(2) + "\n");
    std::cout << "caterpillar-shape: " << surface.V.rows() << " vertices, " << surface.F.rows() << " triangles -> "
              << args->obj << "; " << robot["muscles"].size() << " muscles -> " << args->robot_file << " (mesh it: softlab mesh "
              << args->obj << " --units mm -o " << args->mesh_file << ")\n";
    return 0;
  };
}

CommandRunner AddCaterpillarWaveCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "caterpillar-wave", "Drive a soft robot by the hand-made peristaltic wave (one muscle group heated at a time, "
                          "group after group, then a rest) and print how far it travels: the reference for evolved "
                          "gaits");
  struct Args {
    std::string robot{"caterpillar"};
    std::string model{"softlab-fem"};
    std::string dt;
    std::string direction{"tail-to-head"};
    std::string seconds{"15s"}, phase{"0.5s"};
    std::string output;
  };
  auto args = std::make_shared<Args>();
  command->add_option("--robot", args->robot, "a soft robot: a name in data/robots/ or a soft-robot JSON file")
      ->capture_default_str();
  command->add_option("--model", args->model, "softlab-fem, fem or pbd")->capture_default_str();
  command->add_option("--dt", args->dt, "simulation step (s, ms); default the body's (10 ms softlab-fem, 1 ms fem)");
  command->add_option("--direction", args->direction, "tail-to-head (the groups in file order) or head-to-tail")
      ->capture_default_str();
  command->add_option("--seconds", args->seconds, "run after settling (s, ms)")->capture_default_str();
  command->add_option("--phase", args->phase, "each group heated for this long (s, ms)")->capture_default_str();
  command->add_option("-o,--output", args->output, "also write the result as JSON (softlab.wave/1)");

  return [args]() {
    if (!args->output.empty()) CheckWritable(args->output);
    const std::string path = ResolveRobotPath(args->robot);
    if (!IsSoftRobotFile(path)) throw InputError(path + ": not a soft-robot file (softlab.soft_robot/1)");
    const SoftRobotModel model = ReadSoftRobotFile(path);
    SoftSimOptions sim;
    sim.body = ParseSoftBodyKind(args->model);
    if (!args->dt.empty()) sim.dt_s = ParseQuantity(args->dt, Dimension::kTime, "--dt");
    PeristalticWaveOptions wave;
    if (args->direction != "tail-to-head" && args->direction != "head-to-tail") {
      throw UsageError("--direction must be tail-to-head or head-to-tail, not '" + args->direction + "'");
    }
    wave.tail_to_head = args->direction == "tail-to-head";
    wave.seconds = ParseQuantity(args->seconds, Dimension::kTime, "--seconds");
    wave.phase_s = ParseQuantity(args->phase, Dimension::kTime, "--phase");
    const PeristalticWaveResult r = RunPeristalticWave(model, sim, wave);
    if (!r.failure.empty()) throw SimulationError(path + ": the wave blew up: " + r.failure);
    const double dt = SoftStep(model, sim);
    if (!args->output.empty()) {
      const Json out = {{"format", "softlab.wave/1"},
                        {"robot", model.name},
                        {"robot_sha256", model.source_sha256},
                        {"model", SoftBodyKindName(sim.body)},
                        {"dt_s", dt},
                        {"direction", args->direction},
                        {"phase_s", wave.phase_s},
                        {"settle_s", wave.settle_s},
                        {"seconds", wave.seconds},
                        {"travel_m", r.travel_m},
                        {"com_travel_m", r.com_travel_m},
                        {"contraction_m", r.contraction_m},
                        {"waves", r.waves},
                        {"wall_s", r.wall_s}};
      WriteFileAtomic(args->output, out.dump(2) + "\n");
    }
    char line[256];
    std::snprintf(line, sizeof line,
                  "%s, %s s on %s (%s ms): leading edge %+.3f mm, centre of mass %+.3f mm; %d waves, a heated "
                  "group shortened %.3f mm; %.1f s",
                  args->direction.c_str(), FormatNumber(wave.seconds).c_str(), SoftBodyKindName(sim.body),
                  FormatNumber(dt * 1e3).c_str(), r.travel_m * 1e3, r.com_travel_m * 1e3, r.waves,
                  r.contraction_m * 1e3, r.wall_s);
    std::cout << "caterpillar-wave: " << line << (args->output.empty() ? "" : " -> " + args->output) << "\n";
    return 0;
  };
}

}  // namespace softlab
