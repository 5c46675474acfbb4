// The 0.5x5x20 cm / 10 g FEM stretch test: softlab (Bullet's FEM, and
// softlab's own FEM body) against a plain loop written the way Bullet's
// deformable examples are (default-constructed world and solver, dt = 2 ms),
// on the same mesh, masses and material; then the sweep's speed-up on 2
// threads. Prints a table. Run: build/bench/stretch_compare

#include <BulletSoftBody/btDeformableBodySolver.h>
#include <BulletSoftBody/btDeformableGravityForce.h>
#include <BulletSoftBody/btDeformableMultiBodyConstraintSolver.h>
#include <BulletSoftBody/btDeformableMultiBodyDynamicsWorld.h>
#include <BulletSoftBody/btDeformableNeoHookeanForce.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <btBulletDynamicsCommon.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/temp_folder.h"
#include "softlab/core/io.h"
#include "softlab/sim/elasticity.h"
#include "softlab/sim/stretch.h"
#include "softlab/sim/stretch_batch.h"

namespace {

using softlab::StretchOptions;

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Plain Bullet: defaults everywhere, as in examples/DeformableDemo.
struct PlainResult {
  double final_length_m;
  double wall_s;
};

PlainResult RunPlainBullet(const StretchOptions& o, double dt_s) {
  const softlab::SheetModel sheet = softlab::BuildSheetModel(o);
  const double t0 = Now();
  btSoftBodyRigidBodyCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btDeformableBodySolver solver;
  btDeformableMultiBodyConstraintSolver constraint_solver;
  constraint_solver.setDeformableSolver(&solver);
  btDeformableMultiBodyDynamicsWorld world(&dispatcher, &broadphase, &constraint_solver, &config,
                                           &solver);
  const btVector3 gravity(0, 0, -o.gravity_m_s2);
  world.setGravity(gravity);
  world.getWorldInfo().m_gravity = gravity;

  const int n = static_cast<int>(sheet.mesh.V.rows());
  std::vector<btVector3> x(n);
  std::vector<btScalar> m(sheet.node_mass_kg.begin(), sheet.node_mass_kg.end());
  for (int i = 0; i < n; ++i) x[i] = btVector3(sheet.mesh.V(i, 0), sheet.mesh.V(i, 1), sheet.mesh.V(i, 2));
  for (int i : sheet.clamped) m[i] = 0;
  btSoftBody* body = new btSoftBody(&world.getWorldInfo(), n, x.data(), m.data());
  for (int t = 0; t < sheet.mesh.T.rows(); ++t) {
    body->appendTetra(sheet.mesh.T(t, 0), sheet.mesh.T(t, 1), sheet.mesh.T(t, 2), sheet.mesh.T(t, 3));
  }
  body->initializeDmInverse();
  body->m_tetraScratches.resize(body->m_tetras.size());
  body->m_tetraScratchesTn.resize(body->m_tetras.size());
  body->m_sleepingThreshold = 0;
  world.addSoftBody(body);
  btDeformableGravityForce gravity_force(gravity);
  world.addForce(body, &gravity_force);
  // Same material as softlab: converted moduli, same physical damping.
  const softlab::LameParameters bullet =
      softlab::BulletNeoHookeanParameters(o.youngs_modulus_pa, o.poisson_ratio);
  const softlab::LameParameters lame = softlab::LameFromYoungs(o.youngs_modulus_pa, o.poisson_ratio);
  btDeformableNeoHookeanForce neo_hookean(bullet.mu_pa, bullet.lambda_pa);
  neo_hookean.m_mu_damp = o.damping_s * lame.mu_pa;
  neo_hookean.m_lambda_damp = o.damping_s * lame.lambda_pa;
  world.addForce(body, &neo_hookean);

  const long steps = std::lround(o.duration_s / dt_s);
  for (long s = 0; s < steps; ++s) world.stepSimulation(dt_s, 0);
  std::vector<double> z(n);
  for (int i = 0; i < n; ++i) z[i] = body->m_nodes[i].m_x.z();
  const double length = softlab::SheetLength(sheet, z);
  world.removeSoftBodyForce(body);
  world.removeSoftBody(body);
  delete body;
  return {length, Now() - t0};
}

void Row(const char* name, double wall_s, double elongation_m, double theory_m, double baseline_s) {
  std::printf("%-42s %9.2f %13.4f %+10.2f%% %9.1fx\n", name, wall_s, elongation_m * 1e3,
              100.0 * (elongation_m / theory_m - 1.0), baseline_s / wall_s);
}

}  // namespace

