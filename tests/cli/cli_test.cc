// The softlab executable as a user meets it: exit codes, one-line errors, help,
// and no output file left behind by a failed run.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "common/run_command.h"
#include "common/sanitized.h"
#include "common/shared_data.h"
#include "common/temp_folder.h"
#include "meshing/procedural.h"
#include "softlab/core/sha256.h"
#include "softlab/validate/mocap.h"

namespace {

using softlab::testing::Outcome;

Outcome Softlab(const std::string& arguments) {
  return softlab::testing::RunCommand(std::string(SOFTLAB_BIN) + " " + arguments);
}

bool Exists(const std::string& path) {
  struct stat info;
  return stat(path.c_str(), &info) == 0;
}

std::string TempFolder() { return softlab::testing::MakeTempFolder("cli_test"); }

int CountLines(const std::string& text) {
  int lines = 0;
  for (char c : text) lines += c == '\n';
  return lines;
}

// Bad input: exit 1, one line holding `message`, and nothing at `output`.
void ExpectOneLineError(const Outcome& run, const std::string& message, const std::string& output) {
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find(message), std::string::npos) << run.out;
  EXPECT_EQ(CountLines(run.out), 1) << run.out;
  EXPECT_FALSE(Exists(output)) << output;
}

TEST(CliTest, HelpListsCommandsAndVersionPrints) {
  const Outcome help = Softlab("--help");
  EXPECT_EQ(help.exit_code, 0);
  for (const char* command : {"mesh", "stretch", "sweep", "demo", "evolve", "replay", "period-sweep", "mocap", "validate"}) {
    EXPECT_NE(help.out.find(command), std::string::npos) << command;
  }
  const Outcome version = Softlab("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_EQ(version.out.rfind("softlab ", 0), 0u) << version.out;
  const Outcome stretch_help = Softlab("stretch --help");
  EXPECT_EQ(stretch_help.exit_code, 0);
  EXPECT_NE(stretch_help.out.find("--youngs TEXT=69kPa"), std::string::npos) << stretch_help.out;
}

TEST(CliTest, UsageErrorsExitTwoWithOneLine) {
  const Outcome unknown = Softlab("stretch --no-such-flag -o x.csv");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_EQ(unknown.out.rfind("softlab: error: ", 0), 0u) << unknown.out;
  EXPECT_EQ(CountLines(unknown.out), 1) << unknown.out;
  EXPECT_EQ(Softlab("").exit_code, 2);
  EXPECT_EQ(Softlab("stretch").exit_code, 2);  // -o is required
}

TEST(CliTest, BadInputExitsOneNamingTheProblem) {
  const std::string folder = TempFolder();
  const std::string out = folder + "/curve.csv";
  struct Case {
    std::string flags;
    std::string expected;
  };
  for (const Case& c : std::vector<Case>{
           {"--load 10kN", "--load: unknown unit 'kN' in '10kN'"},
           {"--poisson 0.5", "Poisson ratio must be in (-1, 0.5) (got 0.5)"},
           {"--specimen 0x5x20cm", "--specimen: size '0cm' in '0x5x20cm' must be positive"},
           {"--density 0", "density must be positive (got 0 kg/m^3)"},
           {"--load -1g", "load must be zero or positive (got -0.001 kg)"},
           {"--model abc", "unknown model 'abc' (expected fem, softlab-fem or pbd)"},
       }) {
    const Outcome run = Softlab("stretch " + c.flags + " -o " + out);
    EXPECT_EQ(run.exit_code, 1) << c.flags << ": " << run.out;
    EXPECT_EQ(run.out.rfind("softlab: error: ", 0), 0u) << run.out;
    EXPECT_NE(run.out.find(c.expected), std::string::npos) << run.out;
    EXPECT_EQ(CountLines(run.out), 1) << run.out;
    EXPECT_FALSE(Exists(out)) << c.flags;
  }
  std::system(("rm -rf " + folder).c_str());
}

TEST(CliTest, UnwritableOutputFailsBeforeSimulating) {
  const Outcome run = Softlab("stretch --duration 30s -o /nonexistent-folder/curve.csv");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.out,
            "softlab: error: cannot write '/nonexistent-folder/curve.csv': folder "
            "'/nonexistent-folder' does not exist\n");
}

TEST(CliTest, StretchWritesCurveSummaryAndPlot) {
  const std::string folder = TempFolder();
  const Outcome run = Softlab("stretch --model pbd --stiffness 0.5 --duration 200ms -o " + folder +
                          "/curve.csv --summary " + folder + "/summary.json --plot " + folder +
                          "/curve.png");
  EXPECT_EQ(run.exit_code, 0) << run.out;
  EXPECT_TRUE(Exists(folder + "/curve.csv"));
  EXPECT_TRUE(Exists(folder + "/summary.json"));
  EXPECT_TRUE(Exists(folder + "/curve.png"));
  std::system(("rm -rf " + folder).c_str());
}

// softlab's FEM body through the command line: the same sheet as Bullet's
// FEM to 1% (tests/sim/fem_body_test.cc holds the physics), with its solver
// statistics in the summary.
TEST(CliTest, StretchOnSoftlabFemAgreesWithBulletFem) {
  const std::string folder = TempFolder();
  double elongation[2];
  for (int k = 0; k < 2; ++k) {
    const std::string model = k == 0 ? "softlab-fem" : "fem";
    const Outcome run = Softlab("stretch --model " + model + " --resolution 4 --until-settled -o " + folder + "/" +
                                model + ".csv --summary " + folder + "/" + model + ".json");
    ASSERT_EQ(run.exit_code, 0) << run.out;
    const nlohmann::json summary = nlohmann::json::parse(softlab::testing::ReadText(folder + "/" + model + ".json"));
    elongation[k] = summary["elongation_m"].get<double>();
    EXPECT_EQ(summary.contains("iterations_per_step"), k == 0);
  }
  EXPECT_NEAR(elongation[0] / elongation[1], 1.0, 0.01);
  std::system(("rm -rf " + folder).c_str());
}

TEST(CliTest, BlownUpRunWritesNothing) {
  const std::string folder = TempFolder();
  const Outcome run = Softlab("stretch --youngs 1kPa --load 20kg --dt 20ms --duration 1s -o " +
                          folder + "/curve.csv");
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("blew up"), std::string::npos) << run.out;
  EXPECT_FALSE(Exists(folder + "/curve.csv"));
  std::system(("rm -rf " + folder).c_str());
}

TEST(CliTest, SweepWritesFigureSix) {
  const std::string folder = TempFolder();
  const Outcome run = Softlab("sweep --figure 6 --model pbd --values 0.2,1 --duration 200ms -o " +
                          folder + " --threads 2");
  EXPECT_EQ(run.exit_code, 0) << run.out;
  EXPECT_TRUE(Exists(folder + "/fig6_pbd.csv"));
  EXPECT_TRUE(Exists(folder + "/fig6_pbd.png"));
  std::system(("rm -rf " + folder).c_str());
}

using softlab::testing::ReadText;

