// softlab demo: the whole sim-to-real chain on bundled data, each stage a
// softlab command run in this process (so the report can show the exact
// command that reproduces it), then OUT_DIR/index.html linking everything.
//   1. calibrate the bundled (synthetic) tensile and hanging-weight curves;
//   2. stretch: the paper's Figures 6 and 7, and the fitted material beside
//      the measured curves;
//   3. mesh the bundled caterpillar;
//   4. evolve the pneumatic robot with the fitted material, replay the best;
//   5. validate the replays against stand-in motion capture (C3D and Nexus
//      CSV from a perturbed robot), and the period sweep (Figures 3-5);
//   6. the caterpillar on softlab-fem: the hand-made wave, a short evolution,
//      its best replayed (trace, video, stills);
//   7. identify the robot from the logs of stage 5, evolve again on the
//      identified robot, and validate the new gaits on the same stand-in;
//   8. the report.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <sstream>

#include "commands.h"
#include "softlab/calib/material_file.h"
#include "softlab/calib/test_data.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/json.h"
#include "softlab/core/units.h"
#include "softlab/evolve/gait_genome.h"
#include "softlab/evolve/run_comparison.h"
#include "softlab/reports/gait_video.h"
#include "softlab/reports/html.h"
#include "softlab/reports/plot.h"
#include "softlab/validate/mocap_files.h"

#ifndef SOFTLAB_DATA_DIR
#define SOFTLAB_DATA_DIR "data"
#endif

