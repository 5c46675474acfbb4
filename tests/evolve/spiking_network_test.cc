// The spiking controller's rules, step by step: firing strictly above the
// limit, decay, persistence, reset, the duty-cycle window and the gene layout.

#include "softlab/evolve/spiking_network.h"

#include <gtest/gtest.h>

namespace softlab {
namespace {

constexpr double kExact = 1e-12;

TEST(SpikingNodeTest, FiresWhenTheSumCrossesTheLimitAndNotBefore) {
  SpikingNode node({/*offset=*/0.0, /*limit=*/1.0, /*decay=*/0.0});
  EXPECT_FALSE(node.Step(0.3));
  EXPECT_FALSE(node.Step(0.3));
  EXPECT_FALSE(node.Step(0.3));
  EXPECT_NEAR(node.counter(), 0.9, kExact);
  EXPECT_TRUE(node.Step(0.3));  // 1.2 > 1
}

TEST(SpikingNodeTest, ASumEqualToTheLimitDoesNotFire) {
  SpikingNode node({0.0, 1.0, 0.0});
  EXPECT_FALSE(node.Step(1.0));
  EXPECT_NEAR(node.counter(), 1.0, kExact);
  EXPECT_TRUE(node.Step(1e-6));
}

TEST(SpikingNodeTest, DecaysByItsRateWhileSilentAndNeverBelowZero) {
  SpikingNode node({0.0, 1.0, 0.1});
  EXPECT_FALSE(node.Step(0.5));
  EXPECT_NEAR(node.counter(), 0.4, kExact);
  EXPECT_FALSE(node.Step(0.0));
  EXPECT_NEAR(node.counter(), 0.3, kExact);
  for (int s = 0; s < 10; ++s) node.Step(0.0);
  EXPECT_EQ(node.counter(), 0.0);
  EXPECT_FALSE(node.Step(-5.0));  // inhibition cannot bank a debt
  EXPECT_EQ(node.counter(), 0.0);
}

TEST(SpikingNodeTest, PersistsAcrossStepsSoSmallInputsAccumulate) {
  SpikingNode node({0.0, 1.0, 0.05});
  // Net +0.15 per silent step: fires on the step the counter passes 1.
  int fired_at = -1;
  for (int s = 1; s <= 20 && fired_at < 0; ++s) {
    if (node.Step(0.2)) fired_at = s;
  }
  // Counter before step s's decay: 0.2 + 0.15 (s - 1); exceeds 1 first at s = 7 (1.1).
  EXPECT_EQ(fired_at, 7);
}

TEST(SpikingNodeTest, ResetsToZeroOnASpike) {
  SpikingNode node({0.0, 1.0, 0.0});
  EXPECT_TRUE(node.Step(1.7));
  EXPECT_EQ(node.counter(), 0.0);
  EXPECT_FALSE(node.Step(0.9));
  EXPECT_NEAR(node.counter(), 0.9, kExact);
}

TEST(SpikingNodeTest, OffsetIsAddedEveryStep) {
  SpikingNode node({/*offset=*/0.25, 1.0, 0.0});
  int spikes = 0;
  for (int s = 0; s < 100; ++s) spikes += node.Step(0.0) ? 1 : 0;
  EXPECT_EQ(spikes, 20);  // fires every 5th step: 1.25 > 1
}

// A window holding `spikes` spikes spread over its 100 steps.
DutyCycle WindowWith(int spikes) {
  DutyCycle duty(100, 0.3);
  for (int s = 0; s < 100; ++s) duty.Push(s < spikes);
  return duty;
}

TEST(DutyCycleTest, TwentyNinePercentStaysInactiveAndThirtyOneActivates) {
  EXPECT_FALSE(WindowWith(29).active());
  EXPECT_FALSE(WindowWith(30).active());  // "above 30%"
  EXPECT_TRUE(WindowWith(31).active());
  EXPECT_NEAR(WindowWith(31).rate(), 0.31, kExact);
}

TEST(DutyCycleTest, OnlyTheLastWindowCounts) {
  DutyCycle duty = WindowWith(100);
  EXPECT_TRUE(duty.active());
  for (int s = 0; s < 69; ++s) duty.Push(false);
  EXPECT_TRUE(duty.active());   // 31 of the last 100
  EXPECT_FALSE(duty.Push(false));  // 30
}

TEST(DutyCycleTest, StepsBeforeTheFirstCountAsSilent) {
  DutyCycle duty(100, 0.3);
  for (int s = 0; s < 30; ++s) EXPECT_FALSE(duty.Push(true));
  EXPECT_TRUE(duty.Push(true));  // the 31st spike
}

TEST(MuscleNetworkTest, GenesAreInputWeightsThenOutputWeights) {
  SnnOptions o;
  o.hidden = 2;
  o.node = {0.0, 1.0, 0.0};
  ASSERT_EQ(GenesPerNetwork(o), 4 * 2 + 2);
  // Hidden 0 listens to input 1 only, hidden 1 to nothing; the output
  // weighs hidden 0 by 2 (one spike fires it) and hidden 1 by 0.
  const std::vector<double> genes{0, 1, 0, 0, /**/ 0, 0, 0, 0, /**/ 2, 0};
  MuscleNetwork network(o, genes.data());
  const double inputs[4] = {5.0, 0.6, 5.0, 5.0};
  EXPECT_FALSE(network.Step(inputs));  // hidden 0 at 0.6
  EXPECT_TRUE(network.Step(inputs));   // hidden 0 fires (1.2), the output sees 2 the same step
  EXPECT_FALSE(network.Step(inputs));
  EXPECT_TRUE(network.Step(inputs));
}

TEST(MuscleNetworkTest, EvolvedThresholdsFollowTheWeights) {
  SnnOptions o;
  o.hidden = 1;
  o.node.decay = 0.0;
  o.evolve_thresholds = true;
  ASSERT_EQ(GenesPerNetwork(o), 4 + 1 + 2 * 2);
  // Hidden: offset 0.5, limit 0.9, no weights: fires every second step.
  // Output: offset 0, limit 0.5, weight 1 from the hidden node.
  const std::vector<double> genes{0, 0, 0, 0, 1.0, 0.5, 0.9, 0.0, 0.5};
  MuscleNetwork network(o, genes.data());
  const double inputs[4] = {0, 0, 0, 0};
  std::vector<bool> out;
  for (int s = 0; s < 4; ++s) out.push_back(network.Step(inputs));
  EXPECT_EQ(out, (std::vector<bool>{false, true, false, true}));
}

TEST(SnnOptionsTest, BadValuesAreRejectedWithTheField) {
  const Json json = {{"hidden", 0}};
  try {
    ParseSnnOptions(JsonField(json, "robot.json", "/controller"));
    FAIL() << "accepted hidden = 0";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("robot.json: /controller: hidden nodes must be 1 to 64 (got 0)"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace softlab
