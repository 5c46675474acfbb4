// The soft caterpillar's convergence in the mesh and in the step: one gait
// set scored on several meshes of the same surface, as evolve scores it.
//   Bodies: the default robot (data/robots/caterpillar.json, or the first
//   --robot), each further --robot (the same robot on other meshes, coarse
//   to fine), and the same surface meshed here at each --finer size
//   (uniform), each with the default robot file's muscles, markers and
//   leading edge; the last body is the reference.
//   Gaits: the hand-made wave tail to head and head to tail (0.5 s a gap),
//   the hand-wired relay head first and tail first, --random spiking
//   genomes (seeded), and every entry of each --hall file (a
//   hall_of_fame.json of `softlab evolve`, for the default robot).
//   Quantities: the fitness (the centre of mass's forward travel), the
//   leading edge's travel, and per mesh the contraction of a heated gap
//   (the wave's).
// Prints the table gait x mesh, each gait's change from the finest mesh
// (relative, or absolute for gaits under --small), the Spearman rank
// correlation of the set against the finest, the waves' symmetry, and each
// mesh's wall seconds per simulated second. --half-step scores every body
// at half its step too and prints the change.
// Run: build/bench/caterpillar_mesh_study [--finer 2,1.6] [--random 14] [--hall FILE]... [--seconds 15]
//        [--half-step] [--threads 2] [--robot FILE]... [--small 0.02] [--only-default]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>
#include <vector>

#include "softlab/core/io.h"
#include "softlab/core/json.h"
#include "softlab/core/parallel.h"
#include "softlab/core/random.h"
#include "softlab/evolve/genetic_algorithm.h"
#include "softlab/evolve/soft_gait.h"
#include "softlab/meshing/tet_io.h"
#include "softlab/meshing/tet_mesher.h"
#include "softlab/sim/peristaltic_wave.h"
#include "softlab/sim/soft_robot.h"
#include "softlab/validate/compare.h"

