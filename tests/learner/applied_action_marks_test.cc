// Which replayed transitions the replay marks for the applied-action bootstrap (AppliedActionRule): by the
// recorded zero action (ZERO_ACTION, a detected agent) and by the all-time index (LOCKED_JOINT), also once
// the ring has wrapped and for n-step returns, where the return's first step decides.
#include <gtest/gtest.h>

#include "learner/replay_buffer.h"

namespace rqf {
namespace {

const ReplayShape kShape{/*num_agents=*/3, /*observation_dim=*/2, /*action_dim=*/2};
constexpr int kBroken = 2;

// Step t: reward t (so a sampled column tells its step); agent kBroken's recorded action is zero when
// `zeroed`.
int64_t InsertStep(ReplayBuffer& replay, int t, bool zeroed, int64_t predecessor = -1) {
  Matrix<float> obs = Matrix<float>::Constant(2, 3, float(t)),
                next = Matrix<float>::Constant(2, 3, float(t + 1));
  Matrix<float> act = Matrix<float>::Constant(2, 3, 0.5f);
  if (zeroed) act.col(kBroken).setZero();
  return replay.Insert(obs, act, float(t), /*terminal=*/false, next, predecessor);
}

std::vector<AppliedActionRule> RuleFor(int agent, AppliedActionRule rule) {
  std::vector<AppliedActionRule> rules(3);
  rules[size_t(agent)] = rule;
  return rules;
}

TEST(AppliedActionMarksTest, ZeroActionMarksExactlyTheTransitionsWhoseRecordedActionIsZero) {
  ReplayBuffer replay(/*capacity=*/100, kShape);
  for (int t = 0; t < 60; ++t) InsertStep(replay, t, /*zeroed=*/t >= 30);
  const auto rules = RuleFor(kBroken, {.on = true, .zero_recorded_action = true, .from_index = 0});
  Rng rng(1);
  JointBatch<float> batch;
  replay.Sample(256, rng, &batch, {}, rules);
  ASSERT_EQ(batch.applied_action_bootstrap.size(), 3u);
  EXPECT_EQ(batch.applied_action_bootstrap[0].size(), 0);  // healthy agents: no marks, the max
  ASSERT_EQ(batch.applied_action_bootstrap[kBroken].size(), 256);
  for (int b = 0; b < 256; ++b) {
    EXPECT_EQ(batch.applied_action_bootstrap[kBroken][b], batch.rewards[b] >= 30 ? 1.0f : 0.0f)
        << "step " << batch.rewards[b];
  }
}

TEST(AppliedActionMarksTest, LockedJointMarksTheTransitionsInsertedSinceTheLockAlsoAfterTheRingWraps) {
  ReplayBuffer replay(/*capacity=*/16, kShape);
  for (int t = 0; t < 40; ++t) InsertStep(replay, t, /*zeroed=*/false);  // slots hold steps 24..39
  const auto rules = RuleFor(kBroken, {.on = true, .zero_recorded_action = false, .from_index = 33});
  Rng rng(2);
  JointBatch<float> batch;
  replay.Sample(200, rng, &batch, {}, rules);
  int marked = 0;
  for (int b = 0; b < 200; ++b) {
    const bool after = batch.rewards[b] >= 33;
    EXPECT_EQ(batch.applied_action_bootstrap[kBroken][b], after ? 1.0f : 0.0f) << "step " << batch.rewards[b];
    marked += after;
  }
  EXPECT_GT(marked, 0);
  EXPECT_LT(marked, 200);
}

TEST(AppliedActionMarksTest, AnNStepReturnIsMarkedByItsFirstStep) {
  ReplayBuffer replay(/*capacity=*/100, kShape);
  int64_t previous = -1;
  for (int t = 0; t < 10; ++t) previous = InsertStep(replay, t, /*zeroed=*/t >= 5, previous);
  const auto rules = RuleFor(kBroken, {.on = true, .zero_recorded_action = true, .from_index = 0});
  Rng rng(3);
  JointBatch<float> batch;
  replay.Sample(64, rng, &batch, NStepReturns{.n = 3, .gamma = 0.5}, rules);
  for (int b = 0; b < 64; ++b) {
    const float first_step = batch.observations[0](0, b);
    EXPECT_EQ(batch.applied_action_bootstrap[kBroken][b], first_step >= 5 ? 1.0f : 0.0f)
        << "step " << first_step;
  }
}

TEST(AppliedActionMarksTest, NoRuleOnLeavesTheBatchWithoutMarks) {
  ReplayBuffer replay(/*capacity=*/10, kShape);
  for (int t = 0; t < 5; ++t) InsertStep(replay, t, /*zeroed=*/true);
  Rng rng(4);
  JointBatch<float> batch;
  batch.applied_action_bootstrap.assign(3, Vector<float>::Ones(8));  // left from an earlier sample
  replay.Sample(8, rng, &batch, {}, std::vector<AppliedActionRule>(3));
  EXPECT_TRUE(batch.applied_action_bootstrap.empty());
  replay.Sample(8, rng, &batch);
  EXPECT_TRUE(batch.applied_action_bootstrap.empty());
}

}  // namespace
}  // namespace rqf