TEST(CliMeshTest, MeshesAnObjWithReportAndUnits) {
  const std::string folder = TempFolder();
  // A 50 x 20 x 10 mm box, in millimetres.
  softlab::testing::WriteObj(softlab::testing::Box(50, 20, 10), folder + "/box.obj");
  const Outcome run = Softlab("mesh " + folder + "/box.obj --units mm -o " + folder + "/box.vtk --report " +
                              folder + "/q.json");
  EXPECT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("dihedral angles"), std::string::npos) << run.out;
  const nlohmann::json report = nlohmann::json::parse(ReadText(folder + "/q.json"));
  for (const char* key : {"vertices", "tets", "boundary_faces", "min_dihedral_deg", "max_dihedral_deg",
                          "max_radius_edge_ratio", "mean_radius_edge_ratio", "slivers_below_10deg",
                          "tets_below_15deg", "min_dihedral_histogram_5deg", "inverted_tets", "mesh_volume_m3",
                          "surface_volume_m3", "volume_error_percent", "seconds"}) {
    EXPECT_TRUE(report.contains(key)) << key;
  }
  // The histogram counts every tet once, in the bin of its smallest dihedral angle.
  int counted = 0, below_15 = 0;
  const nlohmann::json& histogram = report["min_dihedral_histogram_5deg"];
  ASSERT_EQ(histogram.size(), 18u);
  for (size_t bin = 0; bin < histogram.size(); ++bin) {
    counted += histogram[bin].get<int>();
    if (bin < 3) below_15 += histogram[bin].get<int>();
  }
  EXPECT_EQ(counted, report["tets"].get<int>());
  EXPECT_EQ(below_15, report["tets_below_15deg"].get<int>());
  // The box's 12 edges are one crease, protected; no tet under 10 degrees, so no warning.
  EXPECT_NE(run.out.find("(1 of 1 creases;"), std::string::npos) << run.out;
  EXPECT_EQ(run.out.find("warning"), std::string::npos) << run.out;
  // Without the sliver optimisers the same box keeps slivers, and says so in one line.
  const Outcome slivers = Softlab("mesh " + folder + "/box.obj --units mm --no-exude --no-peel --no-improve -o " +
                                  folder + "/slivers.vtk");
  EXPECT_EQ(slivers.exit_code, 0) << slivers.out;
  EXPECT_NE(slivers.out.find("softlab: warning: "), std::string::npos) << slivers.out;
  EXPECT_NE(slivers.out.find("have a dihedral angle under 10 degrees"), std::string::npos) << slivers.out;
  EXPECT_NEAR(report["mesh_volume_m3"].get<double>(), 1e-5, 1e-12);  // metres inside
  EXPECT_EQ(report["inverted_tets"].get<int>(), 0);
  // The same input gives the same bytes.
  EXPECT_EQ(Softlab("mesh " + folder + "/box.obj --units mm -o " + folder + "/again.vtk").exit_code, 0);
  EXPECT_EQ(ReadText(folder + "/box.vtk"), ReadText(folder + "/again.vtk"));
  // Every output format by extension; TetGen writes three files.
  for (const char* name : {"box.node", "box.tet", "box.mesh", "box.msh"}) {
    EXPECT_EQ(Softlab("mesh " + folder + "/box.obj --units mm -o " + folder + "/" + name).exit_code, 0) << name;
    EXPECT_TRUE(Exists(folder + "/" + name)) << name;
  }
  EXPECT_TRUE(Exists(folder + "/box.ele"));
  EXPECT_TRUE(Exists(folder + "/box.face"));
  std::system(("rm -rf " + folder).c_str());
}

TEST(CliMeshTest, RefineAndMirrorShapeTheMeshAndBadOrHugeFieldsAreRefusedWithoutOutput) {
  const std::string folder = TempFolder();
  softlab::testing::WriteObj(softlab::testing::Box(50, 20, 10), folder + "/box.obj");
  const std::string mesh = "mesh " + folder + "/box.obj --units mm --size 5mm -o " + folder + "/";
  const Outcome uniform = Softlab(mesh + "uniform.vtk --report " + folder + "/u.json");
  const Outcome graded = Softlab(mesh + "graded.vtk --refine plane:z=0:1mm:0.5 --refine box:0,0,0,5,20,10:1mm "
                                 "--report " + folder + "/g.json");
  ASSERT_EQ(graded.exit_code, 0) << graded.out;
  EXPECT_NE(graded.out.find("refine: plane z = 0 mm, 1 mm, grading 0.5\nrefine: box [0, 0, 0] to [5, 20, 10] mm, "
                            "1 mm, grading 0.5\n"),
            std::string::npos)
      << graded.out;
  const Outcome mirrored = Softlab(mesh + "mirrored.vtk --mirror x=25 --refine plane:x=0:1mm");
  ASSERT_EQ(mirrored.exit_code, 0) << mirrored.out;
  EXPECT_NE(mirrored.out.find("mirror: the part below x = 25 mm meshed and reflected\n"), std::string::npos)
      << mirrored.out;
  const int uniform_tets = nlohmann::json::parse(ReadText(folder + "/u.json"))["tets"].get<int>();
  EXPECT_GT(nlohmann::json::parse(ReadText(folder + "/g.json"))["tets"].get<int>(), 4 * uniform_tets);
  for (const auto& [flags, expected] : std::vector<std::pair<std::string, std::string>>{
           {"--refine plane:q=0:1mm", "--refine: 'plane:q=0:1mm': a plane is AXIS=VALUE, AXIS one of x, y, z"},
           {"--mirror x=10", "mesh: the surface is not symmetric about the mirror planes"},
           {"--refine box:0,0,0,50,20,10:0.05mm",
            "mesh: the size field needs about 44444444"},
       }) {
    const Outcome run = Softlab(mesh + "bad.vtk " + flags);
    EXPECT_EQ(run.exit_code, 1) << run.out;
    EXPECT_NE(run.out.find(expected), std::string::npos) << run.out;
    EXPECT_FALSE(Exists(folder + "/bad.vtk")) << flags;
  }
}

TEST(CliMeshTest, BrokenSurfacesFailClearlyWithoutOutput) {
  const std::string folder = TempFolder();
  softlab::testing::WriteObj(softlab::testing::Box(1, 1, 1, 0, 2), folder + "/open.obj");
  softlab::testing::WriteObj(softlab::testing::IntersectingBoxes(), folder + "/crossing.obj");
  softlab::testing::WriteObj(softlab::testing::InwardBox(), folder + "/inward.obj");
  std::ofstream(folder + "/empty.obj").close();
  struct Case {
    std::string file, expected;
  };
  for (const Case& c : std::vector<Case>{
           {"open.obj", "open.obj: cannot mesh: 4 boundary edges (the surface is open) (try --repair wrap)"},
           {"crossing.obj", "pairs of self-intersecting faces (try --repair wrap)"},
           {"inward.obj", "faces point inward"},
           {"empty.obj", "empty.obj: file is empty"},
           {"missing.obj", "cannot read"},
       }) {
    const Outcome run = Softlab("mesh " + folder + "/" + c.file + " -o " + folder + "/out.vtk");
    EXPECT_EQ(run.exit_code, 1) << c.file << ": " << run.out;
    EXPECT_NE(run.out.find(c.expected), std::string::npos) << run.out;
    EXPECT_EQ(CountLines(run.out), 1) << run.out;
    EXPECT_FALSE(Exists(folder + "/out.vtk")) << c.file;
  }
  // Repairs: orientation by soup repair, the hole by wrapping.
  EXPECT_EQ(Softlab("mesh " + folder + "/inward.obj --repair -o " + folder + "/fixed.vtk").exit_code, 0);
  const Outcome wrapped =
      Softlab("mesh " + folder + "/open.obj --repair wrap --wrap-alpha 1.5 -o " + folder + "/wrapped.vtk");
  EXPECT_EQ(wrapped.exit_code, 0) << wrapped.out;
  EXPECT_NE(wrapped.out.find("repair: replaced the surface by its alpha wrap"), std::string::npos);
  EXPECT_EQ(Softlab("mesh " + folder + "/inward.obj --size 0 --units inch -o " + folder + "/x.vtk").exit_code, 1);
  // The real broken meshes: refused with their defect, nothing written.
  const std::string real = softlab::testing::SharedDataDir("meshes");
  if (!real.empty()) {
    for (const char* name : {"cube-ouvert.off", "hedra_open.off", "pig.off", "cow.obj"}) {
      const Outcome run = Softlab("mesh " + real + "/" + name + " -o " + folder + "/real.vtk");
      EXPECT_EQ(run.exit_code, 1) << name << ": " << run.out;
      EXPECT_NE(run.out.find("cannot mesh"), std::string::npos) << run.out;
      EXPECT_FALSE(Exists(folder + "/real.vtk")) << name;
    }
  }
  std::system(("rm -rf " + folder).c_str());
}

