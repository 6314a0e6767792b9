#include "actor/ant_env.h"

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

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

// qpos of an ant with the given torso height and orientation, hips at 0 and ankles inside their ranges.
std::vector<mjtNum> Pose(const AntModel& ant, double z, std::array<double, 4> quat_wxyz) {
  const mjModel* m = ant.model();
  std::vector<mjtNum> qpos(m->qpos0, m->qpos0 + m->nq);
  qpos[2] = z;
  for (int k = 0; k < 4; ++k) qpos[3 + k] = quat_wxyz[k];
  for (int agent = 0; agent < kNumAgents; ++agent) {
    const int jnt = m->dof_jntid[ant.leg(agent).ankle_dof];
    qpos[ant.leg(agent).ankle_qpos] = 0.5 * (m->jnt_range[2 * jnt] + m->jnt_range[2 * jnt + 1]);
  }
  return qpos;
}

class AntEnvTest : public ::testing::Test {
 protected:
  std::shared_ptr<const AntModel> ant_ = AntModel::Load();
};

TEST_F(AntEnvTest, EveryAgentObservesFortyTwoValuesInTheDocumentedLayout) {
  AntEnv env(ant_, AntEnvConfig{});
  const mjModel* m = ant_->model();
  std::vector<mjtNum> qpos = Pose(*ant_, 1.0, {std::cos(0.2), std::sin(0.2), 0.0, 0.0});
  std::vector<mjtNum> qvel(m->nv);
  for (int agent = 0; agent < kNumAgents; ++agent) {
    qpos[ant_->leg(agent).hip_qpos] = 0.1 * (agent + 1);
    qvel[ant_->leg(agent).hip_dof] = 1.0 + agent;
    qvel[ant_->leg(agent).ankle_dof] = -1.0 - agent;
  }
  for (int k = 0; k < 6; ++k) qvel[k] = 0.01 * (k + 1);
  const JointObservation& obs = env.ResetToState(qpos, qvel);
  static_assert(std::tuple_size_v<AgentObservation> == 42);
  for (int agent = 0; agent < kNumAgents; ++agent) {
    const AgentObservation& o = obs[agent];
    const LegIndices& leg = ant_->leg(agent);
    EXPECT_FLOAT_EQ(o[ix::kHipAngle], qpos[leg.hip_qpos]);
    EXPECT_FLOAT_EQ(o[ix::kAnkleAngle], qpos[leg.ankle_qpos]);
    EXPECT_FLOAT_EQ(o[ix::kHipVelocity], 1.0 + agent);
    EXPECT_FLOAT_EQ(o[ix::kAnkleVelocity], -1.0 - agent);
    int other = 0;
    for (int a = 0; a < kNumAgents; ++a) {
      if (a == agent) continue;
      EXPECT_FLOAT_EQ(o[ix::kOtherHipAngles + other++], 0.1 * (a + 1)) << "agent " << agent << " other " << a;
    }
    EXPECT_FLOAT_EQ(o[ix::kTorsoHeight], 1.0);
    for (int k = 0; k < 4; ++k) EXPECT_FLOAT_EQ(o[ix::kTorsoQuaternion + k], qpos[3 + k]);
    for (int k = 0; k < 6; ++k) EXPECT_FLOAT_EQ(o[ix::kTorsoVelocity + k], 0.01 * (k + 1));
    // In the air nothing touches the ant: every contact wrench is zero.
    for (int k = 0; k < 4 * ix::kContactForceValues; ++k) EXPECT_EQ(o[ix::kTorsoContactForce + k], 0.0f);
  }
}

TEST_F(AntEnvTest, ContactForcesAreTheLegBodiesClippedExternalWrenches) {
  AntEnv env(ant_, AntEnvConfig{.max_episode_steps = 1000});
  env.Reset(3);
  // Standing on the floor after falling from the initial height.
  StepResult r;
  for (int t = 0; t < 30; ++t) r = env.Step(JointAction{});
  ASSERT_FALSE(r.done());
  const mjData* d = env.data();
  bool some_contact = false;
  for (int agent = 0; agent < kNumAgents; ++agent) {
    const AgentObservation& o = r.observations[agent];
    for (int b = 0; b < 3; ++b) {
      for (int k = 0; k < 6; ++k) {
        const double f = d->cfrc_ext[6 * ant_->leg(agent).bodies[b] + k];
        const float seen = o[ix::kLegContactForce + 6 * b + k];
        EXPECT_FLOAT_EQ(seen, std::clamp(f, -1.0, 1.0));
        EXPECT_LE(std::abs(seen), 1.0f);
        some_contact = some_contact || f != 0.0;
      }
    }
    for (int k = 0; k < 6; ++k) {
      EXPECT_FLOAT_EQ(o[ix::kTorsoContactForce + k],
                      std::clamp(d->cfrc_ext[6 * ant_->torso_body() + k], -1.0, 1.0));
    }
  }
  EXPECT_TRUE(some_contact) << "cfrc_ext stayed zero: was mj_rnePostConstraint called?";
}

