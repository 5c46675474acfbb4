// The lumped robot against theory: spring-mass and torsion-pendulum periods
// and damping, momentum without friction, rest without actuation, actuator
// limits; and the robot file's checks.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "softlab/core/error.h"
#include "softlab/sim/gait.h"
#include "softlab/sim/robot.h"
#include "softlab/sim/robot_world.h"

namespace softlab {
namespace {

using nlohmann::json;

const std::string kPneumatic = std::string(SOFTLAB_SOURCE_DIR) + "/data/robots/pneumatic.json";

// Two 20 g boxes, 20 mm cubes side by side along x, one metre up (no ground
// contact), joined at their shared face by a joint of `type` with `spring`.
json TwoBodies(const std::string& type, const json& spring, double gravity) {
  json robot = {{"format", "softlab.robot/1"},
          {"name", "pair"},
          {"gravity_m_s2", gravity},
          {"material", {{"density_kg_m3", 2500.0}, {"youngs_modulus_pa", 1e5}, {"poisson_ratio", 0.45}}},
          {"segments",
           {{{"name", "a"}, {"size_m", {0.02, 0.02, 0.02}}, {"center_m", {-0.01, 0.0, 1.0}}, {"mass_kg", 0.02}},
            {{"name", "b"}, {"size_m", {0.02, 0.02, 0.02}}, {"center_m", {0.01, 0.0, 1.0}}, {"mass_kg", 0.02}}}},
          {"joints",
           {{{"name", "j"}, {"type", type}, {"body_a", "a"}, {"body_b", "b"}, {"anchor_m", {0.0, 0.0, 1.0}},
             {"spring", spring}}}},
          {"markers", json::array()}};
  if (type == "prismatic_spherical") robot["joints"][0]["extension_limits_m"] = {-0.01, 0.01};
  return robot;
}

RobotModel Parse(const json& robot) { return ParseRobotJson(robot.dump(), "test.json"); }

// Period (s) and amplitude ratio per period of a decaying oscillation x(t),
// from its upward zero crossings (linearly interpolated) and peaks.
struct Oscillation {
  double period_s{0};
  double decay_per_period{0};  // amplitude(n+1) / amplitude(n)
};

Oscillation Measure(RobotWorld* world, double duration_s, double dt, const std::function<double()>& x) {
  std::vector<double> crossings, peaks;
  double previous = x(), peak = 0;
  for (int step = 0; step < std::lround(duration_s / dt); ++step) {
    world->Step();
    const double value = x();
    peak = std::max(peak, value);
    if (previous < 0 && value >= 0) {
      crossings.push_back(world->time_s() - dt * value / (value - previous));
      if (crossings.size() > 1) peaks.push_back(peak);
      peak = 0;
    }
    previous = value;
  }
  Oscillation result;
  if (crossings.size() < 3) return result;
  result.period_s = (crossings.back() - crossings.front()) / (crossings.size() - 1);
  result.decay_per_period = std::pow(peaks.back() / peaks.front(), 1.0 / (peaks.size() - 1));
  return result;
}

// Implicit Euler damps a mode of frequency w by about w dt / 2 in damping
// ratio; the steps below keep that under 0.5% of critical.
constexpr double kPeriodTolerance = 0.01;  // relative

// Every test of the physics runs on both engines.
class RobotPhysicsTest : public testing::TestWithParam<RobotEngine> {
 protected:
  RobotWorldSettings Settings(double dt_s) const { return {dt_s, 20, GetParam()}; }
  // The engine's default step.
  RobotWorldSettings Default() const { return Settings(DefaultGaitStep(GetParam())); }
  long Steps(double seconds) const { return std::lround(seconds / DefaultGaitStep(GetParam())); }
  GaitOptions Options() const {
    GaitOptions options;
    options.model = GetParam();
    options.dt_s = DefaultGaitStep(GetParam());
    return options;
  }
};

TEST_P(RobotPhysicsTest, AxialSpringOscillatesAtTheSpringMassFrequency) {
  const double k = 50.0, mass = 0.02, reduced = mass / 2;
  const RobotModel model = Parse(TwoBodies("prismatic_spherical", {{"linear_n_m", k}}, 0.0));
  RobotWorld world(model, Settings(1e-4));
  world.SetBodyVelocity(1, {0.01, 0, 0}, {0, 0, 0});
  const Oscillation o = Measure(&world, 1.0, 1e-4, [&] { return world.JointExtension(0); });
  const double theory = 2 * M_PI * std::sqrt(reduced / k);
  EXPECT_NEAR(o.period_s, theory, kPeriodTolerance * theory);
}

TEST_P(RobotPhysicsTest, DampingRatioMatchesTheDashpot) {
  // zeta = c / (2 sqrt(k m)): the amplitude falls by exp(-2 pi zeta / sqrt(1 - zeta^2)) per period.
  const double k = 50.0, reduced = 0.01, zeta = 0.05;
  const double c = zeta * CriticalDamping(k, reduced);
  const RobotModel model =
      Parse(TwoBodies("prismatic_spherical", {{"linear_n_m", k}, {"linear_damping_n_s_m", c}}, 0.0));
  RobotWorld world(model, Settings(1e-4));
  world.SetBodyVelocity(1, {0.01, 0, 0}, {0, 0, 0});
  const double dt = 1e-4;
  const Oscillation o = Measure(&world, 1.0, dt, [&] { return world.JointExtension(0); });
  // Measured damping ratio from the logarithmic decrement, against the
  // dashpot's plus backward Euler's own, w dt / 2.
  const double decrement = -std::log(o.decay_per_period);
  const double measured = decrement / std::sqrt(4 * M_PI * M_PI + decrement * decrement);
  const double omega = std::sqrt(k / reduced);
  constexpr double kZetaTolerance = 5e-4;  // absolute
  EXPECT_NEAR(measured, zeta + omega * dt / 2, kZetaTolerance);
}

TEST_P(RobotPhysicsTest, BendingSpringMatchesTheJointModeEstimate) {
  const double k = 0.05;
  const RobotModel model = Parse(TwoBodies("spherical", {{"bend_n_m_rad", {k, k}}}, 0.0));
  double estimate_hz = 0;
  for (const JointModeEstimate& mode : EstimateJointModes(model)) {
    if (mode.dof == "bend_y") estimate_hz = mode.natural_frequency_hz;
  }
  ASSERT_GT(estimate_hz, 0);
  RobotWorld world(model, Settings(1e-4));
  world.SetBodyVelocity(1, {0, 0, 0}, {0, 0.5, 0});
  world.SetBodyVelocity(0, {0, 0, 0}, {0, -0.5, 0});
  const Oscillation o = Measure(&world, 1.0, 1e-4, [&] { return world.JointRotation(0).y(); });
  ASSERT_GT(o.period_s, 0);
  EXPECT_NEAR(1 / o.period_s, estimate_hz, kPeriodTolerance * estimate_hz);
}

// On frictionless ground the springs return a segment to rest; with
// friction, static friction may hold some of the deflection: no more than
// the friction on the segment's halves can resist.
TEST_P(RobotPhysicsTest, JointSpringsReturnADeflectedSegmentToRest) {
  for (const double friction : {0.0, 0.8}) {
    RobotModel model = ReadRobotFile(kPneumatic);
    model.ground.friction = friction;
    RobotWorld world(model, Default());
    double deflection = 0;
    const long second = Steps(1.0);
    for (long step = 0; step < 2 * second; ++step) {  // 2 s: chamber 1 on for the first second
      world.SetActuator(0, step < second);
      world.Step();
      if (step == second - 1) deflection = world.JointRotation(0).norm();
    }
    EXPECT_GT(deflection, 0.05) << friction;  // rad: the chamber bent its segment
    const double held = friction * model.bodies[0].mass_kg * model.gravity_m_s2;  // N
    int s1 = 0;  // the segment chamber 1 bends
    while (model.joints[s1].name != "s1") ++s1;
    const RobotJoint& joint = model.joints[s1];
    const double extension = std::fabs(world.JointExtension(s1));
    if (friction == 0) {
      EXPECT_LT(world.JointRotation(s1).norm(), 1e-3);  // rad: back at rest one second later
      EXPECT_LT(extension, 1e-5);                      // m
    } else {
      EXPECT_LE(joint.spring.linear_n_m * extension, held + 1e-9);
    }
  }
}

TEST_P(RobotPhysicsTest, RobotStaysPutWithoutActuation) {
  const RobotModel model = ReadRobotFile(kPneumatic);
  RobotWorld world(model, Default());
  std::vector<Eigen::Vector3d> start;
  for (size_t i = 0; i < model.markers.size(); ++i) start.push_back(model.markers[i].position_m);
  for (long step = 0; step < Steps(10.0); ++step) world.Step();
  ASSERT_EQ(world.CheckHealth(10, 0.005), "");
  for (size_t i = 0; i < model.markers.size(); ++i) {
    // Includes the 0.5 mm drop onto the ground at the start.
    EXPECT_LT((world.MarkerPosition(static_cast<int>(i)) - start[i]).norm(), 1e-3) << model.markers[i].name;
  }
}

// A wave of chamber activations from the rear to the front.
Gait Wave(double period_s) {
  Gait gait{period_s, {}, {}};
  for (int i = 0; i < 4; ++i) {
    gait.on_fraction.push_back(0.25 * i);
    gait.off_fraction.push_back(std::fmod(0.25 * i + 0.25, 1.0));
  }
  return gait;
}

TEST_P(RobotPhysicsTest, WithoutFrictionNoGaitTravels) {
  RobotModel model = ReadRobotFile(kPneumatic);
  const GaitResult with_friction = EvaluateGait(model, Wave(1.2), Options());
  model.ground.friction = 0;
  const GaitResult frictionless = EvaluateGait(model, Wave(1.2), Options());
  ASSERT_FALSE(with_friction.failed);
  ASSERT_FALSE(frictionless.failed);
  // Internal forces and vertical contact forces cannot move the centre of
  // mass sideways: only roundoff is left.
  EXPECT_LT(std::fabs(frictionless.distance_m), 1e-9);
  EXPECT_LT(std::fabs(frictionless.lateral_m), 1e-9);
  EXPECT_GT(with_friction.distance_per_period_m, 2e-4);  // the same gait crawls on a real floor
}

TEST_P(RobotPhysicsTest, ReversedWaveCrawlsBackwards) {
  const RobotModel model = ReadRobotFile(kPneumatic);
  Gait reversed = Wave(1.2);
  std::reverse(reversed.on_fraction.begin(), reversed.on_fraction.end());
  std::reverse(reversed.off_fraction.begin(), reversed.off_fraction.end());
  const double forward = EvaluateGait(model, Wave(1.2), Options()).distance_per_period_m;
  const double backward = EvaluateGait(model, reversed, Options()).distance_per_period_m;
  EXPECT_GT(forward, 0);
  EXPECT_LT(backward, 0);
  // The robot is symmetric front to back; its markers are not, the dynamics nearly are.
  EXPECT_NEAR(-backward, forward, 0.3 * forward);
}

TEST_P(RobotPhysicsTest, ActuatorReachesItsMaximumLengthAndNoFurther) {
  RobotModel model = ReadRobotFile(kPneumatic);
  model.actuators[0].force_n = 40;  // far more than the joint springs resist
  RobotWorld world(model, Default());
  double longest = 0;
  world.SetActuator(0, true);
  for (long step = 0; step < Steps(1.0); ++step) {
    world.Step();
    longest = std::max(longest, world.ActuatorLength(0));
  }
  constexpr double kLengthTolerance = 2e-4;  // m: the limit row's one-step overshoot and Baumgarte slack
  EXPECT_NEAR(world.ActuatorLength(0), model.actuators[0].max_length_m, kLengthTolerance);
  EXPECT_LT(longest, model.actuators[0].max_length_m + kLengthTolerance);
}

TEST_P(RobotPhysicsTest, EvaluationIsDeterministic) {
  const RobotModel model = ReadRobotFile(kPneumatic);
  const GaitResult a = EvaluateGait(model, Wave(0.8), Options());
  const GaitResult b = EvaluateGait(model, Wave(0.8), Options());
  EXPECT_EQ(a.distance_m, b.distance_m);
  EXPECT_EQ(a.lateral_m, b.lateral_m);
  const std::vector<double> scales{0.8, 1.0, 1.2};
  const std::vector<GaitResult> one = SweepPeriod(model, Wave(0.8), Options(), scales, 1);
  const std::vector<GaitResult> two = SweepPeriod(model, Wave(0.8), Options(), scales, 2);
  for (size_t i = 0; i < scales.size(); ++i) EXPECT_EQ(one[i].distance_m, two[i].distance_m);
  EXPECT_EQ(one[1].distance_m, a.distance_m);
}

INSTANTIATE_TEST_SUITE_P(Engines, RobotPhysicsTest,
                         testing::Values(RobotEngine::kSoftlabRigid, RobotEngine::kBullet),
                         [](const testing::TestParamInfo<RobotEngine>& info) {
                           return info.param == RobotEngine::kBullet ? "Bullet" : "SoftlabRigid";
                         });

// softlab-rigid's own claims: static friction holds exactly, the crawl is
// converged in the step, and bodies that are not joined collide.

TEST(SoftlabRigidTest, HeldUnderSteadyActuationTheRobotDoesNotCreep) {
  const RobotModel model = ReadRobotFile(kPneumatic);
  const double dt = DefaultGaitStep(RobotEngine::kSoftlabRigid);
  RobotWorld world(model, {dt, 10, RobotEngine::kSoftlabRigid});
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  for (long step = 0; step < std::lround(3.0 / dt); ++step) {
    for (int a = 0; a < 4; ++a) world.SetActuator(a, world.time_s() >= 0.2);
    if (step == std::lround(1.0 / dt)) start = world.CenterOfMass();
    world.Step();
  }
  // Every contact sticks: the multipliers settle to 1e-6 m/s of slip, 2 um over the 2 s.
  constexpr double kDriftTolerance = 1e-5;  // m (the limit: 1e-4)
  EXPECT_LT((world.CenterOfMass() - start).head<2>().norm(), kDriftTolerance);
  EXPECT_EQ(world.CheckHealth(10, 0.005), "");
}

TEST(SoftlabRigidTest, TheWaveCrawlsTheSameAtHalfTheStep) {
  const RobotModel model = ReadRobotFile(kPneumatic);
  GaitOptions options;  // softlab-rigid at its default step
  ASSERT_EQ(options.model, RobotEngine::kSoftlabRigid);
  Gait reversed = Wave(1.2);
  std::reverse(reversed.on_fraction.begin(), reversed.on_fraction.end());
  std::reverse(reversed.off_fraction.begin(), reversed.off_fraction.end());
  for (const Gait& gait : {Wave(1.2), reversed}) {
    const double scored = EvaluateGait(model, gait, options).distance_per_period_m;
    GaitOptions halved = options;
    halved.dt_s /= 2;
    const double again = EvaluateGait(model, gait, halved).distance_per_period_m;
    constexpr double kStepTolerance = 0.03;  // relative: what replay --check-step accepts
    EXPECT_GT(std::fabs(scored), 5e-4);
    EXPECT_NEAR(again, scored, kStepTolerance * std::fabs(scored));
  }
}

TEST(SoftlabRigidTest, BodiesNotJoinedRestOnEachOther) {
  // Two 20 mm cubes, not joined: b dropped 5 mm onto a, which stands on the ground.
  json robot = TwoBodies("spherical", {{"bend_n_m_rad", {0.1, 0.1}}}, 9.81);
  robot["segments"][0]["center_m"] = {0.0, 0.0, 0.0105};
  robot["segments"][1]["center_m"] = {0.0, 0.0, 0.035};
  robot["joints"] = json::array();
  const RobotModel model = Parse(robot);
  const double dt = DefaultGaitStep(RobotEngine::kSoftlabRigid);
  RobotWorld world(model, {dt, 10, RobotEngine::kSoftlabRigid});
  for (long step = 0; step < std::lround(1.0 / dt); ++step) world.Step();
  // Their corner spheres touch: b's centre one cube above a's.
  constexpr double kRestTolerance = 1e-5;  // m
  EXPECT_NEAR(world.BodyPosition(0).z(), 0.01, kRestTolerance);
  EXPECT_NEAR(world.BodyPosition(1).z(), 0.03, kRestTolerance);
  EXPECT_NEAR(world.BodyPosition(1).x(), 0.0, kRestTolerance);
}

TEST(SoftlabRigidTest, JointsThatCloseALoopAreRefused) {
  json robot = TwoBodies("spherical", {{"bend_n_m_rad", {0.1, 0.1}}}, 9.81);
  robot["joints"].push_back(robot["joints"][0]);
  robot["joints"][1]["name"] = "again";
  const RobotModel model = Parse(robot);
  try {
    RobotWorld world(model, {0.005, 10, RobotEngine::kSoftlabRigid});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "robot 'pair': joint 'again' closes a loop of joints; the softlab-rigid model needs "
                           "joints that form a tree (use --model bullet)");
  }
}

TEST(RobotTest, SectionSpringsFollowBeamTheory) {
  RobotMaterial material;
  material.youngs_modulus_pa = 2e5;
  material.poisson_ratio = 0.5 - 1e-9;
  material.damping_s = 0.01;
  const JointSection square{true, 0.05, 0.01, 0.01};
  const JointSpring spring = SectionSpring(square, material);
  const double e = 2e5, g = e / 3, a = 0.01, l = 0.05;
  EXPECT_DOUBLE_EQ(spring.linear_n_m, e * a * a / l);
  EXPECT_DOUBLE_EQ(spring.bend_n_m_rad[0], e * a * a * a * a / 12 / l);
  // Torsion constant of a square: 0.1406 a^4 (Roark).
  EXPECT_NEAR(spring.twist_n_m_rad, g * 0.1406 * a * a * a * a / l, 0.005 * spring.twist_n_m_rad);
  EXPECT_DOUBLE_EQ(spring.linear_damping_n_s_m, 0.01 * spring.linear_n_m);
}

std::string ErrorOf(const json& robot) {
  try {
    Parse(robot);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(RobotTest, BadRobotFilesAreRejectedWithTheFieldNamed) {
  json robot = TwoBodies("spherical", {{"bend_n_m_rad", {0.1, 0.1}}}, 9.81);
  json missing = robot;
  missing.erase("markers");
  EXPECT_EQ(ErrorOf(missing), "test.json: /: missing field 'markers'");
  json unknown = robot;
  unknown["joints"][0]["type"] = "slider";
  EXPECT_EQ(ErrorOf(unknown),
            "test.json: /joints/0/type: unknown joint type 'slider' (fixed, hinge, spherical, prismatic_spherical)");
  json negative = robot;
  negative["segments"][1]["mass_kg"] = -0.02;
  EXPECT_EQ(ErrorOf(negative), "test.json: /segments/1/mass_kg: must be positive, not -0.02");
  json no_body = robot;
  no_body["joints"][0]["body_b"] = "c";
  EXPECT_EQ(ErrorOf(no_body), "test.json: /joints/0/body_b: no body called 'c' (bodies: a, b)");
  json both = robot;
  both["joints"][0]["section_m"] = {0.01, 0.02, 0.02};
  EXPECT_EQ(ErrorOf(both), "test.json: /joints/0: give exactly one of 'section_m' and 'spring'");
  EXPECT_NE(ErrorOf(json::parse("{\"format\": \"softlab.robot/2\"}")).find("\"format\" must be \"softlab.robot/1\""),
            std::string::npos);
  try {
    ParseRobotJson("{\n  \"format\": \"softlab.robot/1\",\n  \"name\": \n}", "broken.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("broken.json:4: JSON syntax error at column 1", 0), 0u) << e.what();
  }
}

TEST(RobotTest, GaitsOfTheWrongShapeAreRejected) {
  const RobotModel model = ReadRobotFile(kPneumatic);
  Gait short_gait{1.0, {0.1}, {0.2}};
  try {
    EvaluateGait(model, short_gait, GaitOptions());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "the gait switches 1 actuators but robot 'pneumatic' has 4");
  }
  Gait bad_fraction = Wave(1.0);
  bad_fraction.off_fraction[2] = 1.5;
  EXPECT_THROW(CheckGait(model, bad_fraction), InputError);
}

}  // namespace
}  // namespace softlab