namespace {

using namespace softlab;

struct Gait {
  std::string name;
  enum class Kind { kWave, kNetwork } kind{Kind::kNetwork};
  bool tail_to_head{true};  // kWave
  SnnOptions snn;           // kNetwork
  std::vector<double> genes;
};

struct Score {
  double fitness_m{NAN};  // centre of mass
  double edge_m{NAN};     // leading edge
  double contraction_m{NAN};
  double simulated_s{0}, wall_s{0};
  std::string failure;
};

struct Body {
  std::string name;
  SoftRobotModel model;
};

// What a wave's result and a gait's result both report, under the same names.
template <typename Result>
Score ScoreOf(const Result& r) {
  Score s;
  s.fitness_m = r.com_travel_m;
  s.edge_m = r.travel_m;
  s.simulated_s = r.simulated_s;
  s.wall_s = r.wall_s;
  s.failure = r.failure;
  return s;
}

Score Run(const Body& body, const Gait& gait, double dt_s, double seconds) {
  SoftSimOptions sim;
  sim.body = SoftBodyKind::kSoftlabFem;
  sim.dt_s = dt_s;
  if (gait.kind == Gait::Kind::kWave) {
    PeristalticWaveOptions wave;
    wave.tail_to_head = gait.tail_to_head;
    wave.seconds = seconds;
    const PeristalticWaveResult r = RunPeristalticWave(body.model, sim, wave);
    Score s = ScoreOf(r);
    s.contraction_m = r.contraction_m;
    return s;
  }
  SoftGaitOptions options;
  options.sim = sim;
  // The controller at evolve's 10 ms whatever the step, so a half step runs the same controller.
  options.control_dt_s = std::max(0.01, SoftStep(body.model, sim));
  options.steps = static_cast<int>(std::lround(seconds / options.control_dt_s));
  return ScoreOf(EvaluateSoftGait(body.model, gait.snn, gait.genes, options));
}

// "+4.1%", or "+0.003 mm" for a gait whose reference travel is under `small`.
std::string Change(double value, double reference, double small_m) {
  char text[64];
  if (std::abs(reference) < small_m) {
    std::snprintf(text, sizeof(text), "%+.3f mm", (value - reference) * 1e3);
  } else {
    std::snprintf(text, sizeof(text), "%+.1f%%", 100 * (value - reference) / std::abs(reference));
  }
  return text;
}

// Within the goal: 10%, or `small` absolute for gaits that barely move.
bool Within(double value, double reference, double small_m, double relative) {
  if (std::abs(reference) < small_m) return std::abs(value - reference) <= small_m;
  return std::abs(value - reference) <= relative * std::abs(reference);
}

std::vector<double> NumberList(const std::string& text) {
  std::vector<double> values;
  size_t start = 0;
  while (start < text.size()) {
    const size_t comma = text.find(',', start);
    values.push_back(std::atof(text.substr(start, comma - start).c_str()));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return values;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> robots;
  std::vector<double> finer_mm = {2.0, 1.6};
  std::vector<std::string> halls;
  int random_count = 14, threads = 2;
  double seconds = 15.0, small_m = 2e-5;
  bool half_step = false, only_default = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--robot" && has_value) robots.push_back(argv[++i]);
    else if (arg == "--finer" && has_value) finer_mm = NumberList(argv[++i]);
    else if (arg == "--hall" && has_value) halls.push_back(argv[++i]);
    else if (arg == "--random" && has_value) random_count = std::atoi(argv[++i]);
    else if (arg == "--seconds" && has_value) seconds = std::atof(argv[++i]);
    else if (arg == "--threads" && has_value) threads = std::atoi(argv[++i]);
    else if (arg == "--small" && has_value) small_m = std::atof(argv[++i]) * 1e-3;
    else if (arg == "--half-step") half_step = true;
    else if (arg == "--only-default") only_default = true;
    else {
      std::fprintf(stderr, "caterpillar_mesh_study: unknown argument '%s'\n", arg.c_str());
      return 1;
    }
  }

  // The bodies: the default robot, the other robot files, then the finer
  // uniform meshes of its surface.
  if (robots.empty()) robots.push_back(std::string(SOFTLAB_SOURCE_DIR) + "/data/robots/caterpillar.json");
  const std::string& robot = robots[0];
  std::vector<Body> bodies;
  bodies.push_back({"default", ReadSoftRobotFile(robot)});
  for (size_t r = 1; r < robots.size(); ++r) bodies.push_back({"robot " + std::to_string(r + 1), ReadSoftRobotFile(robots[r])});
  const std::string folder = "/tmp/softlab_caterpillar_mesh_study";
  MakeDirectories(folder);
  const Json robot_json = ParseJsonText(ReadFileBytes(robot), robot);
  for (double size_mm : only_default ? std::vector<double>{} : finer_mm) {
    MeshingOptions meshing;
    meshing.size_m = size_mm * 1e-3;
    char name[32];
    std::snprintf(name, sizeof(name), "%g mm", size_mm);
    const std::string stem = folder + "/uniform_" + std::to_string(static_cast<int>(std::lround(size_mm * 100)));
    WriteTetMesh(MeshSurface(MakeCaterpillarSurface(CaterpillarShape()), meshing), stem + ".vtk");
    Json json = robot_json;
    json["mesh"] = stem + ".vtk";
    WriteFileAtomic(stem + ".json", json.dump(2));
    bodies.push_back({name, ReadSoftRobotFile(stem + ".json")});
  }
  std::printf("bodies (softlab-fem):\n");
  for (const Body& b : bodies) {
    std::printf("  %-8s %6d nodes %7ld tets\n", b.name.c_str(), b.model.num_nodes(),
                static_cast<long>(b.model.mesh.T.rows()));
  }

  // The gait set.
  const SoftRobotModel& model = bodies[0].model;
  std::vector<Gait> gaits;
  gaits.push_back({"wave tail to head", Gait::Kind::kWave, true, {}, {}});
  gaits.push_back({"wave head to tail", Gait::Kind::kWave, false, {}, {}});
  for (bool head_first : {true, false}) {
    const HandWiredController relay = RelayController(model, head_first);
    gaits.push_back({head_first ? "relay head first" : "relay tail first", Gait::Kind::kNetwork, true, relay.options,
                     relay.genes});
  }
  const SnnOptions snn = ModelSnnOptions(model);
  const std::vector<GeneSpec> specs = SnnGeneSpecs(model, snn);
  Random random(2026);
  for (int k = 0; k < random_count; ++k) {
    gaits.push_back({"random " + std::to_string(k + 1), Gait::Kind::kNetwork, true, snn, RandomGenome(specs, &random)});
  }
  for (const std::string& hall : halls) {
    for (int entry = 0;; ++entry) {
      try {
        const SoftGenomeRecord record = ReadSoftGenomeFile(hall, model, entry);
        gaits.push_back({"hall " + std::to_string(entry + 1), Gait::Kind::kNetwork, true, record.controller,
                         record.genes});
      } catch (const std::exception& e) {
        if (entry > 0) break;  // past the file's last entry
        std::fprintf(stderr, "caterpillar_mesh_study: %s\n", e.what());
        return 1;
      }
    }
  }

  // Every (step, body, gait), on `threads` threads; each run is deterministic.
  SoftSimOptions defaults;
  defaults.body = SoftBodyKind::kSoftlabFem;
  const double dt_s = SoftStep(model, defaults);
  std::vector<double> steps = {dt_s};
  if (half_step) steps.push_back(dt_s / 2);
  const int per_step = static_cast<int>(bodies.size() * gaits.size());
  std::vector<Score> scores(steps.size() * per_step);
  const auto start = std::chrono::steady_clock::now();
  std::mutex progress;
  ParallelFor(static_cast<int>(scores.size()), threads, [&](int i) {
    const int step = i / per_step, body = (i % per_step) / static_cast<int>(gaits.size()),
              gait = i % static_cast<int>(gaits.size());
    scores[i] = Run(bodies[body], gaits[gait], steps[step], seconds);
    // Each run as it ends, on stderr: a long study shows what it has so far.
    const std::lock_guard<std::mutex> lock(progress);
    std::fprintf(stderr, "done: %.1f ms, %s, %s: %+.4f mm (leading edge %+.4f mm), %.0f s%s%s\n", steps[step] * 1e3,
                 bodies[body].name.c_str(), gaits[gait].name.c_str(), scores[i].fitness_m * 1e3,
                 scores[i].edge_m * 1e3, scores[i].wall_s, scores[i].failure.empty() ? "" : ", ",
                 scores[i].failure.c_str());
  });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto at = [&](int step, int body, int gait) -> const Score& {
    return scores[step * per_step + body * static_cast<int>(gaits.size()) + gait];
  };

  const int finest = static_cast<int>(bodies.size()) - 1;
  for (size_t step = 0; step < steps.size(); ++step) {
    std::printf("\nstep %.1f ms, %.0f s a gait: centre-of-mass travel (the fitness), mm; leading edge in brackets\n",
                steps[step] * 1e3, seconds);
    std::printf("%-20s", "gait");
    for (const Body& b : bodies) std::printf(" %22s", b.name.c_str());
    std::printf("   default vs finest\n");
    int within = 0;
    std::vector<double> coarse, fine;
    for (size_t g = 0; g < gaits.size(); ++g) {
      std::printf("%-20s", gaits[g].name.c_str());
      for (size_t b = 0; b < bodies.size(); ++b) {
        const Score& s = at(static_cast<int>(step), static_cast<int>(b), static_cast<int>(g));
        if (!s.failure.empty()) {
          std::printf(" %22s", "blew up");
        } else {
          std::printf("   %+8.3f (%+8.3f)", s.fitness_m * 1e3, s.edge_m * 1e3);
        }
      }
      const Score& d = at(static_cast<int>(step), 0, static_cast<int>(g));
      const Score& f = at(static_cast<int>(step), finest, static_cast<int>(g));
      const bool ok = Within(d.fitness_m, f.fitness_m, small_m, 0.10);
      within += ok ? 1 : 0;
      coarse.push_back(d.fitness_m);
      fine.push_back(f.fitness_m);
      std::printf("   %s%s\n", Change(d.fitness_m, f.fitness_m, small_m).c_str(), ok ? "" : "  (outside)");
    }
    std::printf("within 10%% (or %.3f mm) of the finest: %d of %zu gaits; Spearman %.3f\n", small_m * 1e3, within,
                gaits.size(), RankCorrelation(coarse, fine));
    for (size_t b = 0; b < bodies.size(); ++b) {
      const Score& forward = at(static_cast<int>(step), static_cast<int>(b), 0);
      const Score& backward = at(static_cast<int>(step), static_cast<int>(b), 1);
      double sim = 0, spent = 0;
      for (size_t g = 0; g < gaits.size(); ++g) {
        sim += at(static_cast<int>(step), static_cast<int>(b), static_cast<int>(g)).simulated_s;
        spent += at(static_cast<int>(step), static_cast<int>(b), static_cast<int>(g)).wall_s;
      }
      std::printf("  %-8s waves' centre of mass %+.3f / %+.3f mm (asymmetry %.1f%%), contraction %.3f mm, "
                  "%.2f wall s per simulated s\n",
                  bodies[b].name.c_str(), forward.fitness_m * 1e3, backward.fitness_m * 1e3,
                  100 * (forward.fitness_m + backward.fitness_m) / (0.5 * (forward.fitness_m - backward.fitness_m)),
                  forward.contraction_m * 1e3, spent / sim);
    }
  }
  if (half_step) {
    std::printf("\nhalf the step (%.1f ms) against %.1f ms, per body: largest change over the gait set\n",
                steps[1] * 1e3, steps[0] * 1e3);
    for (size_t b = 0; b < bodies.size(); ++b) {
      double worst = 0;
      std::string which;
      for (size_t g = 0; g < gaits.size(); ++g) {
        const double a = at(0, static_cast<int>(b), static_cast<int>(g)).fitness_m,
                     h = at(1, static_cast<int>(b), static_cast<int>(g)).fitness_m;
        const double change = std::abs(h) < small_m ? 0.0 : std::abs(a - h) / std::abs(h);
        if (change > worst) {
          worst = change;
          which = gaits[g].name;
        }
      }
      std::printf("  %-8s %.1f%% (%s)\n", bodies[b].name.c_str(), 100 * worst, which.c_str());
    }
  }
  std::printf("\n%zu runs in %.0f s on %d threads\n", scores.size(), wall, threads);
  return 0;
}