TEST_F(AntEnvTest, DrivingAgentZeroActuatesLegOnesJointsOnly) {
  AntEnv env(ant_, AntEnvConfig{});
  const mjModel* m = ant_->model();
  std::vector<mjtNum> qpos = Pose(*ant_, 0.75, {1, 0, 0, 0});
  std::vector<mjtNum> qvel(m->nv, 0.0);
  env.ResetToState(qpos, qvel);
  JointAction action{};
  action[0] = {1.0f, 1.0f};
  StepResult pushed = env.Step(action);
  const mjData* d = env.data();
  const LegIndices& leg1 = ant_->leg(0);
  for (int dof = 0; dof < m->nv; ++dof) {
    const double expected = (dof == leg1.hip_dof || dof == leg1.ankle_dof) ? 150.0 : 0.0;
    EXPECT_DOUBLE_EQ(d->qfrc_actuator[dof], expected) << "dof " << dof;
  }
  EXPECT_EQ(pushed.applied_control[0], (AgentAction{1.0f, 1.0f}));

  // Compared with the same start and no action, leg 1's joints moved, the others barely.
  env.ResetToState(qpos, qvel);
  StepResult idle = env.Step(JointAction{});
  auto moved = [&](int agent, int j) {
    return std::abs(pushed.observations[agent][j] - idle.observations[agent][j]);
  };
  EXPECT_GT(moved(0, ix::kHipAngle), 0.05);
  EXPECT_GT(moved(0, ix::kAnkleAngle), 0.05);
  for (int agent = 1; agent < kNumAgents; ++agent) {
    EXPECT_LT(moved(agent, ix::kHipAngle), 0.2 * moved(0, ix::kHipAngle)) << "agent " << agent;
    EXPECT_LT(moved(agent, ix::kAnkleAngle), 0.2 * moved(0, ix::kAnkleAngle)) << "agent " << agent;
  }
}