TEST(CliCalibrateTest, TensileFitWritesMaterialThatStretchUses) {
  const std::string folder = TempFolder();
  // A Neo-Hookean curve with C10 = 10 kPa (E = 60 kPa), in MPa.
  {
    std::ofstream csv(folder + "/curve.csv");
    csv << "Engineering Strain;Engineering Stress (MPa)\n";
    for (int i = 1; i <= 20; ++i) {
      const double stretch = 1.0 + 0.05 * i;
      csv << stretch - 1.0 << ";" << 2 * 0.010 * (stretch - 1.0 / (stretch * stretch)) << "\n";
    }
  }
  const Outcome run = Softlab("calibrate " + folder + "/curve.csv -o " + folder + "/material.json --plot " + folder +
                              "/fit.png");
  EXPECT_EQ(run.exit_code, 0) << run.out;
  const nlohmann::json material = nlohmann::json::parse(ReadText(folder + "/material.json"));
  EXPECT_EQ(material["format"], "softlab.material/1");
  EXPECT_NEAR(material["youngs_modulus_pa"].get<double>(), 60e3, 1.0);
  for (const char* key : {"name", "density_kg_m3", "youngs_modulus_sigma_pa", "poisson_ratio", "damping",
                          "damping_sigma", "model", "parameters", "rmse", "r2", "sources", "simulators"}) {
    EXPECT_TRUE(material.contains(key)) << key;
  }
  EXPECT_EQ(material["sources"][0]["sha256"].get<std::string>().size(), 64u);
  EXPECT_TRUE(Exists(folder + "/fit.png"));
  // stretch --material takes E from the file; --youngs still overrides it.
  const Outcome stretch = Softlab("stretch --material " + folder + "/material.json --duration 50ms -o " + folder +
                                  "/c.csv --summary " + folder + "/s.json");
  EXPECT_EQ(stretch.exit_code, 0) << stretch.out;
  const nlohmann::json summary = nlohmann::json::parse(ReadText(folder + "/s.json"));
  EXPECT_NEAR(summary["inputs"]["youngs_modulus_pa"].get<double>(), 60e3, 1.0);
  EXPECT_EQ(Softlab("stretch --material " + folder + "/material.json --youngs 100kPa --duration 50ms -o " + folder +
                    "/c.csv --summary " + folder + "/s.json").exit_code, 0);
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(ReadText(folder + "/s.json"))["inputs"]["youngs_modulus_pa"].get<double>(),
                   100e3);
  // Bad inputs: one line, exit 1, no output.
  std::ofstream(folder + "/bad.csv") << "strain,stress_MPa\n0.1,0.01\n0.2,x\n";
  const Outcome bad = Softlab("calibrate " + folder + "/bad.csv -o " + folder + "/bad.json");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.out.find("bad.csv:3: column 'stress_MPa': 'x' is not a number"), std::string::npos) << bad.out;
  EXPECT_FALSE(Exists(folder + "/bad.json"));
  EXPECT_EQ(Softlab("calibrate " + folder + "/curve.csv --model foo -o " + folder + "/x.json").exit_code, 1);
  std::ofstream(folder + "/not.json") << "{\"format\": \"other\"}";
  const Outcome wrong = Softlab("stretch --material " + folder + "/not.json -o " + folder + "/c2.csv");
  EXPECT_EQ(wrong.exit_code, 1);
  EXPECT_NE(wrong.out.find("not a softlab material file"), std::string::npos) << wrong.out;
  std::system(("rm -rf " + folder).c_str());
}

TEST(CliCalibrateTest, CreepFitOnBothFemBodiesAndPbdBridgeFromACurveOfKnownMaterial) {
  const std::string folder = TempFolder();
  // A hanging-weight curve of a 69 kPa, 0.02 s sheet, made by the simulator itself.
  ASSERT_EQ(Softlab("stretch --model fem --resolution 4 --dt 10ms --duration 1s -o " + folder + "/creep.csv").exit_code, 0);
  // 64 position iterations: 16 cannot make links as stiff as 69 kPa at dt 10 ms.
  // (Without the discretisation estimate: its systematic parts are then unknown, null.)
  const Outcome run = Softlab("calibrate " + folder + "/creep.csv --kind creep --resolution 4 --dt 10ms --sim pbd "
                              "--iterations 64 --no-discretisation -o " + folder + "/material.json");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  const nlohmann::json material = nlohmann::json::parse(ReadText(folder + "/material.json"));
  EXPECT_NEAR(material["youngs_modulus_pa"].get<double>() / 69e3, 1.0, 0.02);
  EXPECT_NEAR(material["damping"].get<double>() / 0.02, 1.0, 0.1);
  EXPECT_TRUE(material["youngs_modulus_systematic_pa"].is_null());
  EXPECT_TRUE(material["youngs_modulus_total_sigma_pa"].is_null());
  EXPECT_TRUE(material["discretisation"].is_null());
  EXPECT_EQ(run.out.find("(discretisation:"), std::string::npos) << run.out;
  // --sim softlab-fem fits the same curve (made by Bullet's fem) on softlab's
  // own body: the same material, so the same E within the fit's 2%.
  const Outcome own = Softlab("calibrate " + folder + "/creep.csv --kind creep --resolution 4 --dt 10ms "
                              "--sim softlab-fem -o " + folder + "/own.json");
  ASSERT_EQ(own.exit_code, 0) << own.out;
  const nlohmann::json own_material = nlohmann::json::parse(ReadText(folder + "/own.json"));
  EXPECT_EQ(own_material["model"].get<std::string>(), "softlab-fem-creep");
  EXPECT_NEAR(own_material["youngs_modulus_pa"].get<double>() / 69e3, 1.0, 0.02);
  EXPECT_NEAR(own_material["damping"].get<double>() / 0.02, 1.0, 0.1);
  // The discretisation estimate: printed beside the statistical sigma, and
  // its systematic parts and totals in the file, the sigma kept as it was.
  EXPECT_NE(own.out.find("youngs_modulus_pa = "), std::string::npos) << own.out;
  EXPECT_NE(own.out.find("(statistical) +/- "), std::string::npos) << own.out;
  EXPECT_NE(own.out.find("the values are the fit at resolution 4, dt 10 ms; refitted at resolution 6, resolution 8, "
                         "dt 5 ms, dt 2.5 ms: "), std::string::npos) << own.out;
  const double sigma = own_material["youngs_modulus_sigma_pa"].get<double>();
  const double systematic = own_material["youngs_modulus_systematic_pa"].get<double>();
  EXPECT_GT(systematic, sigma) << "a resolution-4 sheet's mesh error exceeds its noise-free fit's sigma";
  EXPECT_NEAR(own_material["youngs_modulus_total_sigma_pa"].get<double>(), std::hypot(sigma, systematic),
              1e-9 * systematic);
  EXPECT_GT(own_material["damping_total_sigma"].get<double>(), own_material["damping_sigma"].get<double>());
  const nlohmann::json& estimate = own_material["discretisation"];
  EXPECT_EQ(estimate["fitted_at"]["resolution"].get<int>(), 4);
  EXPECT_EQ(estimate["levels"].size(), 4u);
  EXPECT_EQ(estimate["levels"][1]["resolution"].get<int>(), 8);
  EXPECT_DOUBLE_EQ(estimate["levels"][3]["dt_s"].get<double>(), 0.0025);
  EXPECT_NEAR(estimate["parameters"]["youngs_modulus_pa"]["systematic"].get<double>(), systematic, 1e-9 * systematic);
  EXPECT_GT(estimate["parameters"]["youngs_modulus_pa"]["extrapolated"].get<double>(),
            own_material["youngs_modulus_pa"].get<double>()) << "finer sheets are softer";
  const Outcome bad_sim = Softlab("calibrate " + folder + "/creep.csv --kind creep --sim softlab -o " + folder +
                                  "/x.json");
  EXPECT_EQ(bad_sim.exit_code, 1);
  EXPECT_NE(bad_sim.out.find("unknown --sim 'softlab' (expected none, fem, softlab-fem or pbd)"), std::string::npos)
      << bad_sim.out;
  EXPECT_FALSE(Exists(folder + "/x.json"));
  const nlohmann::json& pbd = material["simulators"]["pbd"];
  ASSERT_TRUE(pbd.is_object());
  EXPECT_GT(pbd["stiffness"].get<double>(), 0.0);
  EXPECT_EQ(pbd["iterations"].get<int>(), 64);
  // stretch --model pbd with the bridge's parameters lands on the measured length.
  const Outcome pbd_run = Softlab("stretch --material " + folder + "/material.json --model pbd --duration 1s -o " +
                                  folder + "/pbd.csv --summary " + folder + "/pbd.json");
  ASSERT_EQ(pbd_run.exit_code, 0) << pbd_run.out;
  const double final_pbd = nlohmann::json::parse(ReadText(folder + "/pbd.json"))["final_length_m"].get<double>();
  std::ifstream curve(folder + "/creep.csv");
  std::string line, last;
  while (std::getline(curve, line)) last = line;
  const double final_fem = std::stod(last.substr(last.find(',') + 1));
  EXPECT_NEAR(final_pbd, final_fem, 0.02 * (final_fem - 0.2)) << pbd_run.out;
  // A ring-down: zeta 0.05 at 9 Hz about 204 mm.
  {
    std::ofstream ring(folder + "/ring.csv");
    ring << "time_s,length_mm\n";
    const double omega = 2 * M_PI * 9.0, zeta = 0.05;
    for (int i = 0; i < 300; ++i) {
      const double t = 0.002 * i;
      ring << t << "," << 204.0 + 4.0 * std::exp(-zeta * omega * t) * std::cos(omega * std::sqrt(1 - zeta * zeta) * t)
           << "\n";
    }
  }
  const Outcome ring = Softlab("calibrate " + folder + "/ring.csv --kind ringdown -o " + folder + "/r.json --plot " +
                               folder + "/r.png");
  ASSERT_EQ(ring.exit_code, 0) << ring.out;
  EXPECT_NE(ring.out.find("damping ratio 0.05"), std::string::npos) << ring.out;
  const nlohmann::json rd = nlohmann::json::parse(ReadText(folder + "/r.json"));
  EXPECT_NEAR(rd["damping"].get<double>(), 2 * 0.05 / (2 * M_PI * 9.0), 1e-5);
  EXPECT_TRUE(rd["youngs_modulus_pa"].is_null());
  EXPECT_TRUE(Exists(folder + "/r.png"));
  std::system(("rm -rf " + folder).c_str());
}

