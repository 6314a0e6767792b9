#include "actor/episode_runner.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "common/learning/td_update.h"

namespace rqf {
namespace {

class EpisodeRunnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = AntModel::Load();
    env_ = std::make_unique<AntEnv>(model_, AntEnvConfig{});
    QFunctionalSpec spec;  // the paper's network, random weights
    policy_ = std::make_unique<ActingPolicy>(kNumAgents, spec, MaximizerSpec{});
    auto team = MakeTeam<float>(kNumAgents, spec, AdamOptions{}, Rng(3));
    for (int j = 0; j < kNumAgents; ++j) {
      const auto& p = team[j].prediction.network().parameters();
      ASSERT_TRUE(policy_->SetWeights(j, std::span<const float>(p.data(), p.size())));
    }
  }

  std::shared_ptr<const AntModel> model_;
  std::unique_ptr<AntEnv> env_;
  std::unique_ptr<ActingPolicy> policy_;
};

TEST_F(EpisodeRunnerTest, AnEpisodeIsAChainOfTransitionsWhoseRewardsSumToTheReturn) {
  EpisodeRunner runner(env_.get(), policy_.get(), /*seed=*/1, /*record_trajectory=*/true);
  std::vector<Transition> transitions;
  const EpisodeSummary summary = runner.RunEpisode({/*epsilon=*/0.3, /*gaussian_sigma=*/0.1}, false, &transitions);
  ASSERT_EQ(int(transitions.size()), summary.length);
  ASSERT_GT(summary.length, 0);
  EXPECT_LE(summary.length, 100);
  double total = 0;
  for (size_t t = 0; t < transitions.size(); ++t) {
    total += transitions[t].reward;
    if (t + 1 < transitions.size()) {
      EXPECT_EQ(transitions[t].next_observations, transitions[t + 1].observations) << "step " << t;
      EXPECT_FALSE(transitions[t].terminal || transitions[t].truncated) << "only the last step ends the episode";
    }
  }
  EXPECT_NEAR(total, summary.episode_return, 1e-3 * std::max(1.0, std::abs(total)));
  EXPECT_TRUE(transitions.back().terminal || transitions.back().truncated);
  EXPECT_EQ(transitions.back().terminal, summary.flipped);
  EXPECT_EQ(int(summary.trajectory_xy.size()), summary.length);
}

TEST_F(EpisodeRunnerTest, TheRewardTermsSumToTheReturnAlsoInEpisodesThatEndInAFlip) {
  // On the flip step the reward is the flip penalty alone: that step's forward and control terms are not summed.
  EpisodeRunner runner(env_.get(), policy_.get(), /*seed=*/2);
  int flips = 0;
  for (int e = 0; e < 30; ++e) {
    const EpisodeSummary summary = runner.RunEpisode({/*epsilon=*/1.0, /*gaussian_sigma=*/0.1}, false, nullptr);
    const RewardTerms& sums = summary.reward_sums;
    EXPECT_NEAR(sums.stable + sums.forward - sums.ctrl_cost + sums.flip, summary.episode_return,
                1e-6 * std::max(1.0, std::abs(summary.episode_return)))
        << "episode " << e << (summary.flipped ? " (flipped)" : "");
    flips += summary.flipped;
  }
  EXPECT_GT(flips, 0) << "the seed gives episodes that end in a flip, the case this test is about";
}

TEST_F(EpisodeRunnerTest, AZeroActionLegRecordsZeros) {
  env_->SetMalfunction(2, MalfunctionSpec::ZeroAction());
  EpisodeRunner runner(env_.get(), policy_.get(), /*seed=*/2);
  std::vector<Transition> transitions;
  runner.Step({/*epsilon=*/1.0, 0.1}, /*greedy=*/false, &transitions);  // resets, and keeps the malfunction
  env_->SetMalfunction(2, MalfunctionSpec::ZeroAction());
  for (int i = 0; i < 20; ++i) runner.Step({1.0, 0.1}, false, &transitions);
  int nonzero_elsewhere = 0;
  for (size_t t = 1; t < transitions.size(); ++t) {
    EXPECT_EQ(transitions[t].actions[2][0], 0.0f);
    EXPECT_EQ(transitions[t].actions[2][1], 0.0f);
    nonzero_elsewhere += transitions[t].actions[0][0] != 0.0f;
  }
  EXPECT_GT(nonzero_elsewhere, 10);
}

TEST_F(EpisodeRunnerTest, GreedyEpisodesWithTheSameSeedAreIdentical) {
  auto play = [&](uint64_t seed) {
    AntEnv env(model_, AntEnvConfig{});
    env.Reset(seed);
    EpisodeRunner runner(&env, policy_.get(), seed);
    std::vector<Transition> transitions;
    runner.RunEpisode({}, /*greedy=*/true, &transitions);
    return transitions;
  };
  const auto a = play(5), b = play(5);
  ASSERT_EQ(a.size(), b.size());
  for (size_t t = 0; t < a.size(); ++t) {
    EXPECT_EQ(a[t].actions, b[t].actions);
    EXPECT_EQ(a[t].reward, b[t].reward);
  }
}

}  // namespace
}  // namespace rqf