TEST(RewardTest, TorsoMovedByDxEarnsDxOverDt) {
  AntEnvConfig config;
  RewardTerms r = ComputeReward(config, 1.0, 1.01, 0.05, /*upside_down=*/false, JointAction{});
  EXPECT_NEAR(r.forward, 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(r.stable, 0.01);
  EXPECT_DOUBLE_EQ(r.ctrl_cost, 0.0);
  EXPECT_NEAR(r.total, 0.21, 1e-12);
}

TEST(RewardTest, ControlCostIsWeightTimesSumOfSquares) {
  AntEnvConfig config;
  config.ctrl_cost_weight = 0.25;
  JointAction a{};
  a[1] = {1.0f, -0.5f};
  a[3] = {0.5f, 0.0f};
  RewardTerms r = ComputeReward(config, 0.0, 0.0, 0.05, false, a);
  EXPECT_DOUBLE_EQ(r.ctrl_cost, 0.25 * 1.5);
  EXPECT_DOUBLE_EQ(r.total, 0.01 - 0.375);
}

TEST_F(AntEnvTest, StepReportsForwardRewardAsTorsoDisplacementOverDt) {
  AntEnv env(ant_, AntEnvConfig{});
  std::vector<mjtNum> qpos = Pose(*ant_, 0.75, {1, 0, 0, 0});
  std::vector<mjtNum> qvel(ant_->model()->nv, 0.0);
  qvel[0] = 1.0;  // torso moving at 1 m/s along +x, in the air
  env.ResetToState(qpos, qvel);
  const double x_before = env.data()->qpos[0];
  StepResult r = env.Step(JointAction{});
  EXPECT_DOUBLE_EQ(r.torso_x, env.data()->qpos[0]);
  EXPECT_DOUBLE_EQ(r.torso_y, env.data()->qpos[1]);
  EXPECT_NEAR(r.reward.forward, (r.torso_x - x_before) / 0.05, 1e-9);
  EXPECT_NEAR(r.reward.forward, 1.0, 0.1);
  EXPECT_DOUBLE_EQ(r.reward.total, r.reward.stable + r.reward.forward - r.reward.ctrl_cost);
}

TEST_F(AntEnvTest, UprightTorsoLyingAtQuarterMetreIsNotUpsideDown) {
  AntEnv env(ant_, AntEnvConfig{});
  std::vector<mjtNum> qpos = Pose(*ant_, 0.26, {1, 0, 0, 0});
  env.ResetToState(qpos, std::vector<mjtNum>(ant_->model()->nv, 0.0));
  EXPECT_FALSE(TorsoUpsideDown(env.data()->qpos + 3));
  StepResult r = env.Step(JointAction{});
  EXPECT_FALSE(r.upside_down);
  EXPECT_FALSE(r.terminal);
  EXPECT_FALSE(r.truncated);
  EXPECT_DOUBLE_EQ(r.reward.stable, 0.01);
}

TEST_F(AntEnvTest, TorsoRotatedHalfATurnIsUpsideDownTerminalWithMinusHundred) {
  AntEnv env(ant_, AntEnvConfig{});
  std::vector<mjtNum> qpos = Pose(*ant_, 0.26, {0, 1, 0, 0});  // 180 degrees about x
  env.ResetToState(qpos, std::vector<mjtNum>(ant_->model()->nv, 0.0));
  EXPECT_TRUE(TorsoUpsideDown(env.data()->qpos + 3));
  EXPECT_LT(env.data()->xmat[9 * ant_->torso_body() + 8], 0.0);  // the same test on MuJoCo's rotation
  StepResult r = env.Step(JointAction{});
  EXPECT_TRUE(r.upside_down);
  EXPECT_TRUE(r.terminal);
  EXPECT_FALSE(r.truncated);
  EXPECT_DOUBLE_EQ(r.reward.flip, -100.0);
  EXPECT_DOUBLE_EQ(r.reward.total, -100.0);
  EXPECT_DOUBLE_EQ(r.reward.stable, 0.0);
  EXPECT_TRUE(env.episode_over());
  EXPECT_THROW(env.Step(JointAction{}), std::logic_error);
  EXPECT_EQ(env.stats().flips, 1u);
}

TEST_F(AntEnvTest, TiltedButNotInvertedTorsoIsNotUpsideDown) {
  // 80 degrees about y: the z axis still points (slightly) up.
  const double half = 0.5 * 80.0 * M_PI / 180.0;
  const mjtNum tilted[4] = {std::cos(half), 0.0, std::sin(half), 0.0};
  EXPECT_FALSE(TorsoUpsideDown(tilted));
  const double half_over = 0.5 * 100.0 * M_PI / 180.0;
  const mjtNum over[4] = {std::cos(half_over), 0.0, std::sin(half_over), 0.0};
  EXPECT_TRUE(TorsoUpsideDown(over));
}

TEST_F(AntEnvTest, HundredStepsEndTheEpisodeAsTruncationNotTerminal) {
  AntEnv env(ant_, AntEnvConfig{});
  env.Reset(11);
  StepResult r;
  int steps = 0;
  while (!r.done() && steps < 1000) {
    r = env.Step(JointAction{});
    ++steps;
  }
  EXPECT_EQ(steps, 100);
  EXPECT_EQ(r.step, 100);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminal);
}

TEST_F(AntEnvTest, SameSeedGivesIdenticalEpisodesAndAnotherSeedDoesNot) {
  auto run = [&](std::uint64_t seed) {
    AntEnv env(ant_, AntEnvConfig{.seed = seed});
    env.SetMalfunction(2, MalfunctionSpec::Noisy(0.3));
    std::mt19937_64 policy(seed + 100);
    std::vector<float> trace;
    for (int episode = 0; episode < 3; ++episode) {
      const JointObservation& s0 = env.Reset();
      for (const auto& o : s0) trace.insert(trace.end(), o.begin(), o.end());
      StepResult r;
      while (!r.done()) {
        r = env.Step(RandomAction(policy));
        for (const auto& o : r.observations) trace.insert(trace.end(), o.begin(), o.end());
        trace.push_back(static_cast<float>(r.reward.total));
      }
    }
    return trace;
  };
  std::vector<float> a = run(7), b = run(7), c = run(8);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST_F(AntEnvTest, ResetWithSeedRestartsTheStream) {
  AntEnv env(ant_, AntEnvConfig{});
  JointObservation first = env.Reset(42);
  env.Reset();
  EXPECT_NE(env.observations(), first);
  EXPECT_EQ(env.Reset(42), first);
}

TEST(SanitizeActionTest, NanBecomesZeroInfinitiesAndOutOfRangeAreClipped) {
  JointAction a{};
  a[0] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()};
  a[1] = {-std::numeric_limits<float>::infinity(), 3.0f};
  a[2] = {-1.5f, 0.25f};
  SanitizeCounts counts = SanitizeAction(a);
  EXPECT_EQ(counts.non_finite, 3);
  EXPECT_EQ(counts.clipped, 2);
  EXPECT_EQ(a[0], (AgentAction{0.0f, 1.0f}));
  EXPECT_EQ(a[1], (AgentAction{-1.0f, 1.0f}));
  EXPECT_EQ(a[2], (AgentAction{-1.0f, 0.25f}));
}

