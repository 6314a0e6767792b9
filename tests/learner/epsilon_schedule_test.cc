#include "learner/epsilon_schedule.h"

#include <gtest/gtest.h>

namespace rqf {
namespace {

TEST(EpsilonScheduleTest, DecaysLinearlyByGlobalEpisodeThenStaysAtTheEnd) {
  EpsilonSchedule epsilon(/*start=*/1.0, /*end=*/0.05, /*decay_episodes=*/30000);
  EXPECT_DOUBLE_EQ(epsilon.At(0), 1.0);
  EXPECT_DOUBLE_EQ(epsilon.At(15000), 1.0 + (0.05 - 1.0) * 0.5);
  EXPECT_DOUBLE_EQ(epsilon.At(7500), 1.0 + (0.05 - 1.0) * 0.25);
  EXPECT_DOUBLE_EQ(epsilon.At(30000), 0.05);
  EXPECT_DOUBLE_EQ(epsilon.At(60000), 0.05);
  // Equal steps in episodes give equal steps in epsilon.
  EXPECT_NEAR(epsilon.At(1000) - epsilon.At(0), epsilon.At(21000) - epsilon.At(20000), 1e-12);
}

TEST(EpsilonScheduleTest, ZeroDecayEpisodesMeansTheEndValueFromTheStart) {
  EpsilonSchedule epsilon(1.0, 0.2, 0);
  EXPECT_DOUBLE_EQ(epsilon.At(0), 0.2);
  EXPECT_DOUBLE_EQ(epsilon.At(5), 0.2);
}

TEST(EpsilonScheduleTest, ReadsTheExplorationConfig) {
  config::ExplorationConfig exploration;
  exploration.set_epsilon_start(0.9);
  exploration.set_epsilon_end(0.1);
  exploration.set_epsilon_decay_episodes(8);
  EpsilonSchedule epsilon(exploration);
  EXPECT_DOUBLE_EQ(epsilon.At(4), 0.5);
}

}  // namespace
}  // namespace rqf
