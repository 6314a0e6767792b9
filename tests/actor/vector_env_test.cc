#include "actor/vector_env.h"

#include <gtest/gtest.h>

#include <random>

namespace rqf {
namespace {

JointAction RandomAction(std::mt19937_64& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  JointAction a;
  for (auto& agent : a) {
    for (float& v : agent) v = u(rng);
  }
  return a;
}

TEST(VectorEnvTest, EnvironmentsShareOneModelAndOwnTheirData) {
  auto ant = AntModel::Load();
  VectorEnv envs(ant, AntEnvConfig{}, 4);
  ASSERT_EQ(envs.size(), 4);
  for (int k = 0; k < envs.size(); ++k) {
    EXPECT_EQ(&envs.env(k).ant(), ant.get());
    for (int j = 0; j < k; ++j) EXPECT_NE(envs.env(k).data(), envs.env(j).data());
  }
  EXPECT_EQ(ant.use_count(), 5);
}

TEST(VectorEnvTest, EnvKBehavesLikeASingleEnvSeededWithSeedPlusK) {
  auto ant = AntModel::Load();
  const AntEnvConfig config{.seed = 50};
  VectorEnv envs(ant, config, 3);
  std::vector<JointObservation> s0 = envs.ResetAll();
  AntEnv single(ant, AntEnvConfig{.seed = 52});
  EXPECT_EQ(single.Reset(), s0[2]);
  EXPECT_NE(s0[0], s0[1]);
  std::mt19937_64 policy(1);
  for (int t = 0; t < 20; ++t) {
    std::vector<JointAction> actions(3);
    for (auto& a : actions) a = RandomAction(policy);
    VectorStep step = envs.StepAll(actions);
    StepResult r = single.Step(actions[2]);
    EXPECT_EQ(step.results[2].observations, r.observations);
    EXPECT_EQ(step.results[2].reward.total, r.reward.total);
    if (r.done()) break;
  }
}

TEST(VectorEnvTest, EndedEpisodesAreResetAndTheirFreshObservationsReturned) {
  auto ant = AntModel::Load();
  VectorEnv envs(ant, AntEnvConfig{.max_episode_steps = 3}, 2);
  envs.ResetAll();
  std::vector<JointAction> actions(2);
  VectorStep step;
  for (int t = 0; t < 3; ++t) step = envs.StepAll(actions);
  for (int k = 0; k < 2; ++k) {
    EXPECT_TRUE(step.results[k].truncated);
    EXPECT_EQ(envs.env(k).episode_step(), 0);
    EXPECT_EQ(step.observations[k], envs.env(k).observations());
    EXPECT_NE(step.observations[k], step.results[k].observations);
  }
  EXPECT_EQ(envs.stats().episodes, 4u);
  EXPECT_THROW(envs.StepAll(std::vector<JointAction>(3)), std::invalid_argument);
  EXPECT_THROW(VectorEnv(ant, AntEnvConfig{}, 0), std::invalid_argument);
}

TEST(VectorEnvTest, MalfunctionReachesEveryEnvironment) {
  auto ant = AntModel::Load();
  VectorEnv envs(ant, AntEnvConfig{}, 3);
  envs.ResetAll();
  envs.SetMalfunction(1, MalfunctionSpec::ZeroAction());
  std::vector<JointAction> actions(3);
  for (auto& a : actions) a[1] = {1.0f, 1.0f};
  VectorStep step = envs.StepAll(actions);
  for (const StepResult& r : step.results) EXPECT_EQ(r.recorded_action[1], (AgentAction{0.0f, 0.0f}));
}

}  // namespace
}  // namespace rqf