// A tiny evolution: short periods, one scored period, no warm-up.
const char* kTinyEvolve =
    "evolve --population 6 --elites 2 --periods 1 --warmup-periods 0 --settle 0.1s "
    "--period-range 0.2s:0.4s --quiet --seed 3";

TEST(CliTest, EvolveReplayAndPeriodSweepWriteTheirFiles) {
  const std::string folder = TempFolder();
  const std::string run = folder + "/run";
  const Outcome evolve = Softlab(std::string(kTinyEvolve) + " --generations 2 -o " + run);
  ASSERT_EQ(evolve.exit_code, 0) << evolve.out;
  EXPECT_EQ(CountLines(ReadText(run + "/log.csv")), 3);
  EXPECT_EQ(ReadText(run + "/log.csv").rfind("generation,best,mean,median,std,evaluations,failures,rescored,wall_s\n", 0), 0u);
  const nlohmann::json best = nlohmann::json::parse(ReadText(run + "/best.json"));
  EXPECT_EQ(best["format"], "softlab.genome/1");
  EXPECT_EQ(best["gait"]["actuators"].size(), 4u);
  // The elites scored again at half the step, the best's two scores printed.
  EXPECT_NE(evolve.out.find("mm per period at the 4 ms step, "), std::string::npos) << evolve.out;  // softlab-rigid's
  EXPECT_NE(evolve.out.find(" at 2 ms ("), std::string::npos) << evolve.out;
  EXPECT_EQ(best["evaluation"]["model"], "softlab-rigid");
  EXPECT_NE(evolve.out.find("; its fitness is the lower"), std::string::npos) << evolve.out;
  EXPECT_TRUE(best.contains("fitness_rescored")) << best.dump();
  EXPECT_EQ(best["fitness"].get<double>(),
            std::min(best["fitness_scored"].get<double>(), best["fitness_rescored"].get<double>()));
  // A second fresh run into the same folder is refused; --resume extends it.
  const Outcome again = Softlab(std::string(kTinyEvolve) + " --generations 2 -o " + run);
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.out.find("already holds a run"), std::string::npos) << again.out;
  // Resuming with another step check is refused: the elites were scored otherwise.
  const Outcome other = Softlab(std::string(kTinyEvolve) + " --generations 3 --resume --step-check best -o " + run);
  EXPECT_EQ(other.exit_code, 1) << other.out;
  EXPECT_NE(other.out.find("/options/rescore_elites: the run used true"), std::string::npos) << other.out;
  const Outcome more = Softlab(std::string(kTinyEvolve) + " --generations 3 --resume -o " + run);
  ASSERT_EQ(more.exit_code, 0) << more.out;
  EXPECT_NE(more.out.find("resumed from generation 2"), std::string::npos) << more.out;
  EXPECT_EQ(CountLines(ReadText(run + "/log.csv")), 4);
  // Without the check: no rescoring, no line. With best, the line at the end alone.
  const Outcome unchecked = Softlab(std::string(kTinyEvolve) + " --generations 1 --no-step-check -o " + folder + "/u");
  ASSERT_EQ(unchecked.exit_code, 0) << unchecked.out;
  EXPECT_EQ(unchecked.out.find("step check"), std::string::npos) << unchecked.out;
  EXPECT_FALSE(nlohmann::json::parse(ReadText(folder + "/u/best.json")).contains("fitness_rescored"));
  const Outcome best_only = Softlab(std::string(kTinyEvolve) + " --generations 1 --step-check best -o " + folder + "/b");
  ASSERT_EQ(best_only.exit_code, 0) << best_only.out;
  EXPECT_NE(best_only.out.find(" at 2 ms ("), std::string::npos) << best_only.out;
  // Bullet's engine, at its own default step; the genome says which it ran on.
  const Outcome bullet = Softlab(std::string(kTinyEvolve) + " --generations 1 --model bullet -o " + folder + "/bt");
  ASSERT_EQ(bullet.exit_code, 0) << bullet.out;
  EXPECT_NE(bullet.out.find("mm per period at the 0.5 ms step, "), std::string::npos) << bullet.out;
  const nlohmann::json bullet_best = nlohmann::json::parse(ReadText(folder + "/bt/best.json"));
  EXPECT_FALSE(bullet_best["evaluation"].contains("model"));  // as every genome before softlab-rigid
  const Outcome bullet_replay = Softlab("replay " + folder + "/bt/best.json --periods 1 -o " + folder + "/bt.csv");
  ASSERT_EQ(bullet_replay.exit_code, 0) << bullet_replay.out;
  EXPECT_EQ(bullet_replay.out.find("warning"), std::string::npos) << bullet_replay.out;
  EXPECT_EQ(best_only.out.find("its fitness is the lower"), std::string::npos) << best_only.out;

  // Replay: 100 Hz markers over settle + 2 periods, and a video.
  const Outcome replay = Softlab("replay " + run + "/best.json --periods 2 -o " + folder + "/trace.csv --video " +
                                 folder + "/gait.avi");
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  const std::string trace = ReadText(folder + "/trace.csv");
  EXPECT_EQ(trace.rfind("time_s,M1_x,M1_y,M1_z,M2_x", 0), 0u);
  // (best.json of the resumed run)
  const double period = nlohmann::json::parse(ReadText(run + "/best.json"))["gait"]["period_s"].get<double>();
  EXPECT_NEAR(CountLines(trace) - 1, std::floor((0.1 + 2 * period) * 100) + 1, 1.5);
  struct stat video;
  ASSERT_EQ(stat((folder + "/gait.avi").c_str(), &video), 0);
  EXPECT_GT(video.st_size, 10000);
  // --check-step scores the gait again at half the step and prints both; past the tolerance it fails
  // with one line naming the genome. A replay at another step than the genome's is a warning.
  const std::string check = "replay " + run + "/best.json --periods 1 -o " + folder + "/t2.csv --check-step";
  const Outcome loose = Softlab(check + " --step-tolerance 100");
  ASSERT_EQ(loose.exit_code, 0) << loose.out;
  EXPECT_NE(loose.out.find("replay: step check: "), std::string::npos) << loose.out;
  EXPECT_NE(loose.out.find(" mm per period at the 4 ms step, "), std::string::npos) << loose.out;
  EXPECT_NE(loose.out.find(" at 2 ms ("), std::string::npos) << loose.out;
  EXPECT_EQ(loose.out.find("warning"), std::string::npos) << loose.out;
  const Outcome strict = Softlab(check + " --step-tolerance 1e-12 --dt 1ms");
  EXPECT_EQ(strict.exit_code, 1) << strict.out;
  EXPECT_NE(strict.out.find("best.json: evolved at a 4 ms step, replayed at 1 ms"), std::string::npos) << strict.out;
  EXPECT_NE(strict.out.find(" at the 1 ms step, "), std::string::npos) << strict.out;
  EXPECT_NE(strict.out.find("best.json: halving the step changes the score by "), std::string::npos) << strict.out;
  const Outcome alone = Softlab("replay " + run + "/best.json -o " + folder + "/t3.csv --step-tolerance 0.1");
  EXPECT_EQ(alone.exit_code, 2) << alone.out;
  EXPECT_NE(alone.out.find("--step-tolerance needs --check-step"), std::string::npos) << alone.out;
  EXPECT_FALSE(Exists(folder + "/t3.csv"));

  const Outcome sweep = Softlab("period-sweep " + run + "/hall_of_fame.json --entry 2 --scales 0.5:1.5:0.5 -o " +
                                folder + "/sweep.csv --plot " + folder + "/sweep.png");
  ASSERT_EQ(sweep.exit_code, 0) << sweep.out;
  EXPECT_EQ(CountLines(ReadText(folder + "/sweep.csv")), 4);
  EXPECT_TRUE(Exists(folder + "/sweep.png"));
  std::system(("rm -rf " + folder).c_str());
}