int main() {
  StretchOptions o;  // fem, 0.5x5x20 cm, 10 g, 69 kPa, nu 0.45, 3 s, default resolution
  const double theory = softlab::LinearHangingElongation(softlab::HangingSheetOf(o));
  std::printf("FEM stretch test, %s, %g g, E %g kPa, nu %g, %g s simulated, resolution %d\n",
              softlab::SpecimenLabel(o.specimen).c_str(), o.load_kg * 1e3,
              o.youngs_modulus_pa / 1e3, o.poisson_ratio, o.duration_s, o.resolution);
  std::printf("linear-elastic theory: %.4f mm\n\n", theory * 1e3);
  std::printf("%-42s %9s %13s %11s %10s\n", "run", "wall (s)", "elong. (mm)", "vs theory",
              "speed-up");

  const PlainResult plain = RunPlainBullet(o, 0.002);
  Row("plain Bullet loop, dt 2 ms", plain.wall_s, plain.final_length_m - o.specimen.length_m,
      theory, plain.wall_s);

  const softlab::StretchResult full = softlab::RunStretch(o);
  Row("Bullet fem in softlab, dt 5 ms, full 3 s", full.summary.wall_seconds, full.summary.elongation_m, theory,
      plain.wall_s);

  StretchOptions coarse = o;
  coarse.dt_s = 0.01;
  coarse.solver_max_iterations = 30;
  const softlab::StretchResult fast = softlab::RunStretch(coarse);
  Row("Bullet fem in softlab, dt 10 ms, 30 CG its", fast.summary.wall_seconds,
      fast.summary.elongation_m, theory, plain.wall_s);

  StretchOptions settled = o;
  settled.stop_when_settled = true;
  const softlab::StretchResult early = softlab::RunStretch(settled);
  Row("Bullet fem in softlab, --until-settled", early.summary.wall_seconds, early.summary.elongation_m,
      theory, plain.wall_s);

  // softlab's own FEM body on the same mesh, masses and material.
  StretchOptions own = o;
  own.model = softlab::StretchModel::kSoftlabFem;
  const softlab::StretchResult own_full = softlab::RunStretch(own);
  Row("softlab-fem, dt 5 ms, full 3 s", own_full.summary.wall_seconds, own_full.summary.elongation_m, theory,
      plain.wall_s);
  own.stop_when_settled = true;
  const softlab::StretchResult own_early = softlab::RunStretch(own);
  Row("softlab-fem, dt 5 ms, --until-settled", own_early.summary.wall_seconds, own_early.summary.elongation_m,
      theory, plain.wall_s);
  std::printf("softlab-fem: %.2f quasi-Newton iterations per step, %ld Newton fallbacks\n",
              own_full.summary.iterations_per_step, own_full.summary.fallbacks);

  // The command as a user runs it, at its defaults (softlab-fem, dt 5 ms,
  // 3 s), timed as a whole process: start-up, run and files.
  const std::string folder = softlab::testing::MakeTempFolder("stretch_compare");
  const double start = Now();
  const int status = std::system((std::string(SOFTLAB_BIN) + " stretch -o " + folder + "/curve.csv --summary " +
                                  folder + "/summary.json > /dev/null").c_str());
  const double process_s = Now() - start;
  if (status == 0) {
    const nlohmann::json summary = nlohmann::json::parse(softlab::ReadFileBytes(folder + "/summary.json"));
    Row("softlab stretch, defaults, whole process", process_s, summary["elongation_m"].get<double>(), theory,
        plain.wall_s);
  } else {
    std::printf("softlab stretch failed (exit status %d)\n", status);
  }

  // Sweep speed-up: Figure 7 points (pbd, three sheets) on 1 and 2 threads.
  std::vector<StretchOptions> runs;
  for (double stiffness : {0.2, 0.4, 0.6, 0.8, 1.0}) {
    for (double width : {0.05, 0.10}) {
      StretchOptions point;
      point.model = softlab::StretchModel::kPbd;
      point.pbd_stiffness = stiffness;
      point.specimen.width_m = width;
      point.duration_s = 3.0;
      runs.push_back(point);
    }
  }
  double t0 = Now();
  const auto one = softlab::RunStretchBatch(runs, 1);
  const double one_s = Now() - t0;
  t0 = Now();
  const auto two = softlab::RunStretchBatch(runs, 2);
  const double two_s = Now() - t0;
  bool identical = true;
  for (size_t i = 0; i < one.size(); ++i) {
    identical = identical && one[i].result.curve.length_m == two[i].result.curve.length_m;
  }
  std::printf("\nsweep of %zu pbd runs: 1 thread %.2f s, 2 threads %.2f s, speed-up %.2fx, "
              "outputs %s\n",
              runs.size(), one_s, two_s, one_s / two_s, identical ? "identical" : "DIFFER");
  return 0;
}
