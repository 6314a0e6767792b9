#include "learner/replay_buffer.h"

#include <set>

#include <gtest/gtest.h>

namespace rqf {
namespace {

const ReplayShape kShape{/*num_agents=*/3, /*observation_dim=*/5, /*action_dim=*/2};

// A transition whose every entry encodes its step index t, so a sampled column reveals where it came from.
void InsertStep(ReplayBuffer& replay, int t, bool terminal = false) {
  Matrix<float> obs(5, 3), next(5, 3), act(2, 3);
  for (int j = 0; j < 3; ++j) {
    obs.col(j).setConstant(float(t) + 0.1f * j);
    next.col(j).setConstant(float(t + 1) + 0.1f * j);
    act.col(j).setConstant(float(t) / 1000.0f + j);
  }
  replay.Insert(obs, act, /*reward=*/float(t), terminal, next);
}

TEST(ReplayBufferTest, KeepsAllAgentsOfOneTimeStepAtOneIndex) {
  ReplayBuffer replay(/*capacity=*/100, kShape);
  for (int t = 0; t < 50; ++t) InsertStep(replay, t, /*terminal=*/t % 7 == 0);
  Rng rng(1);
  JointBatch<float> batch;
  replay.Sample(64, rng, &batch);
  ASSERT_EQ(batch.batch_size(), 64);
  for (int b = 0; b < 64; ++b) {
    const float t = batch.rewards[b];
    for (int j = 0; j < 3; ++j) {
      EXPECT_FLOAT_EQ(batch.observations[j](0, b), t + 0.1f * j);
      EXPECT_FLOAT_EQ(batch.next_observations[j](4, b), t + 1 + 0.1f * j);
      EXPECT_FLOAT_EQ(batch.actions[j](1, b), t / 1000.0f + j);
    }
    EXPECT_EQ(batch.terminals[b], int(t) % 7 == 0 ? 1.0f : 0.0f);
  }
}

TEST(ReplayBufferTest, OverwritesTheOldestOnceFull) {
  ReplayBuffer replay(/*capacity=*/10, kShape);
  for (int t = 0; t < 25; ++t) InsertStep(replay, t);
  EXPECT_EQ(replay.size(), 10);
  EXPECT_EQ(replay.inserted(), 25);
  Rng rng(2);
  JointBatch<float> batch;
  std::set<int> seen;
  for (int round = 0; round < 20; ++round) {
    replay.Sample(32, rng, &batch);
    for (int b = 0; b < 32; ++b) seen.insert(int(batch.rewards[b]));
  }
  EXPECT_EQ(*seen.begin(), 15);
  EXPECT_EQ(*seen.rbegin(), 24);
  EXPECT_EQ(seen.size(), 10u);  // sampling is uniform over what is stored: all of it appears
}

TEST(ReplayBufferTest, MemoryIsProportionalToCapacity) {
  ReplayBuffer small(1000, kShape), large(4000, kShape);
  EXPECT_EQ(large.memory_bytes(), 4 * small.memory_bytes());
  EXPECT_EQ(small.memory_bytes(), 1000 * (3 * (2 * 5 + 2) + 2) * 4);
}

}  // namespace
}  // namespace rqf