TEST(CliTest, GaitCommandsRejectBadInputWithOneLine) {
  const std::string folder = TempFolder();
  const Outcome robot = Softlab("evolve --robot walrus -o " + folder + "/run");
  EXPECT_EQ(robot.exit_code, 1);
  EXPECT_NE(robot.out.find("no robot file or bundled robot 'walrus' (bundled: caterpillar, pneumatic"), std::string::npos)
      << robot.out;
  EXPECT_FALSE(Exists(folder + "/run/checkpoint.json"));
  // A genome with the wrong number of actuators.
  {
    std::ofstream genome(folder + "/short.json");
    genome << R"({"format": "softlab.genome/1", "robot": "pneumatic",
                  "gait": {"period_s": 1.0, "actuators": [{"name": "chamber1", "on": 0.1, "off": 0.5}]}})";
  }
  const Outcome replay = Softlab("replay " + folder + "/short.json -o " + folder + "/trace.csv");
  EXPECT_EQ(replay.exit_code, 1);
  EXPECT_NE(replay.out.find("short.json: /gait/actuators: switches 1 actuators; robot 'pneumatic' has 4"),
            std::string::npos)
      << replay.out;
  EXPECT_EQ(CountLines(replay.out), 1) << replay.out;
  EXPECT_FALSE(Exists(folder + "/trace.csv"));
  const Outcome range = Softlab("evolve --period-range 2s:1s -o " + folder + "/run2");
  EXPECT_EQ(range.exit_code, 1);
  EXPECT_NE(range.out.find("the period range must be 0 < min < max"), std::string::npos) << range.out;
  ExpectOneLineError(Softlab("evolve --selection tournament -o " + folder + "/run3"),
                     "unknown selection 'tournament' (roulette, rank)", folder + "/run3");
  ExpectOneLineError(Softlab("evolve --model ode -o " + folder + "/run6"),
                     "--model: unknown lumped-robot model 'ode' (expected softlab-rigid or bullet)", folder + "/run6");
  ExpectOneLineError(Softlab("evolve --solver-iterations 20 -o " + folder + "/run7"),
                     "--solver-iterations applies to --model bullet", folder + "/run7");
  ExpectOneLineError(Softlab("evolve --step-check all -o " + folder + "/run4"),
                     "--step-check: expected elites, best or none, not 'all'", folder + "/run4");
  const Outcome both = Softlab("evolve --step-check best --no-step-check -o " + folder + "/run5");
  EXPECT_EQ(both.exit_code, 2) << both.out;  // a usage error
  EXPECT_NE(both.out.find("give --step-check or --no-step-check, not both"), std::string::npos) << both.out;
  EXPECT_EQ(CountLines(both.out), 1) << both.out;
  std::system(("rm -rf " + folder).c_str());
}

// The soft caterpillar end to end at a tiny scale: shape, mesh, evolve, replay.
TEST(CliSoftRobotTest, CaterpillarShapeMeshEvolveAndReplay) {
  const std::string folder = TempFolder();
  const Outcome shape = Softlab("caterpillar-shape -o " + folder + "/cat.obj --robot-file " + folder +
                                "/cat.json --mesh-file cat.vtk --segments 3");
  ASSERT_EQ(shape.exit_code, 0) << shape.out;
  EXPECT_NE(shape.out.find("8 muscles"), std::string::npos) << shape.out;
  const Outcome mesh = Softlab("mesh " + folder + "/cat.obj --units mm --size 8mm -o " + folder + "/cat.vtk");
  ASSERT_EQ(mesh.exit_code, 0) << mesh.out;
  const std::string tiny = "evolve --robot " + folder + "/cat.json --population 4 --generations 1 --elites 1 "
                           "--steps 60 --settle 0.05s --quiet --seed 5 -o ";
  const Outcome evolve = Softlab(tiny + folder + "/run");
  ASSERT_EQ(evolve.exit_code, 0) << evolve.out;
  const nlohmann::json best = nlohmann::json::parse(ReadText(folder + "/run/best.json"));
  EXPECT_EQ(best["format"], "softlab.snn_genome/1");
  EXPECT_EQ(best["genes"].size(), 8u * 15u);
  EXPECT_EQ(best["evaluation"]["model"], "softlab-fem");  // evolve's default body for soft robots
  EXPECT_NE(evolve.out.find("mm at the 10 ms step, "), std::string::npos) << evolve.out;
  EXPECT_NE(evolve.out.find(" at 5 ms ("), std::string::npos) << evolve.out;
  const Outcome replay = Softlab("replay " + folder + "/run/best.json --robot " + folder + "/cat.json -o " + folder +
                                 "/trace.csv --video " + folder + "/cat.avi");
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  const std::string trace = ReadText(folder + "/trace.csv");
  EXPECT_EQ(trace.rfind("time_s,S1_x,S1_y,S1_z,S2_x", 0), 0u);
  EXPECT_NE(trace.substr(0, trace.find('\n')).find("HEAD_z"), std::string::npos);
  // 100 Hz over the 0.05 s settle and 60 steps of softlab-fem's 10 ms.
  EXPECT_NEAR(CountLines(trace) - 1, (0.05 + 60 * 0.01) * 100 + 1, 1.5);
  EXPECT_TRUE(Exists(folder + "/cat.avi"));
  EXPECT_NE(replay.out.find("at a 10 ms step; in 60 controller steps of 10 ms"), std::string::npos) << replay.out;
  // A genome evolved with --dt 10ms replayed on Bullet's fem body, which diverges at that step, runs
  // at fem's own 1 ms (it blows up at 2 ms) with the controller's 10 ms kept; --dt still overrides.
  nlohmann::json stepped = best;
  stepped["evaluation"]["dt_s"] = 0.01;
  {
    std::ofstream(folder + "/stepped.json") << stepped.dump();
  }
  const std::string fem =
      "replay " + folder + "/stepped.json --robot " + folder + "/cat.json --model fem --steps 2 -o ";
  const Outcome on_fem = Softlab(fem + folder + "/fem.csv");
  ASSERT_EQ(on_fem.exit_code, 0) << on_fem.out;
  EXPECT_NE(on_fem.out.find("at a 1 ms step; in 2 controller steps of 10 ms"), std::string::npos) << on_fem.out;
  EXPECT_NE(on_fem.out.find("stepped.json: evolved at a 10 ms step, replayed at 1 ms"), std::string::npos)
      << on_fem.out;
  // The step check of a soft gait halves the simulation step and keeps the controller's.
  const Outcome check = Softlab("replay " + folder + "/run/best.json --robot " + folder + "/cat.json -o " + folder +
                                "/trace2.csv --check-step --step-tolerance 1e-12");
  EXPECT_EQ(check.exit_code, 1) << check.out;
  EXPECT_NE(check.out.find("replay: step check: "), std::string::npos) << check.out;
  EXPECT_NE(check.out.find(" mm at the 10 ms step, "), std::string::npos) << check.out;
  EXPECT_NE(check.out.find(" at 5 ms ("), std::string::npos) << check.out;
  EXPECT_NE(check.out.find("best.json: halving the step changes the score by "), std::string::npos) << check.out;
  const Outcome given = Softlab(fem + folder + "/fem2.csv --dt 0.5ms");
  EXPECT_NE(given.out.find("at a 0.5 ms step; in 2 controller steps of 10 ms"), std::string::npos) << given.out;
  std::system(("rm -rf " + folder).c_str());
}

