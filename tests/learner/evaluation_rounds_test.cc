#include "learner/evaluation_rounds.h"

#include <cmath>

#include <gtest/gtest.h>

#include "learner/round_statistics.h"

namespace rqf {
namespace {

EvalEpisode Episode(const EvalRoundRequest& request, double ret, bool flipped,
                    const std::vector<float>* xy = nullptr) {
  EvalEpisode episode;
  episode.round_id = request.round_id;
  episode.policy_version = request.pinned_version;
  episode.episode_return = ret;
  episode.length = 100;
  episode.flipped = flipped;
  episode.trajectory_xy = xy;
  return episode;
}

TEST(RoundStatisticsTest, StudentTCriticalValuesMatchTheTables) {
  EXPECT_NEAR(StudentT95(1), 12.7062, 1e-4);
  EXPECT_NEAR(StudentT95(2), 4.3027, 1e-4);
  EXPECT_NEAR(StudentT95(4), 2.7764, 1e-4);
  EXPECT_NEAR(StudentT95(10), 2.2281, 1e-4);
  EXPECT_NEAR(StudentT95(30), 2.0423, 1e-4);
  EXPECT_NEAR(StudentT95(99), 1.9842, 1e-4);
  EXPECT_NEAR(StudentT95(999), 1.9623, 1e-4);
  EXPECT_NEAR(StudentT95(100000), 1.95996, 1e-5);
}

TEST(RoundStatisticsTest, SummarisesMeanAndConfidenceInterval) {
  const ReturnSummary summary = SummarizeReturns({1.0, 2.0, 3.0, 4.0, 5.0});
  EXPECT_DOUBLE_EQ(summary.mean, 3.0);
  EXPECT_NEAR(summary.stddev, std::sqrt(2.5), 1e-12);
  EXPECT_NEAR(summary.ci95, StudentT95(4) * std::sqrt(2.5) / std::sqrt(5.0), 1e-12);
  EXPECT_TRUE(std::isnan(SummarizeReturns({7.0}).ci95));
}

TEST(EvaluationRoundsTest, RequestsARoundEveryEEpisodesWithThePinnedVersion) {
  EvaluationRounds rounds(/*every_episodes=*/100, /*episodes_per_round=*/3, /*trajectories_to_keep=*/1,
                          /*final_test_episodes=*/0);
  rounds.OnTrainingEpisodes(99);
  rounds.Activate(5);
  EXPECT_FALSE(rounds.active());
  rounds.OnTrainingEpisodes(100);
  rounds.Activate(7);
  ASSERT_TRUE(rounds.active());
  EXPECT_EQ(rounds.active()->round_id, 1u);
  EXPECT_EQ(rounds.active()->pinned_version, 7u);
  EXPECT_EQ(rounds.active()->episodes, 3);
  EXPECT_EQ(rounds.active()->global_episode, 100);
  // Newer weights do not change the pinned version of the active round.
  rounds.Activate(9);
  EXPECT_EQ(rounds.active()->pinned_version, 7u);
}

TEST(EvaluationRoundsTest, AggregatesTheRoundsEpisodes) {
  EvaluationRounds rounds(10, 4, 2, 0);
  rounds.OnTrainingEpisodes(10);
  rounds.Activate(3);
  const EvalRoundRequest request = *rounds.active();
  const std::vector<float> path_a{0, 0, 1, 1}, path_b{0, 0, 2, 2}, path_c{5, 5};
  EXPECT_FALSE(rounds.AddEpisode(Episode(request, 10.0, false, &path_a)));
  EXPECT_FALSE(rounds.AddEpisode(Episode(request, 20.0, true, &path_b)));
  EXPECT_FALSE(rounds.AddEpisode(Episode(request, 30.0, false, &path_c)));
  auto result = rounds.AddEpisode(Episode(request, 40.0, false));
  ASSERT_TRUE(result);
  EXPECT_EQ(result->episodes, 4);
  EXPECT_DOUBLE_EQ(result->mean_return, 25.0);
  const ReturnSummary expected = SummarizeReturns({10, 20, 30, 40});
  EXPECT_DOUBLE_EQ(result->ci95, expected.ci95);
  EXPECT_DOUBLE_EQ(result->stable_fraction, 0.75);
  ASSERT_EQ(result->trajectories.size(), 2u);  // only trajectories_to_keep
  EXPECT_EQ(result->trajectories[1], path_b);
  EXPECT_EQ(rounds.rounds_done(), 1);
  EXPECT_TRUE(rounds.idle());
}

TEST(EvaluationRoundsTest, DropsEpisodesOfAnotherRoundOrVersionAsStale) {
  EvaluationRounds rounds(10, 2, 0, 0);
  rounds.OnTrainingEpisodes(10);
  rounds.Activate(3);
  EvalRoundRequest request = *rounds.active();
  EvalRoundRequest wrong_version = request;
  wrong_version.pinned_version = 2;
  EvalRoundRequest wrong_round = request;
  wrong_round.round_id = 99;
  bool counted = true;
  EXPECT_FALSE(rounds.AddEpisode(Episode(wrong_version, 1.0, false), &counted));
  EXPECT_FALSE(counted);
  EXPECT_FALSE(rounds.AddEpisode(Episode(wrong_round, 1.0, false)));
  EXPECT_EQ(rounds.stale_episodes(), 2);
  EXPECT_FALSE(rounds.AddEpisode(Episode(request, 1.0, false), &counted));
  EXPECT_TRUE(counted);
  EXPECT_TRUE(rounds.AddEpisode(Episode(request, 3.0, false)));
}

TEST(EvaluationRoundsTest, AWaitingPeriodicRoundIsReplacedByTheNextOneDueAndListedAsMissed) {
  EvaluationRounds rounds(10, 2, 0, 0);
  rounds.OnTrainingEpisodes(10, /*version=*/1, /*weights_episode=*/9);
  ASSERT_TRUE(rounds.Activate(1));
  EXPECT_TRUE(rounds.TakeMissed().empty());
  // 20, 30, 40 fall due while the round of 10 runs: one waits, pinned to the version at hand when it fell due.
  rounds.OnTrainingEpisodes(25, /*version=*/3, /*weights_episode=*/21);
  rounds.OnTrainingEpisodes(45, /*version=*/4, /*weights_episode=*/44);
  EXPECT_EQ(rounds.coalesced_rounds(), 2);
  const std::vector<MissedEvalRound> missed = rounds.TakeMissed();
  ASSERT_EQ(missed.size(), 2u);
  EXPECT_EQ(missed[0].global_episode, 20);
  EXPECT_EQ(missed[0].pinned_version, 3u);
  EXPECT_EQ(missed[1].global_episode, 30);
  EXPECT_NE(missed[1].reason.find("episode 40"), std::string::npos) << missed[1].reason;
  EXPECT_TRUE(rounds.TakeMissed().empty()) << "each missed round is handed out once";
  EXPECT_EQ(rounds.PinnedVersions(), (std::vector<uint64_t>{1, 4}));

  const EvalRoundRequest first = *rounds.active();
  rounds.AddEpisode(Episode(first, 1, false));
  ASSERT_TRUE(rounds.AddEpisode(Episode(first, 1, false)));
  ASSERT_TRUE(rounds.Activate(/*version=*/9, /*current_phase=*/0, /*weights_episode=*/80));
  EXPECT_EQ(rounds.active()->round_id, 2u);
  EXPECT_EQ(rounds.active()->global_episode, 40);
  EXPECT_EQ(rounds.active()->pinned_version, 4u) << "the policy of episode 40, not the newest";
  EXPECT_EQ(rounds.active()->weights_episode, 44);
}

TEST(EvaluationRoundsTest, AFinalTestGoesAfterThePeriodicRoundQueuedBeforeItAndIsCountedApart) {
  EvaluationRounds rounds(10, 2, 0, /*final_test_episodes=*/3);
  rounds.OnTrainingEpisodes(10, /*version=*/1);
  EXPECT_TRUE(rounds.QueueFinalTest(10, /*phase=*/0));
  EXPECT_TRUE(rounds.final_test_pending());
  ASSERT_TRUE(rounds.Activate(2));
  EXPECT_FALSE(rounds.active()->final_test) << "the round due at 10 measures phase 0, so it runs first";
  EXPECT_EQ(rounds.active()->pinned_version, 1u);
  const EvalRoundRequest periodic = *rounds.active();
  rounds.AddEpisode(Episode(periodic, 1, false));
  ASSERT_TRUE(rounds.AddEpisode(Episode(periodic, 1, false)));
  EXPECT_TRUE(rounds.final_test_pending());
  ASSERT_TRUE(rounds.Activate(2));
  EXPECT_TRUE(rounds.active()->final_test);
  EXPECT_EQ(rounds.active()->episodes, 3);
  EXPECT_EQ(rounds.active()->pinned_version, 2u);
  const EvalRoundRequest test = *rounds.active();
  for (int i = 0; i < 2; ++i) rounds.AddEpisode(Episode(test, 5, false));
  ASSERT_TRUE(rounds.AddEpisode(Episode(test, 5, false)));
  EXPECT_EQ(rounds.final_tests_done(), 1);
  EXPECT_EQ(rounds.rounds_done(), 1);
  EXPECT_FALSE(rounds.final_test_pending());
  EXPECT_TRUE(rounds.idle());
  EXPECT_TRUE(rounds.TakeMissed().empty()) << "a final test never replaces a periodic round";
  EvaluationRounds none(10, 2, 0, 0);
  EXPECT_FALSE(none.QueueFinalTest(10, 0));
}

TEST(EvaluationRoundsTest, WaitsForTheFirstWeightsBeforeRequesting) {
  EvaluationRounds rounds(1, 1, 0, 0);
  rounds.OnTrainingEpisodes(1);
  rounds.Activate(0);
  EXPECT_FALSE(rounds.active());
  rounds.Activate(1);
  EXPECT_TRUE(rounds.active());
}

TEST(EvaluationRoundsTest, AReissuedRoundHasANewIdKeepsItsVersionAndEpisodeAndDropsItsEpisodes) {
  EvaluationRounds rounds(/*every_episodes=*/100, /*episodes_per_round=*/2, /*trajectories_to_keep=*/1,
                          /*final_test_episodes=*/0);
  EXPECT_FALSE(rounds.Reissue()) << "no round is active";
  rounds.OnTrainingEpisodes(100);
  rounds.Activate(7, /*current_phase=*/0, /*weights_episode=*/95);
  const EvalRoundRequest first = *rounds.active();
  EXPECT_EQ(first.weights_episode, 95);
  EXPECT_FALSE(rounds.AddEpisode(Episode(first, 1.0, false)));  // one of its two episodes

  const auto reissued = rounds.Reissue();
  ASSERT_TRUE(reissued);
  EXPECT_EQ(reissued->round_id, first.round_id + 1);
  // The same policy, filed where it fell due: a stall does not change what the round measures.
  EXPECT_EQ(reissued->pinned_version, 7u);
  EXPECT_EQ(reissued->global_episode, first.global_episode);
  EXPECT_EQ(reissued->weights_episode, 95);
  EXPECT_EQ(rounds.reissued_rounds(), 1);
  // An episode of the first issue is stale now; the round needs two episodes of the new one.
  bool counted = true;
  EXPECT_FALSE(rounds.AddEpisode(Episode(first, 5.0, false), &counted));
  EXPECT_FALSE(counted);
  EXPECT_FALSE(rounds.AddEpisode(Episode(*reissued, 2.0, false)));
  const auto result = rounds.AddEpisode(Episode(*reissued, 4.0, true));
  ASSERT_TRUE(result);
  EXPECT_EQ(result->episodes, 2);
  EXPECT_DOUBLE_EQ(result->mean_return, 3.0);
  EXPECT_DOUBLE_EQ(result->stable_fraction, 0.5);
  EXPECT_EQ(result->request.pinned_version, 7u);
  EXPECT_EQ(result->request.weights_episode, 95);
  EXPECT_TRUE(rounds.PinnedVersions().empty());
}

// Issue 30: round ids run ahead of the rounds done (a reissued round takes a new id), and a checkpoint keeps
// the id to go on from and the rounds not finished; a learner resumed from it goes on with new ids
// (eval.csv's keys) and lists the unfinished periodic rounds as missed, not the final test (the learner
// queues that again).
TEST(EvaluationRoundsTest, AResumeGoesOnWithTheCheckpointsRoundIdsAndListsItsUnfinishedRoundsAsMissed) {
  EvaluationRounds before(/*every_episodes=*/10, /*episodes_per_round=*/1, 0, /*final_test_episodes=*/1);
  before.OnTrainingEpisodes(10, /*version=*/1);
  ASSERT_TRUE(before.Activate(1));
  ASSERT_TRUE(before.Reissue());  // round 1 becomes round 2
  ASSERT_TRUE(before.AddEpisode(Episode(*before.active(), 1.0, false)));
  before.OnTrainingEpisodes(20, /*version=*/2);
  ASSERT_TRUE(before.Activate(2));  // round 3, due at 20, unfinished at the checkpoint
  ASSERT_TRUE(before.QueueFinalTest(20, /*phase=*/0));
  EXPECT_EQ(before.rounds_done(), 1);
  EXPECT_EQ(before.next_round_id(), 4u) << "ids 1 (reissued), 2 (done) and 3 (active) are taken";
  const std::vector<EvalRoundRequest> unfinished = before.UnfinishedRounds();
  ASSERT_EQ(unfinished.size(), 2u);
  EXPECT_EQ(unfinished[0].round_id, 3u);
  EXPECT_TRUE(unfinished[1].final_test);

  EvaluationRounds resumed(10, 1, 0, 1);
  resumed.Restore(/*rounds_done=*/1, /*final_tests_done=*/0, /*global_episodes=*/25, before.next_round_id(),
                  unfinished);
  const std::vector<MissedEvalRound> missed = resumed.TakeMissed();
  ASSERT_EQ(missed.size(), 1u) << "the periodic round only";
  EXPECT_EQ(missed[0].global_episode, 20);
  EXPECT_EQ(missed[0].pinned_version, 2u);
  EXPECT_NE(missed[0].reason.find("resumed from a checkpoint"), std::string::npos) << missed[0].reason;
  resumed.OnTrainingEpisodes(30, /*version=*/5);
  ASSERT_TRUE(resumed.Activate(5));
  EXPECT_EQ(resumed.active()->round_id, 4u) << "not 2, the id of a row eval.csv has";

  EvaluationRounds old_checkpoint(10, 1, 0, 1);
  old_checkpoint.Restore(1, 0, 25);  // a checkpoint without the id: rounds + final tests + 1
  EXPECT_EQ(old_checkpoint.next_round_id(), 2u);
}

TEST(EvaluationRoundsTest, APeriodicRoundMeasuresThePhaseItRunsInAndAFinalTestItsOwn) {
  EvaluationRounds rounds(/*every_episodes=*/10, /*episodes_per_round=*/1, /*trajectories_to_keep=*/0,
                          /*final_test_episodes=*/1);
  ASSERT_TRUE(rounds.QueueFinalTest(10, /*phase=*/0));
  rounds.OnTrainingEpisodes(10);
  rounds.Activate(3, /*current_phase=*/0);
  ASSERT_TRUE(rounds.active()->final_test);
  EXPECT_EQ(rounds.active()->phase, 0);
  ASSERT_TRUE(rounds.AddEpisode(Episode(*rounds.active(), 1.0, false)));
  // The schedule event applied after the final test: the periodic round of episode 10 runs in phase 1.
  rounds.Activate(4, /*current_phase=*/1);
  ASSERT_TRUE(rounds.active());
  EXPECT_FALSE(rounds.active()->final_test);
  EXPECT_EQ(rounds.active()->phase, 1);
}

}  // namespace
}  // namespace rqf
