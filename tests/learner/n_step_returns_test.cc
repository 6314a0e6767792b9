// n-step returns composed by the replay from one-step transitions linked by EpisodeChains.
#include <cmath>

#include <gtest/gtest.h>

#include "learner/episode_chains.h"
#include "learner/replay_buffer.h"

namespace rqf {
namespace {

const ReplayShape kShape{/*num_agents=*/2, /*observation_dim=*/3, /*action_dim=*/1};

// Observations of step t of an episode: every entry t + 100 * episode, so that episodes never share one.
Matrix<float> Observation(int episode, int t) {
  return Matrix<float>::Constant(kShape.observation_dim, kShape.num_agents, float(t + 100 * episode));
}

struct Step {
  int episode;
  int t;
  float reward;
  bool terminal = false;
  bool truncated = false;
};

int64_t InsertStep(EpisodeChains& chains, ReplayBuffer& replay, uint32_t actor, const Step& s) {
  const Matrix<float> actions = Matrix<float>::Zero(kShape.action_dim, kShape.num_agents);
  return chains.Insert(&replay, actor, Observation(s.episode, s.t), actions, s.reward, s.terminal, s.truncated,
                       Observation(s.episode, s.t + 1));
}

// Samples until the transition that starts at step (episode, t) is drawn; returns its column.
int Find(const JointBatch<float>& batch, int episode, int t) {
  for (int b = 0; b < batch.batch_size(); ++b) {
    if (batch.observations[0](0, b) == float(t + 100 * episode)) return b;
  }
  return -1;
}

TEST(NStepReturnsTest, SumsDiscountedRewardsAndStopsAtATerminalInsideTheWindow) {
  ReplayBuffer replay(/*capacity=*/100, kShape);
  EpisodeChains chains;
  // Episode 0: rewards 1, 2, 4, then a flip (-100) at t = 3; episode 1 starts after the reset.
  InsertStep(chains, replay, /*actor=*/0, {0, 0, 1.0f});
  InsertStep(chains, replay, 0, {0, 1, 2.0f});
  InsertStep(chains, replay, 0, {0, 2, 4.0f});
  InsertStep(chains, replay, 0, {0, 3, -100.0f, /*terminal=*/true});
  InsertStep(chains, replay, 0, {1, 0, 8.0f});
  InsertStep(chains, replay, 0, {1, 1, 16.0f});
  EXPECT_EQ(chains.linked(), 4);  // every step but each episode's first

  const double gamma = 0.5;
  Rng rng(3);
  JointBatch<float> batch;
  replay.Sample(/*batch_size=*/200, rng, &batch, NStepReturns{.n = 3, .gamma = gamma});
  ASSERT_EQ(batch.bootstrap_discounts.size(), 200);

  // t = 0: three steps, 1 + 0.5 * 2 + 0.25 * 4 = 3, bootstrap gamma^3 from s_3, not terminal.
  const int b0 = Find(batch, 0, 0);
  ASSERT_GE(b0, 0);
  EXPECT_FLOAT_EQ(batch.rewards[b0], 3.0f);
  EXPECT_FLOAT_EQ(batch.bootstrap_discounts[b0], 0.125f);
  EXPECT_EQ(batch.terminals[b0], 0.0f);
  EXPECT_EQ(batch.next_observations[0](0, b0), 3.0f);
  // t = 2: the flip at t = 3 ends the window after two steps: 4 + 0.5 * (-100) = -46, terminal.
  const int b2 = Find(batch, 0, 2);
  ASSERT_GE(b2, 0);
  EXPECT_FLOAT_EQ(batch.rewards[b2], -46.0f);
  EXPECT_EQ(batch.terminals[b2], 1.0f);
  EXPECT_FLOAT_EQ(batch.bootstrap_discounts[b2], 0.25f);
  // The flip itself: one step, terminal; nothing of episode 1 leaks into it.
  const int b3 = Find(batch, 0, 3);
  ASSERT_GE(b3, 0);
  EXPECT_FLOAT_EQ(batch.rewards[b3], -100.0f);
  EXPECT_EQ(batch.terminals[b3], 1.0f);
  // Episode 1's last stored step has no successor yet: a one-step return.
  const int b5 = Find(batch, 1, 1);
  ASSERT_GE(b5, 0);
  EXPECT_FLOAT_EQ(batch.rewards[b5], 16.0f);
  EXPECT_FLOAT_EQ(batch.bootstrap_discounts[b5], 0.5f);
}

TEST(NStepReturnsTest, ATimeLimitEndBootstrapsFromTheLastStateAndDoesNotLinkTheNextEpisode) {
  ReplayBuffer replay(/*capacity=*/100, kShape);
  EpisodeChains chains;
  InsertStep(chains, replay, 0, {0, 0, 1.0f});
  InsertStep(chains, replay, 0, {0, 1, 1.0f, /*terminal=*/false, /*truncated=*/true});
  // A new episode that happens to start where the old one ended must still not be linked.
  InsertStep(chains, replay, 0, {0, 2, 1.0f});
  EXPECT_EQ(chains.linked(), 1);
  Rng rng(4);
  JointBatch<float> batch;
  replay.Sample(100, rng, &batch, NStepReturns{.n = 5, .gamma = 0.9});
  const int b0 = Find(batch, 0, 0);
  ASSERT_GE(b0, 0);
  EXPECT_FLOAT_EQ(batch.rewards[b0], 1.9f);
  EXPECT_EQ(batch.terminals[b0], 0.0f);
  EXPECT_FLOAT_EQ(batch.bootstrap_discounts[b0], 0.81f);
  EXPECT_EQ(batch.next_observations[0](0, b0), 2.0f);
}

TEST(NStepReturnsTest, InterleavedActorsAndEnvironmentsKeepTheirOwnEpisodes) {
  ReplayBuffer replay(/*capacity=*/100, kShape);
  EpisodeChains chains;
  // Actor 0 runs episodes 0 and 1 (two environments), actor 1 episode 2, their steps interleaved.
  for (int t = 0; t < 3; ++t) {
    InsertStep(chains, replay, 0, {0, t, 1.0f});
    InsertStep(chains, replay, 1, {2, t, 10.0f});
    InsertStep(chains, replay, 0, {1, t, 100.0f});
  }
  EXPECT_EQ(chains.linked(), 6);
  Rng rng(5);
  JointBatch<float> batch;
  replay.Sample(200, rng, &batch, NStepReturns{.n = 3, .gamma = 1.0});
  for (int episode : {0, 1, 2}) {
    const int b = Find(batch, episode, 0);
    ASSERT_GE(b, 0) << episode;
    const float r = episode == 0 ? 1.0f : episode == 1 ? 100.0f : 10.0f;
    EXPECT_FLOAT_EQ(batch.rewards[b], 3 * r) << episode;
  }
}

TEST(NStepReturnsTest, AnOverwrittenSuccessorEndsTheChain) {
  ReplayBuffer replay(/*capacity=*/3, kShape);
  EpisodeChains chains;
  for (int t = 0; t < 5; ++t) InsertStep(chains, replay, 0, {0, t, 1.0f});
  // Stored: t = 2, 3, 4. The chain from t = 2 reaches t = 4; t = 4 has no successor.
  Rng rng(6);
  JointBatch<float> batch;
  replay.Sample(100, rng, &batch, NStepReturns{.n = 10, .gamma = 1.0});
  EXPECT_FLOAT_EQ(batch.rewards[Find(batch, 0, 2)], 3.0f);
  EXPECT_FLOAT_EQ(batch.rewards[Find(batch, 0, 4)], 1.0f);
}

TEST(NStepReturnsTest, OneStepLeavesTheBatchAsThePapersTransitions) {
  ReplayBuffer replay(/*capacity=*/10, kShape);
  EpisodeChains chains;
  for (int t = 0; t < 5; ++t) InsertStep(chains, replay, 0, {0, t, float(t)});
  Rng rng(7);
  JointBatch<float> batch;
  replay.Sample(50, rng, &batch);
  EXPECT_EQ(batch.bootstrap_discounts.size(), 0);
  for (int b = 0; b < 50; ++b) EXPECT_EQ(batch.rewards[b], batch.observations[0](0, b));
}

}  // namespace
}  // namespace rqf