// The reduced body's chain at a tiny scale: reduce (its file, with the
// mesh's and material's SHA-256), evolve on it (the hall of fame scored again
// on softlab-fem), replay from the genome alone, and the refusals.
TEST(CliSoftRobotTest, ReduceEvolveAndReplayOnTheReducedBody) {
  SOFTLAB_SKIP_WHEN_SANITIZED();
  const std::string folder = TempFolder();
  const Outcome reduce = Softlab("reduce --robot caterpillar --runs 3 --seconds 0.5s --modes 6 --check 0.2s -o " +
                                 folder + "/cat.reduced");
  ASSERT_EQ(reduce.exit_code, 0) << reduce.out;
  EXPECT_NE(reduce.out.find("6 modes capture"), std::string::npos) << reduce.out;
  EXPECT_NE(reduce.out.find("and 8 modes of the underside's response to the ground"), std::string::npos) << reduce.out;
  EXPECT_NE(reduce.out.find("reduce: check, 0.2 s of a held-out wave: markers "), std::string::npos) << reduce.out;
  const nlohmann::json file = nlohmann::json::parse(ReadText(folder + "/cat.reduced"));
  EXPECT_EQ(file["format"], "softlab.reduced/1");
  EXPECT_EQ(file["mesh_sha256"].get<std::string>().size(), 64u);
  EXPECT_EQ(file["num_modes"], 14);
  EXPECT_EQ(file["modes"].size(), 3u * file["nodes"].get<size_t>() * 14u);
  const Outcome evolve = Softlab("evolve --robot caterpillar --model reduced --reduced " + folder +
                                 "/cat.reduced --population 4 --generations 1 --elites 3 --steps 30 --quiet -o " +
                                 folder + "/run");
  ASSERT_EQ(evolve.exit_code, 0) << evolve.out;
  EXPECT_NE(evolve.out.find("evolve: the hall of fame on softlab-fem: the best travels "), std::string::npos)
      << evolve.out;
  EXPECT_NE(evolve.out.find("rank correlation (Spearman) of the 3 gaits' scores"), std::string::npos) << evolve.out;
  EXPECT_EQ(CountLines(ReadText(folder + "/run/rescored.csv")), 4);
  const nlohmann::json best = nlohmann::json::parse(ReadText(folder + "/run/best.json"));
  EXPECT_EQ(best["evaluation"]["model"], "reduced");
  EXPECT_EQ(best["evaluation"]["dt_s"], 0.01);
  EXPECT_EQ(best["evaluation"]["reduced_sha256"], softlab::Sha256OfFile(folder + "/cat.reduced"));
  const Outcome replay = Softlab("replay " + folder + "/run/best.json --robot caterpillar -o " + folder + "/trace.csv");
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  EXPECT_NE(replay.out.find("at a 10 ms step; in 30 controller steps"), std::string::npos) << replay.out;
  EXPECT_EQ(replay.out.find("warning"), std::string::npos) << replay.out;
  // Refused, in one line: another material, no file, a file for another body, a malformed file.
  const std::string ecoflex = std::string(SOFTLAB_SOURCE_DIR) + "/data/materials/ecoflex_00-30.json";
  std::ofstream(folder + "/material.json") << ReadText(ecoflex);
  const Outcome other = Softlab("replay " + folder + "/run/best.json --robot caterpillar --material " + folder +
                                "/material.json -o " + folder + "/x.csv");
  EXPECT_EQ(other.exit_code, 1);
  EXPECT_NE(other.out.find("cat.reduced: /material_sha256: made for another material"), std::string::npos) << other.out;
  EXPECT_EQ(CountLines(other.out), 1) << other.out;
  const Outcome none = Softlab("evolve --robot caterpillar --model reduced -o " + folder + "/x");
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.out.find("--model reduced needs --reduced FILE"), std::string::npos) << none.out;
  const Outcome misplaced =
      Softlab("evolve --robot caterpillar --reduced " + folder + "/cat.reduced -o " + folder + "/x");
  EXPECT_EQ(misplaced.exit_code, 1);
  EXPECT_NE(misplaced.out.find("--reduced applies to --model reduced"), std::string::npos) << misplaced.out;
  std::ofstream(folder + "/bad.reduced") << "{\"format\": \"softlab.reduced/1\",\n \"robot\": 3}";
  const Outcome bad = Softlab("replay " + folder + "/run/best.json --robot caterpillar --reduced " + folder +
                              "/bad.reduced -o " + folder + "/x.csv");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.out.find("bad.reduced: /robot: "), std::string::npos) << bad.out;
  EXPECT_FALSE(Exists(folder + "/x.csv"));
  std::system(("rm -rf " + folder).c_str());
}

TEST(CliSoftRobotTest, SoftRobotCommandsRejectBadInputWithOneLine) {
  const std::string folder = TempFolder();
  // A material without the position-based block, asked for the pbd body.
  nlohmann::json material =
      nlohmann::json::parse(ReadText(std::string(SOFTLAB_SOURCE_DIR) + "/data/materials/dragon_skin_10_medium.json"));
  material["simulators"].erase("pbd");
  {
    std::ofstream out(folder + "/plain.json");
    out << material.dump(2);
  }
  const Outcome pbd =
      Softlab("evolve --robot caterpillar --model pbd --material " + folder + "/plain.json -o " + folder + "/run");
  EXPECT_EQ(pbd.exit_code, 1);
  EXPECT_NE(pbd.out.find("plain.json: no simulators.pbd block, which --model pbd needs"), std::string::npos)
      << pbd.out;
  EXPECT_EQ(CountLines(pbd.out), 1) << pbd.out;
  EXPECT_FALSE(Exists(folder + "/run"));
  // Lumped-robot flags on a soft robot, and the reverse.
  const Outcome periods = Softlab("evolve --robot caterpillar --periods 3 -o " + folder + "/run");
  EXPECT_NE(periods.out.find("--periods applies to lumped robots, not the soft robot 'caterpillar'"),
            std::string::npos)
      << periods.out;
  const Outcome steps = Softlab("evolve --robot pneumatic --steps 10 -o " + folder + "/run");
  EXPECT_NE(steps.out.find("--steps applies to soft robots, not the lumped robot 'pneumatic'"), std::string::npos)
      << steps.out;
  const Outcome neighbours = Softlab("evolve --robot pneumatic --neighbour-inputs -o " + folder + "/run");
  EXPECT_EQ(neighbours.exit_code, 1);
  EXPECT_NE(neighbours.out.find("--neighbour-inputs applies to the spiking controllers of soft robots"),
            std::string::npos)
      << neighbours.out;
  EXPECT_FALSE(Exists(folder + "/run"));
  const Outcome shared = Softlab("evolve --robot pneumatic --shared-networks -o " + folder + "/run");
  EXPECT_NE(shared.out.find("--shared-networks applies to the spiking controllers of soft robots"), std::string::npos)
      << shared.out;
  ExpectOneLineError(Softlab("evolve --robot caterpillar --fitness head -o " + folder + "/run"),
                     "--fitness: unknown fitness 'head' (expected com or leading-edge)", folder + "/run");
  // A controller genome of the wrong length.
  {
    std::ofstream genome(folder + "/short.json");
    genome << R"({"format": "softlab.snn_genome/1", "robot": "caterpillar", "controller": {},
                  "evaluation": {"model": "pbd", "steps": 10}, "genes": [0.1, 0.2]})";
  }
  const Outcome replay = Softlab("replay " + folder + "/short.json --robot caterpillar -o " + folder + "/trace.csv");
  EXPECT_EQ(replay.exit_code, 1);
  EXPECT_NE(replay.out.find("short.json: /genes: has 2 genes; robot 'caterpillar' with this controller needs 240"),
            std::string::npos)
      << replay.out;
  EXPECT_FALSE(Exists(folder + "/trace.csv"));
  const Outcome sweep = Softlab("period-sweep " + folder + "/short.json --robot caterpillar -o " + folder + "/s.csv");
  EXPECT_EQ(sweep.exit_code, 1);
  EXPECT_NE(sweep.out.find("is driven by spiking controllers"), std::string::npos) << sweep.out;
  // The hand-made wave: a lumped robot, a wrong direction, a non-positive duration.
  const Outcome lumped = Softlab("caterpillar-wave --robot pneumatic -o " + folder + "/wave.json");
  EXPECT_EQ(lumped.exit_code, 1);
  EXPECT_NE(lumped.out.find("pneumatic.json: not a soft-robot file"), std::string::npos) << lumped.out;
  EXPECT_EQ(CountLines(lumped.out), 1) << lumped.out;
  const Outcome sideways = Softlab("caterpillar-wave --direction sideways -o " + folder + "/wave.json");
  EXPECT_EQ(sideways.exit_code, 2);
  EXPECT_NE(sideways.out.find("--direction must be tail-to-head or head-to-tail, not 'sideways'"), std::string::npos)
      << sideways.out;
  const Outcome never = Softlab("caterpillar-wave --seconds 0s -o " + folder + "/wave.json");
  EXPECT_EQ(never.exit_code, 1);
  EXPECT_NE(never.out.find("the wave's duration must be positive (got 0 s)"), std::string::npos) << never.out;
  EXPECT_EQ(CountLines(never.out), 1) << never.out;
  EXPECT_FALSE(Exists(folder + "/wave.json"));
  // Stills without a video.
  const Outcome stills = Softlab("replay " + folder + "/short.json --robot caterpillar --stills 3 -o " + folder +
                                 "/trace.csv");
  EXPECT_EQ(stills.exit_code, 2);
  EXPECT_NE(stills.out.find("--stills needs --video"), std::string::npos) << stills.out;
  std::system(("rm -rf " + folder).c_str());
}