TEST_F(AntEnvTest, NonFiniteActionIsAppliedByTheRuleAndCounted) {
  AntEnv env(ant_, AntEnvConfig{});
  env.Reset(1);
  JointAction a{};
  a[0] = {std::numeric_limits<float>::quiet_NaN(), 5.0f};
  StepResult r = env.Step(a);
  EXPECT_EQ(r.applied_control[0], (AgentAction{0.0f, 1.0f}));
  EXPECT_EQ(r.recorded_action[0], (AgentAction{0.0f, 1.0f}));
  EXPECT_EQ(env.stats().non_finite_action_values, 1u);
  EXPECT_EQ(env.stats().clipped_action_values, 1u);
  for (const auto& o : r.observations) {
    for (float v : o) EXPECT_TRUE(std::isfinite(v));
  }
}

// Captures what spdlog's default logger writes during a test.
class LogCapture {
 public:
  LogCapture()
      : sink_(std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(128)), previous_(spdlog::default_logger()) {
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("capture", sink_));
  }
  ~LogCapture() { spdlog::set_default_logger(previous_); }
  bool Contains(const std::string& text) const {
    for (const std::string& line : sink_->last_formatted()) {
      if (line.find(text) != std::string::npos) return true;
    }
    return false;
  }

 private:
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
  std::shared_ptr<spdlog::logger> previous_;
};

enum class Corruption { kNanQvel, kHugeQpos, kNanAppliedForce };

class BadStateTest : public AntEnvTest, public ::testing::WithParamInterface<Corruption> {};

TEST_P(BadStateTest, InjectedBadStateEndsTheEpisodeCleanlyAsTruncatedWithAWarning) {
  LogCapture log;
  AntEnv env(ant_, AntEnvConfig{});
  env.Reset(5);
  std::mt19937_64 policy(5);
  for (int t = 0; t < 10; ++t) env.Step(RandomAction(policy));
  mjData* d = env.mutable_data();
  switch (GetParam()) {
    case Corruption::kNanQvel:
      d->qvel[3] = std::numeric_limits<double>::quiet_NaN();
      break;
    case Corruption::kHugeQpos:
      d->qpos[0] = 1e20;
      break;
    case Corruption::kNanAppliedForce:  // reaches qacc
      d->qfrc_applied[0] = std::numeric_limits<double>::quiet_NaN();
      break;
  }
  StepResult r = env.Step(RandomAction(policy));
  EXPECT_TRUE(r.diverged);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminal);
  EXPECT_DOUBLE_EQ(r.reward.total, 0.0);
  for (const auto& o : r.observations) {
    for (float v : o) EXPECT_TRUE(std::isfinite(v));
  }
  EXPECT_TRUE(log.Contains("diverged")) << "no warning logged";
  EXPECT_EQ(env.stats().diverged_episodes, 1u);
  EXPECT_THROW(env.Step(JointAction{}), std::logic_error);

  // The next episode is normal.
  env.Reset();
  for (int t = 0; t < 100; ++t) {
    StepResult next = env.Step(RandomAction(policy));
    EXPECT_FALSE(next.diverged);
    for (const auto& o : next.observations) {
      for (float v : o) ASSERT_TRUE(std::isfinite(v));
    }
    if (next.done()) break;
  }
}

INSTANTIATE_TEST_SUITE_P(Corruptions, BadStateTest,
                         ::testing::Values(Corruption::kNanQvel, Corruption::kHugeQpos,
                                           Corruption::kNanAppliedForce));

TEST(AntEnvConfigTest, BadFieldsAreRejectedByName) {
  AntEnvConfig c;
  c.frame_skip = 0;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c = AntEnvConfig{};
  c.ctrl_cost_weight = std::nan("");
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c = AntEnvConfig{};
  c.max_episode_steps = 0;
  EXPECT_THROW(AntEnv(AntModel::Load(), c), std::invalid_argument);
}

TEST_F(AntEnvTest, ResetToStateRejectsWrongSizesAndNonFiniteValues) {
  AntEnv env(ant_, AntEnvConfig{});
  std::vector<mjtNum> qpos(15, 0.0), qvel(14, 0.0);
  qpos[3] = 1.0;
  EXPECT_THROW(env.ResetToState(std::span(qpos).first(14), qvel), std::invalid_argument);
  qvel[0] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(env.ResetToState(qpos, qvel), std::invalid_argument);
}

}  // namespace
}  // namespace rqf