namespace softlab {
namespace {

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// How much work each stage does. `estimate_s` are measured on a 2-core
// machine, to show time left.
struct Budget {
  std::string name;
  int population{40}, generations{10}, elites{10}, gaits{10};
  std::string creep_resolution{"4"}, creep_dt{"5ms"};
  bool full_sweeps{true};
  // The caterpillar on softlab-fem: a short evolution, scored over as many
  // controller steps (10 ms) as the hand-made wave runs.
  int crawl_population{8}, crawl_generations{2}, crawl_elites{2}, crawl_steps{1500};
  // Identification: how many of the validated trials it fits, and how hard.
  int identify_trials{5}, identify_iterations{30};
  bool identify_starts{true};  // from three starts, or from the model as given only
  double estimate_s[7] = {90, 40, 2, 25, 5, 65, 180};
};

Budget MakeBudget(const std::string& name) {
  Budget b;
  b.name = name;
  if (name == "small") return b;
  if (name == "paper") {
    b.population = 200;
    b.generations = 150;
    b.estimate_s[3] = 480;  // softlab-rigid: 7.8 minutes measured
    b.crawl_population = 60;  // the lab-scale run
    b.crawl_generations = 25;
    b.crawl_elites = 10;
    b.estimate_s[5] = 10000;
    b.identify_trials = 10;
    b.estimate_s[6] = 800;  // identify 10 trials, then the paper-scale evolution again
    return b;
  }
  if (name == "tiny") {  // for the end-to-end test: every stage, minimal work
    b.population = 8;
    b.generations = 2;
    b.elites = 3;
    b.gaits = 3;
    b.creep_resolution = "2";
    b.creep_dt = "20ms";
    b.full_sweeps = false;
    b.estimate_s[0] = 20;
    b.estimate_s[1] = 5;
    b.estimate_s[3] = 5;
    b.estimate_s[4] = 10;
    b.crawl_population = 2;
    b.crawl_generations = 1;
    b.crawl_elites = 0;
    b.crawl_steps = 60;
    b.estimate_s[5] = 5;
    b.identify_trials = 2;
    b.identify_iterations = 2;
    b.identify_starts = false;
    b.estimate_s[6] = 15;
    return b;
  }
  throw UsageError("--budget must be small, paper or tiny, not '" + name + "'");
}

std::string Minutes(double seconds) {
  if (seconds < 90) return FormatNumber(std::round(seconds)) + " s";
  return FormatNumber(std::round(seconds / 6) / 10) + " min";
}

std::string Quoted(const std::string& arg) {
  if (!arg.empty() && arg.find_first_of(" '\"\\$*?") == std::string::npos) return arg;
  std::string out = "'";
  for (char c : arg) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// The stages that run commands; the report is the last step.
constexpr size_t kStages = 7;

struct Stage {
  std::string title;
  std::vector<std::string> commands;
  double seconds{0};
};

class Demo {
 public:
  Demo(std::string out, Budget budget) : out_(std::move(out)), budget_(std::move(budget)), start_(Now()) {}

  const std::string& out() const { return out_; }
  const Budget& budget() const { return budget_; }
  std::string Path(const std::string& relative) const { return JoinPath(out_, relative); }

  void Begin(const std::string& title) {
    stages_.push_back({title, {}, 0});
    stage_start_ = Now();
    std::cout << "[" << stages_.size() << "/" << kStages + 1 << "] " << title << "\n" << std::flush;
  }

  // Runs one softlab command; a failure stops the demo, naming the command.
  void Run(const std::vector<std::string>& args) {
    std::string line = "softlab";
    for (const std::string& arg : args) line += " " + Quoted(arg);
    std::cout << "  $ " << line << "\n" << std::flush;
    stages_.back().commands.push_back(line);
    const int code = RunSoftlab(args);
    if (code != 0) throw SimulationError("demo: '" + line + "' failed (exit " + std::to_string(code) + ")");
  }

  void End() {
    Stage& stage = stages_.back();
    stage.seconds = Now() - stage_start_;
    double left = 0;
    for (size_t i = stages_.size(); i < kStages; ++i) left += budget_.estimate_s[i];
    std::cout << "  done in " << Minutes(stage.seconds) << "; " << Minutes(Now() - start_) << " so far"
              << (left > 0 ? ", about " + Minutes(left) + " left" : std::string()) << "\n"
              << std::flush;
  }

  const Stage& stage(int i) const { return stages_.at(i); }
  int gaits() const { return gaits_; }
  void set_gaits(int gaits) { gaits_ = gaits; }
  int stages() const { return static_cast<int>(stages_.size()); }
  double elapsed() const { return Now() - start_; }

 private:
  std::string out_;
  Budget budget_;
  double start_;
  double stage_start_{0};
  std::vector<Stage> stages_;
  int gaits_{0};
};

const std::string kData = SOFTLAB_DATA_DIR;
const std::string kSynthetic = kData + "/materials/synthetic";
const char* kSheets[] = {"0.5x5x20cm", "0.5x10x20cm", "0.5x5x30cm"};

std::string Fixed(double value, int decimals) {
  if (!std::isfinite(value)) return "-";
  const double scale = std::pow(10.0, decimals);
  return FormatNumber(std::round(value * scale) / scale);
}

// Elongation over time (mm) from a CSV softlab reads as test data: a
// measured hanging test (length, with the specimen's length in its
// metadata) or a `softlab stretch` curve (with an elongation column).
void ReadElongation(const std::string& path, std::vector<double>* t, std::vector<double>* elongation_mm) {
  const MaterialTest test = ReadMaterialTest(path);
  *t = test.time_s;
  elongation_mm->clear();
  if (!test.elongation_m.empty()) {
    for (double e : test.elongation_m) elongation_mm->push_back(e * 1e3);
    return;
  }
  if (!(test.length_m > 0)) throw InputError(path + ": no elongation column and no specimen length to subtract");
  for (double l : test.length_m_series) elongation_mm->push_back((l - test.length_m) * 1e3);
}

// ---- the stages -------------------------------------------------------------

void Calibrate(Demo* demo) {
  demo->Begin("Calibrate: the bundled tensile and hanging-weight curves to a material file");
  MakeDirectories(demo->Path("1-calibrate"));
  demo->Run({"calibrate", kSynthetic + "/tensile.csv", "--name", "synthetic silicone (tensile)", "-o",
             demo->Path("1-calibrate/tensile.json"), "--plot", demo->Path("1-calibrate/tensile_fit.png")});
  std::vector<std::string> creep = {"calibrate"};
  for (const char* sheet : kSheets) creep.push_back(kSynthetic + "/hanging_" + sheet + ".csv");
  const std::vector<std::string> flags = {
      "--kind", "creep", "--name", "synthetic silicone", "--sim", "pbd", "--iterations", "64",
      "--resolution", demo->budget().creep_resolution, "--dt", demo->budget().creep_dt,
      "-o", demo->Path("1-calibrate/material.json"), "--plot", demo->Path("1-calibrate/hanging_fit.png")};
  creep.insert(creep.end(), flags.begin(), flags.end());
  demo->Run(creep);
  demo->End();
}

void Stretch(Demo* demo) {
  demo->Begin("Stretch: Figures 6 and 7, and the fitted material beside the measured sheets");
  const std::string folder = demo->Path("2-stretch");
  MakeDirectories(folder);
  const bool full = demo->budget().full_sweeps;
  for (const char* model : {"pbd", "fem"}) {
    std::vector<std::string> six = {"sweep", "--figure", "6", "--model", model, "-o", folder};
    std::vector<std::string> seven = {"sweep", "--figure", "7", "--model", model, "-o", folder};
    if (!full) {
      six.insert(six.end(), {"--values", std::string(model) == "pbd" ? "0.2,1" : "69kPa,200kPa"});
      seven.insert(seven.end(), {"--resolutions", "3", "--values", std::string(model) == "pbd" ? "0.2,1" : "69kPa,200kPa"});
    }
    demo->Run(six);
    demo->Run(seven);
  }
  const std::string material = demo->Path("1-calibrate/material.json");
  for (const char* sheet : kSheets) {
    for (const char* model : {"fem", "pbd"}) {
      demo->Run({"stretch", "--material", material, "--model", model, "--specimen", sheet, "--load", "10g",
                 "--duration", "1s", "-o", JoinPath(folder, std::string("fitted_") + model + "_" + sheet + ".csv")});
    }
  }
  // The fitted material's sheets beside the measured ones.
  Plot plot;
  plot.title = "Three sheets, 10 g: measured and the fitted material";
  plot.x_label = "time (s)";
  plot.y_label = "elongation (mm)";
  for (const char* sheet : kSheets) {
    PlotSeries measured{std::string(sheet) + " measured", {}, {}};
    measured.line = false;
    measured.markers = true;
    ReadElongation(kSynthetic + "/hanging_" + sheet + ".csv", &measured.x, &measured.y);
    plot.series.push_back(measured);
    for (const char* model : {"fem", "pbd"}) {
      PlotSeries sim{std::string(sheet) + " " + model, {}, {}};
      sim.dashed = std::string(model) == "pbd";
      ReadElongation(JoinPath(folder, std::string("fitted_") + model + "_" + sheet + ".csv"), &sim.x, &sim.y);
      plot.series.push_back(sim);
    }
  }
  plot.height_px = 700;
  WritePlotPng(plot, JoinPath(folder, "fitted_sheets.png"));
  demo->End();
}

void Mesh(Demo* demo) {
  demo->Begin("Mesh: the bundled caterpillar to tetrahedra");
  MakeDirectories(demo->Path("3-mesh"));
  demo->Run({"mesh", kData + "/robots/caterpillar.obj", "--units", "mm", "--size", "8mm", "-o",
             demo->Path("3-mesh/caterpillar.vtk"), "--report", demo->Path("3-mesh/quality.json")});
  demo->End();
}

// Replays the first `gaits` entries of RUN/hall_of_fame.json on the robot
// `robot` names (its flags) into PREFIXk.csv, the first also as `video`
// unless that is empty.
void ReplayFame(Demo* demo, const std::string& run, int gaits, const std::vector<std::string>& robot,
                const std::string& prefix, const std::string& video) {
  for (int k = 1; k <= gaits; ++k) {
    std::vector<std::string> replay = {"replay", JoinPath(run, "hall_of_fame.json"), "--entry", std::to_string(k)};
    replay.insert(replay.end(), robot.begin(), robot.end());
    replay.insert(replay.end(), {"-o", prefix + std::to_string(k) + ".csv"});
    if (k == 1 && !video.empty()) replay.insert(replay.end(), {"--video", video});
    demo->Run(replay);
  }
}

// The stand-in log of hall-of-fame entry k: odd trials as C3D, even ones as
// Vicon Nexus CSV, so both readers serve in one table.
std::string LogName(int k) { return "trial_" + std::to_string(k) + (k % 2 == 1 ? ".c3d" : ".csv"); }

// Records the first `gaits` entries of RUN/hall_of_fame.json on the stand-in
// "real" robot (`synthesize mocap`: the pneumatic robot with the calibrated
// material, perturbed) into FOLDER/logs and validates them against the
// replays TRACESk.csv (relative to FOLDER/logs) into FOLDER.
void RecordAndValidate(Demo* demo, const std::string& run, int gaits, const std::string& folder,
                       const std::string& traces) {
  const std::string material = demo->Path("1-calibrate/material.json");
  MakeDirectories(JoinPath(folder, "logs"));
  const Json fame = ParseJsonText(ReadFileBytes(JoinPath(run, "hall_of_fame.json")), JoinPath(run, "hall_of_fame.json"));
  std::string trials = "measured,simulated,label,period_s\n";
  for (int k = 1; k <= gaits; ++k) {
    demo->Run({"synthesize", "mocap", JoinPath(run, "hall_of_fame.json"), "--entry", std::to_string(k), "--robot",
               "pneumatic", "--material", material, "--seed", std::to_string(k), "-o",
               JoinPath(folder, "logs/" + LogName(k))});
    const double period = fame["entries"][k - 1]["gait"]["period_s"].get<double>();
    trials += LogName(k) + "," + traces + std::to_string(k) + ".csv,gait " + std::to_string(k) + "," +
              FormatNumber(period) + "\n";
  }
  // The trial list sits with the logs (its paths are relative to it);
  // validate writes its own trials.csv, the results, into the folder.
  WriteFileAtomic(JoinPath(folder, "logs/trials.csv"), trials);
  // The logs start 0.5 s early, more than a short gait's period: search 1 s.
  demo->Run({"validate", "--trials", JoinPath(folder, "logs/trials.csv"), "--max-lag", "1s", "-o", folder});
}

void Evolve(Demo* demo, int threads) {
  const Budget& b = demo->budget();
  demo->Begin("Evolve: the pneumatic robot with the fitted material, " + std::to_string(b.population) + " x " +
              std::to_string(b.generations) + ", then replay the best " + std::to_string(b.gaits));
  const std::string material = demo->Path("1-calibrate/material.json");
  const std::string run = demo->Path("4-evolve/run");
  MakeDirectories(demo->Path("4-evolve"));
  std::vector<std::string> evolve = {"evolve", "--robot", "pneumatic", "--material", material, "--population",
                                     std::to_string(b.population), "--generations", std::to_string(b.generations),
                                     "--elites", std::to_string(b.elites), "--seed", "1", "--threads", std::to_string(threads), "-o", run};
  if (FileExists(JoinPath(run, "checkpoint.json"))) evolve.push_back("--resume");  // an interrupted demo goes on
  demo->Run(evolve);
  // The hall of fame holds the elites: fewer when the run found fewer distinct genomes.
  demo->set_gaits(std::min(b.gaits, CountGenomes(JoinPath(run, "hall_of_fame.json"))));
  ReplayFame(demo, run, demo->gaits(), {"--robot", "pneumatic", "--material", material}, demo->Path("4-evolve/trace_"),
             demo->Path("4-evolve/best.avi"));
  // GA progress: best and mean per generation.
  const std::string log = JoinPath(run, "log.csv");
  Plot plot;
  plot.title = "GA progress: fitness per generation";
  plot.x_label = "generation";
  plot.y_label = "distance per period (mm)";
  PlotSeries best{"best", {}, {}}, mean{"mean", {}, {}};
  best.markers = true;
  mean.dashed = true;
  for (const auto& [series, column] : {std::pair<PlotSeries*, const char*>{&best, "best"}, {&mean, "mean"}}) {
    for (double value : ReadLogColumn(log, column)) {
      series->x.push_back(static_cast<double>(series->x.size() + 1));
      series->y.push_back(value * 1e3);
    }
  }
  plot.series = {best, mean};
  WritePlotPng(plot, demo->Path("4-evolve/progress.png"));
  demo->End();
}

// The caterpillar on softlab-fem: the hand-made wave from tail to head, a
// short evolution scored over the same time, the best gait replayed with a
// video and stills, and its markers' forward travel over time.
void Crawl(Demo* demo, int threads) {
  const Budget& b = demo->budget();
  demo->Begin("Caterpillar: the hand-made wave, then a " + std::to_string(b.crawl_population) + " x " +
              std::to_string(b.crawl_generations) + " evolution on softlab-fem, and its best replayed");
  const std::string folder = demo->Path("6-caterpillar");
  const std::string run = JoinPath(folder, "run");
  MakeDirectories(folder);
  const double step_s = 0.01;  // softlab-fem's default step, which evolve's controller step follows
  const std::string seconds = FormatNumber(b.crawl_steps * step_s) + "s";
  demo->Run({"caterpillar-wave", "--robot", "caterpillar", "--model", "softlab-fem", "--seconds", seconds, "-o",
             JoinPath(folder, "wave.json")});
  std::vector<std::string> evolve = {"evolve", "--robot", "caterpillar", "--model", "softlab-fem", "--population",
                                     std::to_string(b.crawl_population), "--generations",
                                     std::to_string(b.crawl_generations), "--elites", std::to_string(b.crawl_elites),
                                     "--steps", std::to_string(b.crawl_steps), "--evolve-thresholds",
                                     "--neighbour-inputs", "--mutation-rate", "0.03", "--seed", "1", "--threads",
                                     std::to_string(threads), "--quiet", "-o", run};
  if (FileExists(JoinPath(run, "checkpoint.json"))) evolve.push_back("--resume");
  demo->Run(evolve);
  demo->Run({"replay", JoinPath(run, "best.json"), "--robot", "caterpillar", "-o", JoinPath(folder, "trace.csv"),
             "--video", JoinPath(folder, "gait.avi"), "--stills", "3"});
  // Each marker's forward travel since the start (settling included).
  const MocapData trace = ReadMocapFile(JoinPath(folder, "trace.csv"));
  Plot plot;
  plot.title = "The best evolved gait: markers' forward travel";
  plot.x_label = "time (s)";
  plot.y_label = "x - x(0) (mm)";
  const size_t markers = trace.labels.size(), frames = markers > 0 ? trace.positions.size() / markers : 0;
  for (size_t k = 0; k < markers; ++k) {
    PlotSeries series{trace.labels[k], {}, {}};
    for (size_t f = 0; f < frames; ++f) {
      series.x.push_back(f / trace.rate_hz);
      series.y.push_back((trace.positions[f * markers + k].x() - trace.positions[k].x()) * 1e3);
    }
    plot.series.push_back(series);
  }
  WritePlotPng(plot, JoinPath(folder, "travel.png"));
  demo->End();
}

void Validate(Demo* demo) {
  const Budget& b = demo->budget();
  demo->Begin("Validate: the replays against stand-in motion capture, and the period sweep (Figures 3-5)");
  const std::string material = demo->Path("1-calibrate/material.json");
  const std::string run = demo->Path("4-evolve/run");
  const std::string folder = demo->Path("5-validate");
  RecordAndValidate(demo, run, demo->gaits(), folder, "../../4-evolve/trace_");
  std::vector<std::string> sweep = {"period-sweep", JoinPath(run, "best.json"), "--robot", "pneumatic", "--material",
                                    material, "-o", JoinPath(folder, "sweep.csv"), "--plot", JoinPath(folder, "sweep.png")};
  if (!b.full_sweeps) sweep.insert(sweep.end(), {"--scales", "0.5,1,1.5"});
  demo->Run(sweep);
  demo->End();
}

// Closing the loop: the robot's friction, actuator force and stiffness fitted
// to the validated logs, the gaits evolved again on the fitted robot (the
// same budget and seed as stage 4), and the new hall of fame recorded on the
// same stand-in robot and validated again.
void CloseLoop(Demo* demo, int threads) {
  const Budget& b = demo->budget();
  const int trials = std::min(b.identify_trials, demo->gaits());
  demo->Begin("Identify: the robot fitted to " + std::to_string(trials) + " of the logs, evolved again on the " +
              "fitted robot, and validated again");
  const std::string folder = demo->Path("7-identify");
  MakeDirectories(folder);
  std::string list = "measured,genome,entry,label\n";
  for (int k = 1; k <= trials; ++k) {
    list += "../5-validate/logs/" + LogName(k) + ",../4-evolve/run/hall_of_fame.json," + std::to_string(k) +
            ",gait " + std::to_string(k) + "\n";
  }
  WriteFileAtomic(JoinPath(folder, "trials.csv"), list);
  std::vector<std::string> identify = {"identify", "--robot", "pneumatic", "--material",
                                       demo->Path("1-calibrate/material.json"), "--trials",
                                       JoinPath(folder, "trials.csv"), "--max-lag", "1s", "--max-iterations",
                                       std::to_string(b.identify_iterations), "--threads", std::to_string(threads),
                                       "-o", JoinPath(folder, "fitted")};
  if (!b.identify_starts) identify.push_back("--single-start");
  demo->Run(identify);
  const std::string robot = JoinPath(folder, "fitted/robot.json");
  const std::string run = JoinPath(folder, "run");
  std::vector<std::string> evolve = {"evolve", "--robot", robot, "--population", std::to_string(b.population),
                                     "--generations", std::to_string(b.generations), "--elites",
                                     std::to_string(b.elites), "--seed", "1", "--threads", std::to_string(threads),
                                     "-o", run};
  if (FileExists(JoinPath(run, "checkpoint.json"))) evolve.push_back("--resume");
  demo->Run(evolve);
  const int gaits = std::min(b.gaits, CountGenomes(JoinPath(run, "hall_of_fame.json")));
  ReplayFame(demo, run, gaits, {"--robot", robot}, JoinPath(folder, "trace_"), "");
  RecordAndValidate(demo, run, gaits, JoinPath(folder, "validate"), "../../trace_");
  demo->End();
}

// ---- the report -------------------------------------------------------------

std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> cells;
  std::istringstream in(line);
  std::string cell;
  while (std::getline(in, cell, ',')) cells.push_back(cell);
  return cells;
}

void Commands(HtmlReport* report, const Stage& stage) {
  std::string text;
  for (const std::string& command : stage.commands) text += command + "\n";
  report->Paragraph("Run in " + Minutes(stage.seconds) + ". The commands that reproduce it:");
  report->Code(text);
}

void WriteReport(const Demo& demo) {
  const std::string& out = demo.out();
  HtmlReport r("softlab demo: from material tests to a validated gait");
  r.EnableImageCheck();
  r.Paragraph("Budget '" + demo.budget().name + "', " + Minutes(demo.elapsed()) +
              " in all. Every stage below is a softlab command; its exact command line is shown, so any stage can "
              "be run again alone, or with your own files in place of the bundled ones.");
  r.Heading("The bundled measurements are synthetic");
  r.Paragraph("softlab ships no real robot or material data. The tensile and hanging-weight curves in "
              "data/materials/synthetic were made by 'softlab synthesize materials' from a known material "
              "(E = 150 kPa, damping 30 ms, Bullet FEM at resolution 6) with sensor noise, and the motion-capture "
              "logs by 'softlab synthesize mocap': each gait run on a perturbed copy of the robot (friction x 0.6, "
              "actuator force x 0.8, Young's modulus x 1.3), recorded from 0.5 s before the start, with 0.2 mm of "
              "noise and dropouts. Every file says so in its first lines. The README says how to use real files.");

  // 1. Calibrate.
  r.Heading("1. Calibrate");
  const Material tensile = ReadMaterialFile(demo.Path("1-calibrate/tensile.json"));
  const Material fitted = ReadMaterialFile(demo.Path("1-calibrate/material.json"));
  auto kpa = [](double e, double s) { return Fixed(e / 1e3, 2) + " +/- " + Fixed(s / 1e3, 2); };
  // A fit with the simulator in the loop: the statistical sigma, then the
  // discretisation's part (unknown, "?", when it was not estimated).
  auto with_systematic = [](double value, double sigma, double systematic, double unit) {
    return Fixed(value / unit, 2) + " +/- " + Fixed(sigma / unit, 2) + " +/- " +
           (std::isfinite(systematic) ? Fixed(systematic / unit, 2) : std::string("?")) + " (discretisation)";
  };
  r.Table({"quantity", "truth (synthetic)", "tensile fit", "hanging-weight fit (used below)"},
          {{"Young's modulus (kPa)", "150", kpa(tensile.youngs_modulus_pa, tensile.youngs_modulus_sigma_pa),
            with_systematic(fitted.youngs_modulus_pa, fitted.youngs_modulus_sigma_pa,
                            fitted.youngs_modulus_systematic_pa, 1e3)},
           {"damping time (ms)", "30", "not measured by a tensile test",
            with_systematic(fitted.damping_s, fitted.damping_sigma_s, fitted.damping_systematic_s, 1e-3)},
           {"pbd link stiffness (unitless)", "-", "-", fitted.has_pbd ? Fixed(fitted.pbd_stiffness, 4) : "-"},
           {"pbd damping coefficient", "-", "-", fitted.has_pbd ? Fixed(fitted.pbd_damping_coefficient, 4) : "-"}});
  r.Paragraph("The paper could not give its simulator's stiffness in units: it tied PhysX's unitless stiffness "
              "to silicone by hanging weights from sheets. softlab fits E in pascals with its 1-sigma uncertainty, "
              "and the position-based (pbd) stiffness that makes Bullet's fast body hang like the measured sheets. "
              "The hanging-weight fit runs the FEM sheet at resolution " + demo.budget().creep_resolution +
              " and the curves were made at resolution 6, so the fit also reports its discretisation error: the "
              "fit repeated on finer meshes and smaller steps, extrapolated (the README's softlab calibrate).");
  r.Figure(demo.Path("1-calibrate/tensile_fit.png"), "Tensile curve and Neo-Hookean fit");
  r.Figure(demo.Path("1-calibrate/hanging_fit.png"), "Hanging-weight curves and the FEM fit of E and damping");
  Commands(&r, demo.stage(0));

  // 2. Stretch.
  r.Heading("2. Stretch: Figures 6 and 7");
  r.Figure(demo.Path("2-stretch/fitted_sheets.png"),
           "The three sheets with 10 g: measured, FEM and pbd with the fitted material");
  std::vector<std::vector<std::string>> rows;
  double worst_fem = 0, worst_pbd = 0;
  for (const char* sheet : kSheets) {
    std::vector<double> t, measured, fem, pbd;
    ReadElongation(kSynthetic + "/hanging_" + std::string(sheet) + ".csv", &t, &measured);
    ReadElongation(demo.Path("2-stretch/fitted_fem_" + std::string(sheet) + ".csv"), &t, &fem);
    ReadElongation(demo.Path("2-stretch/fitted_pbd_" + std::string(sheet) + ".csv"), &t, &pbd);
    const double fem_error = 100 * (fem.back() / measured.back() - 1), pbd_error = 100 * (pbd.back() / measured.back() - 1);
    worst_fem = std::max(worst_fem, std::abs(fem_error));
    worst_pbd = std::max(worst_pbd, std::abs(pbd_error));
    rows.push_back({sheet, Fixed(measured.back(), 3), Fixed(fem.back(), 3), Fixed(fem_error, 1),
                    Fixed(pbd.back(), 3), Fixed(pbd_error, 1)});
  }
  r.Table({"sheet", "measured elongation at 1 s (mm)", "FEM (mm)", "FEM error (%)", "pbd (mm)", "pbd error (%)"},
          rows);
  r.Paragraph("With the one fitted E, the FEM sheets hang within " + Fixed(worst_fem, 1) +
              "% of all three measured ones; the one fitted pbd stiffness misses one of them by up to " +
              Fixed(worst_pbd, 1) + "%. That is the paper's finding in numbers: a position-based stiffness has no "
              "units and depends on the mesh and the sheet, a modulus does not.");
  r.Paragraph("Figure 6 of the paper: a sheet's length over time for several PhysX stiffness values; Figure 7: "
              "its resting length against stiffness, for the three sheets. Here in both of Bullet's bodies: the "
              "position-based one against its unitless stiffness, the FEM one against E in kPa.");
  for (const char* model : {"pbd", "fem"}) {
    for (const char* figure : {"6", "7"}) {
      const std::string png = demo.Path(std::string("2-stretch/fig") + figure + "_" + model + ".png");
      if (FileExists(png)) r.Figure(png, std::string("Figure ") + figure + " (after the paper), " + model);
    }
  }
  Commands(&r, demo.stage(1));

  // 3. Mesh.
  r.Heading("3. Mesh");
  const Json quality = ParseJsonText(ReadFileBytes(demo.Path("3-mesh/quality.json")), demo.Path("3-mesh/quality.json"));
  r.Table({"vertices", "tets", "min dihedral (deg)", "max radius-edge", "tets under 10 deg", "inverted",
           "volume error (%)"},
          {{std::to_string(quality["vertices"].get<long>()), std::to_string(quality["tets"].get<long>()),
            Fixed(quality["min_dihedral_deg"].get<double>(), 2), Fixed(quality["max_radius_edge_ratio"].get<double>(), 3),
            std::to_string(quality["slivers_below_10deg"].get<long>()), std::to_string(quality["inverted_tets"].get<long>()),
            Fixed(quality["volume_error_percent"].get<double>(), 4)}});
  r.Paragraph("The paper meshed its caterpillar from CAD for PhysX; softlab meshes the bundled parametric "
              "caterpillar with CGAL and checks the result.");
  Commands(&r, demo.stage(2));

  // 4. Evolve.
  r.Heading("4. Evolve");
  r.Figure(demo.Path("4-evolve/progress.png"), "Best and mean fitness per generation");
  const std::string fame_path = demo.Path("4-evolve/run/hall_of_fame.json");
  const Json fame = ParseJsonText(ReadFileBytes(fame_path), fame_path);
  rows.clear();
  for (size_t k = 0; k < fame["entries"].size(); ++k) {
    const Json& g = fame["entries"][k];
    rows.push_back({std::to_string(k + 1), Fixed(g["fitness"].get<double>() * 1e3, 3),
                    Fixed(g["gait"]["period_s"].get<double>(), 3)});
  }
  r.Table({"rank", "distance per period (mm)", "period (s)"}, rows);
  r.Paragraph("The paper evolved its gaits with a population of 200 for 150 generations, elitist hall of fame of "
              "10; this run: " + std::to_string(demo.budget().population) + " x " +
              std::to_string(demo.budget().generations) + " (budget '" + demo.budget().name +
              "'), the same GA. The best gait's video: ");
  r.Links({{"4-evolve/best.avi", "4-evolve/best.avi (MJPG, side and top views)"},
           {"4-evolve/run/log.csv", "4-evolve/run/log.csv"},
           {"4-evolve/run/hall_of_fame.json", "4-evolve/run/hall_of_fame.json"}});
  Commands(&r, demo.stage(3));

  // 5. Validate.
  r.Heading("5. Validate: Figures 3, 4 and 5");
  const std::string table = ReadFileBytes(demo.Path("5-validate/trials.csv"));
  std::istringstream lines(table);
  std::string line;
  std::getline(lines, line);
  rows.clear();
  while (std::getline(lines, line)) {
    const std::vector<std::string> c = Cells(line);
    if (c.size() < 9) continue;
    auto mm = [](const std::string& m) { return m.empty() ? "-" : Fixed(std::stod(m) * 1e3, 2); };
    rows.push_back({c[0], Fixed(std::stod(c[1]), 3), mm(c[2]), mm(c[4]), mm(c[5]), c[6].empty() ? "-" : Fixed(std::stod(c[6]), 3), c[8]});
  }
  r.Table({"trial", "lag (s)", "RMSE (mm)", "measured travel (mm)", "simulated travel (mm)", "distance ratio", "gaps"},
          rows);
  const Json summary = ParseJsonText(ReadFileBytes(demo.Path("5-validate/summary.json")), "summary.json");
  if (!summary["distance_ratio"].is_null()) {
    const Json& d = summary["distance_ratio"];
    r.Table({"distance ratio (real / simulated travel)", "mean", "min", "max", "trials"},
            {{"the paper (VICON, 50 tests)", "0.35", "0.11", "0.74", "50"},
             {"softlab here (synthetic stand-in)", Fixed(d["mean"].get<double>(), 3), Fixed(d["min"].get<double>(), 3),
              Fixed(d["max"].get<double>(), 3), std::to_string(d["trials"].get<long>())}});
  }
  for (const auto& [png, caption] :
       std::vector<std::pair<std::string, std::string>>{
           {"5-validate/trial1/x_t.png", "Figure 3 (after the paper): x over time, measured and simulated, trial 1"},
           {"5-validate/trial1/y_t.png", "Figure 4 (after the paper): y over time, trial 1"},
           {"5-validate/per_cycle.png", "Figure 5 (after the paper): distance per cycle against period, every trial"},
           {"5-validate/sweep.png", "Figure 5 (after the paper): the best gait's period swept in simulation"}}) {
    if (FileExists(demo.Path(png))) r.Figure(demo.Path(png), caption);
  }
  r.Links({{"5-validate/report.html", "5-validate/report.html: every trial's figures and metrics"},
           {"5-validate/trials.csv", "5-validate/trials.csv: the metrics of every trial"},
           {"5-validate/logs", "5-validate/logs: the stand-in C3D and Nexus CSV logs and the trial list"}});
  Commands(&r, demo.stage(4));

  // 6. Caterpillar.
  r.Heading("6. The soft caterpillar");
  const Json wave = ParseJsonText(ReadFileBytes(demo.Path("6-caterpillar/wave.json")), "wave.json");
  const std::string best_path = demo.Path("6-caterpillar/run/best.json");
  const Json best = ParseJsonText(ReadFileBytes(best_path), best_path);
  const double scored_s = best["evaluation"]["steps"].get<double>() * best["evaluation"]["control_dt_s"].get<double>();
  r.Paragraph("The caterpillar of the paper's section 3.2 (meshed in stage 3) on softlab-fem, softlab's own FEM "
              "body, whose travel is converged in the step: the hand-made peristaltic wave (the four wires of one "
              "gap heated at a time, tail to head, 0.5 s each) against the best gait of a short evolution of the "
              "paper's spiking controllers (with thresholds evolved and each network also reading the gaps "
              "beside its own), scored by the centre of mass's forward travel over the same time. An evolution "
              "this short finds little; the README's caterpillar section has the lab-scale run and a hand-wired "
              "controller of the same kind that crawls further than the wave.");
  auto mm = [](double m) { return (m >= 0 ? "+" : "") + Fixed(m * 1e3, 3); };
  r.Table({"", "centre of mass (mm)", "leading edge (mm)", "over (s)"},
          {{"hand-made wave, tail to head", mm(wave["com_travel_m"].get<double>()),
            mm(wave["travel_m"].get<double>()), Fixed(wave["seconds"].get<double>(), 2)},
           {"best evolved gait (" + std::to_string(demo.budget().crawl_population) + " x " +
                std::to_string(demo.budget().crawl_generations) + ")",
            mm(best["fitness"].get<double>()), "-", Fixed(scored_s, 2)}});
  r.Figure(demo.Path("6-caterpillar/travel.png"), "The best evolved gait: each marker's forward travel over time");
  for (const std::string& still : VideoStillPaths(demo.Path("6-caterpillar/gait.avi"), 3)) {
    r.Figure(still, "The best evolved gait, from its video (wires red while hot)");
  }
  r.Links({{"6-caterpillar/gait.avi", "6-caterpillar/gait.avi: the best gait's video"},
           {"6-caterpillar/run", "6-caterpillar/run: the evolution's run folder"},
           {"6-caterpillar/wave.json", "6-caterpillar/wave.json: the hand-made wave's travel"}});
  Commands(&r, demo.stage(5));

  // 7. Identify and close the loop.
  r.Heading("7. Identify the robot and close the loop");
  const std::string fitted_path = demo.Path("7-identify/fitted/robot.json");
  const Json identified = ParseJsonText(ReadFileBytes(fitted_path), fitted_path)["identification"];
  r.Paragraph("The paper measured its reality gap and stopped there. softlab uses the logs: 'softlab identify' fits "
              "the robot's ground friction, actuator force and stiffness (as scales on the model) to the marker "
              "trajectories of " + std::to_string(identified["logs"].size()) + " of the trials above, with the "
              "simulator in the loop. The gaits are then evolved again on the fitted robot, with the budget and "
              "seed of stage 4, and the new hall of fame is recorded on the same stand-in robot and validated "
              "again.");
  const std::map<std::string, double> truth = {
      {"friction", kStandInFrictionScale}, {"force", kStandInForceScale}, {"stiffness", kStandInStiffnessScale}};
  rows.clear();
  for (const Json& p : identified["parameters"]) {
    const std::string name = p["name"].get<std::string>();
    const auto known = truth.find(name);
    auto number = [&](const char* key) { return p[key].is_null() ? std::string("?") : Fixed(p[key].get<double>(), 3); };
    rows.push_back({name, known == truth.end() ? "1" : Fixed(known->second, 3),
                    Fixed(p["scale"].get<double>(), 3) + " +/- " + number("sigma") + " +/- " + number("systematic") +
                        " (discretisation)"});
  }
  r.Table({"scale on the model", "stand-in robot (truth)", "identified"}, rows);
  if (identified["discretisation"].is_null()) {
    r.Paragraph("? : the discretisation error was not estimated, because the fit stopped before converging (" +
                identified["termination"].get<std::string>() + "): refits from it would measure the optimiser's "
                "remaining steps. With the small budget's 30 iterations it converges, and the error is estimated.");
  }
  for (const Json& line : identified["not_identifiable"]) r.Paragraph("Not identifiable: " + line.get<std::string>());
  // Before: stage 5 (evolved on the model as given); after: the new run.
  auto gap_row = [&](const std::string& label, const std::string& summary_file) {
    const Json s = ParseJsonText(ReadFileBytes(demo.Path(summary_file)), summary_file);
    double rmse = 0;
    for (const Json& t : s["trials"]) rmse += t["rmse_m"].is_null() ? NAN : t["rmse_m"].get<double>();
    rmse /= std::max<size_t>(s["trials"].size(), 1);
    const Json& d = s["distance_ratio"];
    const Json& rank = s["rank_correlation"];
    return std::vector<std::string>{
        label, d.is_null() ? "-" : Fixed(d["mean"].get<double>(), 3),
        d.is_null() ? "-" : Fixed(d["min"].get<double>(), 3) + " to " + Fixed(d["max"].get<double>(), 3),
        rank.is_null() ? "-" : Fixed(rank["spearman"].get<double>(), 3), Fixed(rmse * 1e3, 2),
        std::to_string(s["trials"].size())};
  };
  r.Table({"hall of fame recorded on the stand-in robot", "distance ratio, mean", "range",
           "rank correlation (Spearman)", "mean RMSE (mm)", "trials"},
          {gap_row("evolved on the model as given (stage 5)", "5-validate/summary.json"),
           gap_row("evolved on the identified robot", "7-identify/validate/summary.json")});
  r.Paragraph("A distance ratio of 1 means the robot travels as far as the simulation said; a rank correlation of 1 "
              "that the simulator orders the gaits as the robot does.");
  for (const auto& [png, caption] : std::vector<std::pair<std::string, std::string>>{
           {"7-identify/fitted/trial1_x_t.png",
            "Trial 1: the measured markers' x against the model as given and the identified robot"},
           {"7-identify/validate/trial1/x_t.png",
            "The best gait evolved on the identified robot: x over time, on the stand-in and in simulation"}}) {
    if (FileExists(demo.Path(png))) r.Figure(demo.Path(png), caption);
  }
  r.Links({{"7-identify/fitted/robot.json", "7-identify/fitted/robot.json: the identified robot, with its sigmas"},
           {"7-identify/fitted/report.html", "7-identify/fitted/report.html: every trial before and after"},
           {"7-identify/validate/report.html", "7-identify/validate/report.html: the new gaits validated"}});
  Commands(&r, demo.stage(6));

  r.Heading("Files");
  r.Links({{"1-calibrate/material.json", "1-calibrate/material.json: the material file the simulators read"},
           {"2-stretch", "2-stretch: Figure 6 and 7 CSV and PNG, fitted-material curves"},
           {"3-mesh/caterpillar.vtk", "3-mesh/caterpillar.vtk and quality.json"},
           {"4-evolve", "4-evolve: the run folder, traces, video"},
           {"5-validate", "5-validate: logs, metrics, figures"},
           {"6-caterpillar", "6-caterpillar: the wave, the evolution, the best gait's trace, video and stills"},
           {"7-identify", "7-identify: the identified robot, the evolution on it, its validation"}});
  WriteFileAtomic(JoinPath(out, "index.html"), r.ToString());
}

}  // namespace

CommandRunner AddDemoCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "demo", "The whole chain on bundled data: calibrate, stretch, mesh, evolve, replay, validate, and a report");
  struct Args {
    std::string output_dir{"demo-out"};
    std::string budget{"small"};
    int threads{0};
  };
  auto args = std::make_shared<Args>();
  command->add_option("-o,--output-dir", args->output_dir, "folder for every output and index.html")
      ->capture_default_str();
  command->add_option("--budget", args->budget, "small (minutes), paper (the paper's 200 x 150 evolution) or tiny")
      ->capture_default_str();
  command->add_option("--threads", args->threads, "worker threads, 0 = all cores")->capture_default_str();

  return [args]() {
    Demo demo(args->output_dir, MakeBudget(args->budget));
    MakeDirectories(args->output_dir);
    CheckWritable(JoinPath(args->output_dir, "index.html"));
    double total = 0;
    for (double s : demo.budget().estimate_s) total += s;
    std::cout << "softlab demo, budget '" << demo.budget().name << "': about " << Minutes(total)
              << " on a 2-core machine; outputs in " << args->output_dir << "\n";
    Calibrate(&demo);
    Stretch(&demo);
    Mesh(&demo);
    Evolve(&demo, args->threads);
    Validate(&demo);
    Crawl(&demo, args->threads);
    CloseLoop(&demo, args->threads);
    std::cout << "[" << kStages + 1 << "/" << kStages + 1 << "] Report\n";
    WriteReport(demo);
    std::cout << "demo finished in " << Minutes(demo.elapsed()) << "; report: " << JoinPath(args->output_dir, "index.html")
              << "\n";
    return 0;
  };
}

}  // namespace softlab
