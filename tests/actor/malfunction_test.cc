#include "actor/malfunction.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "actor/ant_env.h"

namespace rqf {
namespace {

namespace ix = obs_index;

JointAction RandomAction(std::mt19937_64& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  JointAction a;
  for (auto& agent : a) {
    for (float& v : agent) v = u(rng);
  }
  return a;
}

double JointDrift(const AntEnv& env, int agent) {
  const LegIndices& leg = env.ant().leg(agent);
  const std::array<double, 2> target = *env.lock_target(agent);
  return std::max(std::abs(env.data()->qpos[leg.hip_qpos] - target[0]),
                  std::abs(env.data()->qpos[leg.ankle_qpos] - target[1]));
}

TEST(MalfunctionSpecTest, ParsesWhatItPrints) {
  for (const MalfunctionSpec& spec :
       {MalfunctionSpec::None(), MalfunctionSpec::ZeroAction(), MalfunctionSpec::LockedJoint(),
        MalfunctionSpec::Noisy(0.25), MalfunctionSpec::Inverted()}) {
    EXPECT_EQ(MalfunctionSpec::Parse(spec.ToString()), spec) << spec.ToString();
  }
  EXPECT_EQ(MalfunctionSpec::Noisy(0.25).ToString(), "noisy:0.25");
}

TEST(MalfunctionSpecTest, RejectsUnknownNamesAndBadSigma) {
  EXPECT_THROW(MalfunctionSpec::Parse("broken"), std::invalid_argument);
  EXPECT_THROW(MalfunctionSpec::Parse("noisy:"), std::invalid_argument);
  EXPECT_THROW(MalfunctionSpec::Parse("noisy:-1"), std::invalid_argument);
  EXPECT_THROW(MalfunctionSpec::Parse("noisy:0.1x"), std::invalid_argument);
  EXPECT_THROW(MalfunctionSpec::Noisy(0.0).Validate(), std::invalid_argument);
  EXPECT_THROW(MalfunctionSpec::Noisy(std::nan("")).Validate(), std::invalid_argument);
}

class MalfunctionEnvTest : public ::testing::Test {
 protected:
  std::shared_ptr<const AntModel> ant_ = AntModel::Load();
};

TEST_F(MalfunctionEnvTest, LockedJointDriftsLessThanOneHundredthRadianFromReset) {
  for (int agent = 0; agent < kNumAgents; ++agent) {
    AntEnv env(ant_, AntEnvConfig{.seed = 100u + agent});
    env.SetMalfunction(agent, MalfunctionSpec::LockedJoint());
    std::mt19937_64 policy(agent);
    double max_drift = 0.0;
    int steps = 0;
    // 100 locked steps; a flip ends an episode early, and the next one locks the leg at its new start.
    while (steps < 100) {
      env.Reset();
      StepResult r;
      while (!r.done() && steps < 100) {
        r = env.Step(RandomAction(policy));
        ++steps;
        max_drift = std::max(max_drift, JointDrift(env, agent));
        EXPECT_EQ(r.applied_control[agent], (AgentAction{0.0f, 0.0f}));
      }
    }
    EXPECT_LT(max_drift, 0.01) << "agent " << agent;
    RecordProperty("max_drift_rad_agent_" + std::to_string(agent), std::to_string(max_drift));
    RecordProperty("episodes_agent_" + std::to_string(agent), std::to_string(env.stats().episodes));
  }
}

TEST_F(MalfunctionEnvTest, LockedJointSwitchedOnMidEpisodeHoldsTheAngleAtOnsetForHundredSteps) {
  // Random legs flip the ant now and then; every attempt must hold the lock, and one (of at most ten seeds)
  // must run the full 100 locked steps.
  double max_drift = 0.0;
  int full_runs = 0;
  for (std::uint64_t seed = 9; seed < 19 && full_runs == 0; ++seed) {
    AntEnv env(ant_, AntEnvConfig{.max_episode_steps = 1000, .seed = seed});
    env.Reset();
    std::mt19937_64 policy(seed);
    bool flipped_early = false;
    for (int t = 0; t < 20 && !flipped_early; ++t) flipped_early = env.Step(RandomAction(policy)).done();
    if (flipped_early) continue;
    const LegIndices& leg = ant_->leg(1);
    const double hip_at_onset = env.data()->qpos[leg.hip_qpos];
    const double ankle_at_onset = env.data()->qpos[leg.ankle_qpos];
    env.SetMalfunction(1, MalfunctionSpec::LockedJoint());
    ASSERT_TRUE(env.lock_target(1).has_value());
    const std::array<double, 2> target = *env.lock_target(1);
    // The angle at the onset, clamped into the joint's range (a strong motor can push a joint past its soft
    // limit; a lock there would fight the limit constraint).
    const int hip_joint = ant_->model()->dof_jntid[leg.hip_dof];
    EXPECT_DOUBLE_EQ(target[0], std::clamp(hip_at_onset, ant_->model()->jnt_range[2 * hip_joint],
                                           ant_->model()->jnt_range[2 * hip_joint + 1]));
    EXPECT_EQ(env.data()->qvel[leg.hip_dof], 0.0);  // the onset stops the joint
    // A joint caught past its limit is pulled back onto it during the first step; the hold starts there.
    const double past_limit =
        std::max(std::abs(hip_at_onset - target[0]), std::abs(ankle_at_onset - target[1]));
    int steps = 0;
    StepResult r;
    while (!r.done() && steps < 100) {
      r = env.Step(RandomAction(policy));
      ++steps;
      if (steps == 1) {
        EXPECT_LT(JointDrift(env, 1), std::max(0.01, past_limit));
      } else {
        max_drift = std::max(max_drift, JointDrift(env, 1));
      }
    }
    if (steps == 100) ++full_runs;
  }
  EXPECT_EQ(full_runs, 1);
  EXPECT_LT(max_drift, 0.01);
  RecordProperty("max_drift_rad", std::to_string(max_drift));
}

TEST_F(MalfunctionEnvTest, ZeroActionAppliesAndRecordsZerosForThatAgentOnly) {
  AntEnv env(ant_, AntEnvConfig{});
  env.SetMalfunction(2, MalfunctionSpec::ZeroAction());
  env.Reset(3);
  std::mt19937_64 policy(3);
  for (int t = 0; t < 10; ++t) {
    JointAction a = RandomAction(policy);
    StepResult r = env.Step(a);
    EXPECT_EQ(r.recorded_action[2], (AgentAction{0.0f, 0.0f}));
    EXPECT_EQ(r.applied_control[2], (AgentAction{0.0f, 0.0f}));
    EXPECT_EQ(env.data()->ctrl[ant_->leg(2).hip_actuator], 0.0);
    EXPECT_EQ(env.data()->ctrl[ant_->leg(2).ankle_actuator], 0.0);
    for (int other : {0, 1, 3}) {
      EXPECT_EQ(r.recorded_action[other], a[other]);
      EXPECT_EQ(r.applied_control[other], a[other]);
    }
  }
}

TEST_F(MalfunctionEnvTest, InvertedNegatesTheLegsControlButRecordsTheAgentsAction) {
  AntEnv env(ant_, AntEnvConfig{});
  env.SetMalfunction(0, MalfunctionSpec::Inverted());
  env.Reset(4);
  JointAction a{};
  a[0] = {0.7f, -0.3f};
  a[1] = {0.2f, 0.4f};
  StepResult r = env.Step(a);
  EXPECT_EQ(r.applied_control[0], (AgentAction{-0.7f, 0.3f}));
  EXPECT_EQ(r.recorded_action[0], a[0]);
  EXPECT_FLOAT_EQ(env.data()->ctrl[ant_->leg(0).hip_actuator], -0.7f);
  EXPECT_FLOAT_EQ(env.data()->ctrl[ant_->leg(0).ankle_actuator], 0.3f);
  EXPECT_EQ(r.applied_control[1], a[1]);
}

TEST_F(MalfunctionEnvTest, NoisyAddsGaussianNoiseOfTheGivenSigmaClippedToTheBox) {
  const double sigma = 0.2;
  AntEnv env(ant_, AntEnvConfig{.max_episode_steps = 100000});
  env.SetMalfunction(3, MalfunctionSpec::Noisy(sigma));
  env.Reset(6);
  double sum = 0.0, sum_sq = 0.0;
  int n = 0;
  JointAction a{};
  a[3] = {0.0f, 0.95f};
  for (int t = 0; t < 1000; ++t) {
    StepResult r = env.Step(a);
    ASSERT_FALSE(r.done());
    const double noise = r.applied_control[3][0];
    sum += noise;
    sum_sq += noise * noise;
    ++n;
    EXPECT_LE(r.applied_control[3][1], 1.0f);  // 0.95 + noise is clipped
    EXPECT_EQ(r.recorded_action[3], a[3]);
    EXPECT_EQ(r.applied_control[0], a[0]);
  }
  const double mean = sum / n;
  const double sd = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4 * sigma / std::sqrt(n));
  EXPECT_NEAR(sd, sigma, 0.1 * sigma);
}

TEST_F(MalfunctionEnvTest, SeveralAgentsCanBeBrokenAtOnce) {
  AntEnv env(ant_, AntEnvConfig{});
  env.SetMalfunction(0, MalfunctionSpec::ZeroAction());
  env.SetMalfunction(1, MalfunctionSpec::Inverted());
  env.SetMalfunction(3, MalfunctionSpec::LockedJoint());
  env.Reset(8);
  JointAction a{};
  for (int agent = 0; agent < kNumAgents; ++agent) a[agent] = {0.5f, -0.5f};
  StepResult r = env.Step(a);
  EXPECT_EQ(r.applied_control[0], (AgentAction{0.0f, 0.0f}));
  EXPECT_EQ(r.applied_control[1], (AgentAction{-0.5f, 0.5f}));
  EXPECT_EQ(r.applied_control[2], a[2]);
  EXPECT_EQ(r.applied_control[3], (AgentAction{0.0f, 0.0f}));
  EXPECT_LT(JointDrift(env, 3), 0.01);
}

TEST_F(MalfunctionEnvTest, SwitchingOffMidEpisodeRestoresNormalControl) {
  AntEnv env(ant_, AntEnvConfig{.max_episode_steps = 1000});
  env.Reset(10);
  std::mt19937_64 policy(10);
  for (MalfunctionSpec spec : {MalfunctionSpec::ZeroAction(), MalfunctionSpec::Inverted(),
                               MalfunctionSpec::Noisy(0.5), MalfunctionSpec::LockedJoint()}) {
    env.SetMalfunction(1, spec);
    for (int t = 0; t < 5; ++t) env.Step(RandomAction(policy));
    env.SetMalfunction(1, MalfunctionSpec::None());
    EXPECT_FALSE(env.lock_target(1).has_value());
    JointAction a = RandomAction(policy);
    StepResult r = env.Step(a);
    EXPECT_EQ(r.applied_control[1], a[1]) << spec.ToString();
    EXPECT_EQ(r.recorded_action[1], a[1]) << spec.ToString();
    EXPECT_FLOAT_EQ(env.data()->ctrl[ant_->leg(1).hip_actuator], a[1][0]);
    EXPECT_EQ(env.data()->qfrc_applied[ant_->leg(1).hip_dof], 0.0) << "lock torque left behind";
  }
  // An unlocked leg moves again when driven.
  env.SetMalfunction(1, MalfunctionSpec::LockedJoint());
  env.Step(JointAction{});
  env.SetMalfunction(1, MalfunctionSpec::None());
  const double hip_before = env.data()->qpos[ant_->leg(1).hip_qpos];
  JointAction push{};
  push[1] = {hip_before > 0 ? -1.0f : 1.0f, 0.0f};
  env.Step(push);
  EXPECT_GT(std::abs(env.data()->qpos[ant_->leg(1).hip_qpos] - hip_before), 0.05);
}

TEST_F(MalfunctionEnvTest, MalfunctionPersistsAcrossEpisodesUntilCleared) {
  AntEnv env(ant_, AntEnvConfig{.max_episode_steps = 5});
  env.SetMalfunction(2, MalfunctionSpec::ZeroAction());
  JointAction a{};
  a[2] = {1.0f, 1.0f};
  for (int episode = 0; episode < 2; ++episode) {
    env.Reset();
    StepResult r;
    while (!r.done()) {
      r = env.Step(a);
      EXPECT_EQ(r.recorded_action[2], (AgentAction{0.0f, 0.0f}));
    }
  }
  env.ClearMalfunctions();
  env.Reset();
  EXPECT_EQ(env.Step(a).recorded_action[2], a[2]);
  EXPECT_THROW(env.SetMalfunction(4, MalfunctionSpec::None()), std::out_of_range);
  EXPECT_THROW(env.SetMalfunction(0, MalfunctionSpec::Noisy(-1.0)), std::invalid_argument);
}

}  // namespace
}  // namespace rqf