// A C3D file that ends before the frames its header promises: mocap info
// reads the whole frames there are, shows both counts and warns.
TEST(CliTest, MocapInfoReadsAShortC3dAndShowsBothFrameCounts) {
  const std::string folder = TempFolder();
  softlab::MocapData data;
  data.rate_hz = 100;
  data.labels = {"A", "B", "C"};
  for (int f = 0; f < 50; ++f) {
    for (int m = 0; m < 3; ++m) {
      data.positions.push_back(Eigen::Vector3d(0.01 * m, 0.001 * f, 0.02));
      data.residuals_m.push_back(0);
    }
  }
  const std::string bytes = softlab::C3dBytes(data, {});
  const int block = static_cast<uint8_t>(bytes[16]) | static_cast<uint8_t>(bytes[17]) << 8;  // Intel: little-endian
  {
    std::ofstream out(folder + "/short.c3d", std::ios::binary);
    out << bytes.substr(0, static_cast<size_t>(block - 1) * 512 + 20 * 48 + 24);  // 20 frames and half of one
  }
  const Outcome info = Softlab("mocap info " + folder + "/short.c3d");
  ASSERT_EQ(info.exit_code, 0) << info.out;
  EXPECT_NE(info.out.find("20 frames (of 50 promised)"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("softlab: warning: " + folder + "/short.c3d: the file holds 20 whole frames of the 50"),
            std::string::npos)
      << info.out;
  const Outcome json = Softlab("mocap info " + folder + "/short.c3d --json");
  ASSERT_EQ(json.exit_code, 0) << json.out;
  const nlohmann::json parsed = nlohmann::json::parse(json.out.substr(json.out.find('{')));  // after the warning
  EXPECT_EQ(parsed["frames"], 20);
  EXPECT_EQ(parsed["frames_promised"], 50);
  EXPECT_EQ(parsed["warnings"].size(), 1u);
}

// identify on a stand-in log of a gait: the fitted robot file reads, holds
// the fit and the log's SHA-256, and bad trials get one line naming the file.
TEST(CliTest, IdentifyFitsTheStandInAndWritesARobotFile) {
  SOFTLAB_SKIP_WHEN_SANITIZED();
  const std::string folder = TempFolder();
  ASSERT_EQ(Softlab(std::string(kTinyEvolve) + " --generations 1 -o " + folder + "/run").exit_code, 0);
  const Outcome log = Softlab("synthesize mocap " + folder + "/run/best.json --periods 4 --friction-scale 0.7 "
                              "--force-scale 1 --stiffness-scale 1 -o " + folder + "/log.c3d");
  ASSERT_EQ(log.exit_code, 0) << log.out;
  {
    std::ofstream trials(folder + "/trials.csv");
    trials << "measured,genome,entry,label\nlog.c3d,run/best.json,1,the gait\n";
  }
  const Outcome run = Softlab("identify --trials " + folder + "/trials.csv --params friction -o " + folder + "/fitted");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("friction x 0.7"), std::string::npos) << run.out;
  const nlohmann::json robot = nlohmann::json::parse(ReadText(folder + "/fitted/robot.json"));
  EXPECT_EQ(robot["format"], "softlab.robot/1");
  EXPECT_NEAR(robot["ground"]["friction"].get<double>(), 0.8 * 0.7, 0.8 * 0.7 * 0.02);
  EXPECT_EQ(robot["identification"]["logs"][0]["sha256"].get<std::string>().size(), 64u);
  EXPECT_TRUE(Exists(folder + "/fitted/report.html"));
  // The discretisation estimate (the step only: a lumped robot has no mesh),
  // printed and in the file beside the statistical sigma.
  EXPECT_NE(run.out.find("friction_scale = "), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("the values are the fit at dt 4 ms; refitted at dt 2 ms, dt 1 ms: "), std::string::npos)
      << run.out;
  const nlohmann::json& friction = robot["identification"]["parameters"][0];
  EXPECT_GT(friction["total_sigma"].get<double>(), friction["sigma"].get<double>());
  EXPECT_NEAR(friction["total_sigma"].get<double>(),
              std::hypot(friction["sigma"].get<double>(), friction["systematic"].get<double>()), 1e-12);
  const nlohmann::json& estimate = robot["identification"]["discretisation"];
  EXPECT_TRUE(estimate["parameters"]["friction_scale"]["mesh"].is_null());
  EXPECT_EQ(estimate["levels"].size(), 2u);
  const Outcome finer = Softlab("identify --trials " + folder + "/trials.csv --params friction --finer-robots a,b -o " +
                                folder + "/x");
  EXPECT_EQ(finer.exit_code, 1);
  EXPECT_NE(finer.out.find("--finer-robots: robot 'pneumatic' is not a soft robot"), std::string::npos) << finer.out;
  // The fitted robot is a robot file like any other.
  const Outcome replay = Softlab("replay " + folder + "/run/best.json --robot " + folder + "/fitted/robot.json -o " +
                                 folder + "/trace.csv");
  EXPECT_EQ(replay.exit_code, 0) << replay.out;
}

// The soft caterpillar through the same chain: a stand-in log of an evolved
// controller (synthesize mocap), identify, and a fitted soft-robot file that
// stands alone (its mesh copied beside it) and replays.
TEST(CliTest, IdentifyWritesAFittedSoftRobotThatReplays) {
  SOFTLAB_SKIP_WHEN_SANITIZED();
  const std::string folder = TempFolder();
  const Outcome evolve = Softlab("evolve --robot caterpillar --population 2 --generations 1 --elites 0 --steps 40 "
                                 "--quiet -o " + folder + "/run");
  ASSERT_EQ(evolve.exit_code, 0) << evolve.out;
  const Outcome log = Softlab("synthesize mocap " + folder + "/run/best.json --robot caterpillar --steps 80 "
                              "--cooling-scale 1.2 --friction-scale 1 --force-scale 1 --stiffness-scale 1 --lead 0.2s "
                              "-o " + folder + "/log.csv");
  ASSERT_EQ(log.exit_code, 0) << log.out;
  EXPECT_NE(log.out.find("cooling time x 1.2"), std::string::npos) << log.out;
  std::ofstream(folder + "/trials.csv") << "measured,genome\nlog.csv,run/best.json\n";
  const Outcome run = Softlab("identify --robot caterpillar --trials " + folder + "/trials.csv --params cooling "
                              "--single-start --max-iterations 2 -o " + folder + "/fitted");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("fitting cooling of robot 'caterpillar'"), std::string::npos) << run.out;
  const nlohmann::json robot = nlohmann::json::parse(ReadText(folder + "/fitted/robot.json"));
  EXPECT_EQ(robot["format"], "softlab.soft_robot/1");
  EXPECT_EQ(robot["mesh"], "caterpillar.vtk");
  EXPECT_TRUE(Exists(folder + "/fitted/caterpillar.vtk"));
  const double scale = robot["identification"]["parameters"][0]["scale"].get<double>();
  EXPECT_NEAR(robot["sma"]["cooling_s"].get<double>(), 0.4 * scale, 1e-12);
  EXPECT_EQ(robot["identification"]["logs"][0]["sha256"].get<std::string>().size(), 64u);
  const Outcome replay = Softlab("replay " + folder + "/run/best.json --robot " + folder + "/fitted/robot.json -o " +
                                 folder + "/trace.csv");
  EXPECT_EQ(replay.exit_code, 0) << replay.out;
  // Without finer meshes, the estimate covers the step only, and says so.
  EXPECT_NE(run.out.find("the values are the fit at dt 10 ms; refitted at dt 5 ms, dt 2.5 ms"), std::string::npos)
      << run.out;
  EXPECT_NE(run.out.find("give the robot on two finer meshes with --finer-robots"), std::string::npos) << run.out;
  // The finer meshes must be finer (here: the same mesh twice).
  const Outcome same = Softlab("identify --robot caterpillar --trials " + folder + "/trials.csv --params cooling "
                               "--single-start --max-iterations 1 --finer-robots caterpillar,caterpillar -o " +
                               folder + "/x");
  EXPECT_EQ(same.exit_code, 1);
  EXPECT_NE(same.out.find("caterpillar.json: its mesh (size "), std::string::npos) << same.out;
  EXPECT_NE(same.out.find("is not finer than the one before it"), std::string::npos) << same.out;
  // A parameter only the lumped robot has is refused, naming the soft ones.
  const Outcome delay = Softlab("identify --robot caterpillar --trials " + folder + "/trials.csv --params delay -o " +
                                folder + "/x");
  EXPECT_EQ(delay.exit_code, 1);
  EXPECT_NE(delay.out.find("--params: a soft robot has no 'delay' (friction, force, stiffness, damping, heating, "
                           "cooling)"),
            std::string::npos)
      << delay.out;
}

TEST(CliTest, IdentifyRefusesBadTrialsWithOneLine) {
  const std::string folder = TempFolder();
  std::ofstream(folder + "/trials.csv") << "measured,genome\nlog.c3d,best.json\n";
  std::ofstream(folder + "/missing.csv") << "measured,genome\nnothere.c3d,run/best.json\n";
  const Outcome missing = Softlab("identify --trials " + folder + "/missing.csv -o " + folder + "/x");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.out.find("missing.csv:2: no such file: " + folder + "/nothere.c3d"), std::string::npos)
      << missing.out;
  const Outcome unknown = Softlab("identify --trials " + folder + "/trials.csv --params grip -o " + folder + "/x");
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_NE(unknown.out.find("--params: unknown parameter 'grip'"), std::string::npos) << unknown.out;
}

// A robot that never moves: no lag fits better than another, and validate
// says so (on stderr and in the report) instead of reporting one as known.
TEST(CliTest, ValidateWarnsWhenTheLagIsNotDetermined) {
  const std::string folder = TempFolder();
  uint64_t state = 12345;
  auto noise = [&]() {  // about +-0.5 mm, deterministic
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5) * 1e-3;
  };
  for (const std::string name : {"measured", "simulated"}) {
    std::ofstream out(folder + "/" + name + ".csv");
    out << "time_s,A_x,A_y,A_z,B_x,B_y,B_z,C_x,C_y,C_z\n";
    for (int f = 0; f < 300; ++f) {
      out << f * 0.01;
      const double base[3][3] = {{0, 0, 0.01}, {0.05, 0, 0.01}, {0, 0.03, 0.012}};
      for (const auto& p : base) {
        for (double x : p) out << "," << x + (name == "measured" ? noise() : 0.0);
      }
      out << "\n";
    }
  }
  const Outcome run = Softlab("validate --measured " + folder + "/measured.csv --simulated " + folder +
                              "/simulated.csv -o " + folder + "/val");
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("measured.csv: time lag"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("the lag is not well determined"), std::string::npos) << run.out;
  const nlohmann::json metrics = nlohmann::json::parse(ReadText(folder + "/val/metrics.json"));
  EXPECT_FALSE(metrics["lag_determined"].get<bool>());
  EXPECT_LT(metrics["lag_contrast"].get<double>(), 0.1);
  EXPECT_NE(ReadText(folder + "/val/report.html").find("Warning: time lag"), std::string::npos);
}

TEST(CliTest, MocapAndValidateOnAReplayedTrace) {
  const std::string folder = TempFolder();
  ASSERT_EQ(Softlab(std::string(kTinyEvolve) + " --generations 1 -o " + folder + "/run").exit_code, 0);
  const Outcome replay = Softlab("replay " + folder + "/run/best.json --periods 3 -o " + folder + "/trace.csv");
  ASSERT_EQ(replay.exit_code, 0) << replay.out;
  const Outcome info = Softlab("mocap info " + folder + "/trace.csv --json");
  ASSERT_EQ(info.exit_code, 0) << info.out;
  const nlohmann::json json = nlohmann::json::parse(info.out);
  EXPECT_EQ(json["markers"].size(), 6u);
  EXPECT_NEAR(json["rate_hz"].get<double>(), 100.0, 1e-6);
  const Outcome exported = Softlab("mocap export " + folder + "/trace.csv -o " + folder + "/export.csv");
  ASSERT_EQ(exported.exit_code, 0) << exported.out;
  EXPECT_EQ(ReadText(folder + "/export.csv").rfind("frame,time_s,M1_x,M1_y,M1_z", 0), 0u);

  // The trace against itself: no lag, no error, ratio 1.
  const Outcome same = Softlab("validate --measured " + folder + "/trace.csv --simulated " + folder +
                               "/trace.csv --period 0.3s -o " + folder + "/val");
  ASSERT_EQ(same.exit_code, 0) << same.out;
  const nlohmann::json metrics = nlohmann::json::parse(ReadText(folder + "/val/metrics.json"));
  EXPECT_EQ(metrics["format"], "softlab.metrics/1");
  EXPECT_NEAR(metrics["time_lag_s"].get<double>(), 0.0, 1e-12);
  EXPECT_LT(metrics["rmse_m"].get<double>(), 1e-9);
  EXPECT_TRUE(Exists(folder + "/val/x_t.png"));
  EXPECT_NE(ReadText(folder + "/val/report.html").find("data:image/png;base64,"), std::string::npos);

  // A trials table of two.
  {
    std::ofstream trials(folder + "/trials.csv");
    trials << "measured,simulated,label,period_s\ntrace.csv,trace.csv,first,0.3\ntrace.csv,trace.csv,second,0.25\n";
  }
  const Outcome table = Softlab("validate --trials " + folder + "/trials.csv -o " + folder + "/trials");
  ASSERT_EQ(table.exit_code, 0) << table.out;
  EXPECT_EQ(CountLines(ReadText(folder + "/trials/trials.csv")), 3);
  const nlohmann::json summary = nlohmann::json::parse(ReadText(folder + "/trials/summary.json"));
  EXPECT_NEAR(summary["distance_ratio"]["mean"].get<double>(), 1.0, 1e-9);

  // Bad input: a map naming a missing marker, a trials file without its logs.
  {
    std::ofstream map(folder + "/map.json");
    map << R"({"elbow": "M1", "M2": "M2", "M3": "M3"})";
  }
  const Outcome mapped = Softlab("validate --measured " + folder + "/trace.csv --simulated " + folder +
                                 "/trace.csv --map " + folder + "/map.json -o " + folder + "/val2");
  EXPECT_EQ(mapped.exit_code, 1);
  EXPECT_NE(mapped.out.find("marker map: the measured log has no marker 'elbow'"), std::string::npos) << mapped.out;
  {
    std::ofstream trials(folder + "/missing.csv");
    trials << "measured,simulated\nnothere.c3d,trace.csv\n";
  }
  const Outcome missing = Softlab("validate --trials " + folder + "/missing.csv -o " + folder + "/val3");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.out.find("nothere.c3d"), std::string::npos) << missing.out;
  std::system(("rm -rf " + folder).c_str());
}

}  // namespace
