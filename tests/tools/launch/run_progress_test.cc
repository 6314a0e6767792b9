#include "tools/launch/run_progress.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace rqf {
namespace {

TEST(EtaEstimatorTest, HasNoEstimateBeforeEpisodesAreCounted) {
  EtaEstimator eta;
  EXPECT_FALSE(eta.SecondsLeft(100).has_value());
  eta.Observe(0, 5.0);  // warm-up: no episode yet
  EXPECT_FALSE(eta.SecondsLeft(100).has_value());
  eta.Observe(10, 6.0);  // the first episodes: no rate yet
  EXPECT_FALSE(eta.SecondsLeft(100).has_value());
}

TEST(EtaEstimatorTest, ExtrapolatesTheEpisodeRateSinceTheFirstEpisode) {
  EtaEstimator eta;
  eta.Observe(0, 0.0);
  eta.Observe(10, 20.0);  // 20 s of start-up and warm-up are not part of the rate
  eta.Observe(30, 30.0);  // 20 episodes in 10 s
  ASSERT_TRUE(eta.SecondsLeft(130).has_value());
  EXPECT_DOUBLE_EQ(*eta.SecondsLeft(130), 50.0);  // 100 episodes left at 2 per second
  EXPECT_DOUBLE_EQ(*eta.SecondsLeft(20), 0.0);    // past the end
}

TEST(FormatDurationTest, WritesHoursMinutesSeconds) {
  EXPECT_EQ(FormatDuration(3723.4), "1:02:03");
  EXPECT_EQ(FormatDuration(59.6), "0:01:00");
  EXPECT_EQ(FormatDuration(std::nullopt), "-");
}

TEST(FormatProgressTest, ShowsEpisodesRatesLastEvalActorsAndEta) {
  ProgressSnapshot s;
  s.global_episodes = 40;
  s.total_episodes = 80;
  s.phase = 1;
  s.env_steps_per_s = 12345.6;
  s.updates_per_s = 194.4;
  s.last_eval_mean = -239.21;
  s.last_eval_ci95 = 59.83;
  s.last_eval_round = 2;
  s.live_actors = 3;
  s.actor_restarts = 1;
  EXPECT_EQ(FormatProgress(s, 3.2),
            "episodes 40/80 (50%) | 12,346 env steps/s | 194 updates/s | eval -239.2 ± 59.8 (round 2) | "
            "3 actors (1 restarts) | ETA 0:00:03");
  s.phase = 0;
  s.last_eval_mean.reset();
  s.actor_restarts = 0;
  EXPECT_EQ(FormatProgress(s, std::nullopt),
            "episodes 40/80 (50%) warm-up | 12,346 env steps/s | 194 updates/s | eval - | 3 actors | ETA -");
}

TEST(FormatProgressTest, AtTheEndEpisodesBegunBeforeTheEndAreCountedApartAndTheActorsAreNotCounted) {
  ProgressSnapshot s;
  s.global_episodes = 83;
  s.total_episodes = 80;
  s.phase = 1;
  s.env_steps_per_s = 418;  // the learner's last second: the final test, hardly any env steps
  s.updates_per_s = 200;
  s.global_env_steps = 12280;
  s.live_actors = 0;
  s.run_complete = true;
  s.seconds = 4.4;
  // At the end the rate is the mean over the run (12,280 env steps in 4.4 s), and says so.
  EXPECT_EQ(FormatProgress(s, std::nullopt),
            "episodes 80/80 (100%) +3 begun before the end | 2,791 env steps/s over the run | eval - | done | "
            "in 0:00:04");
}

TEST(FormatProgressTest, AfterAResumeTheRateAtTheEndCountsOnlyThisLaunchsEnvSteps) {
  ProgressSnapshot s;
  s.global_episodes = 80;
  s.total_episodes = 80;
  s.phase = 1;
  s.global_env_steps = 8000;
  s.launch_env_steps_base = 6000;  // the checkpoint it resumed from
  s.run_complete = true;
  s.seconds = 0.8;
  // 2,000 env steps in 0.8 s, not the whole run's 8,000 over the resumed segment's time.
  EXPECT_EQ(FormatProgress(s, std::nullopt),
            "episodes 80/80 (100%) | 2,500 env steps/s over this launch | eval - | done | in 0:00:01");
}

TEST(FormatProgressTest, OneActorIsSingular) {
  ProgressSnapshot s;
  s.total_episodes = 80;
  s.phase = 1;
  s.live_actors = 1;
  EXPECT_EQ(FormatProgress(s, std::nullopt),
            "episodes 0/80 (0%) | 0 env steps/s | 0 updates/s | eval - | 1 actor | ETA -");
}

class ReadLastEvalRowTest : public ::testing::Test {
 protected:
  std::filesystem::path path_ = std::filesystem::temp_directory_path() /
                                ("rqf_eval_row_test_" + std::to_string(getpid()) + ".csv");
  void TearDown() override { std::filesystem::remove(path_); }
  void Write(const std::string& text) { std::ofstream(path_) << text; }
};

TEST_F(ReadLastEvalRowTest, ReadsTheNewestCompleteRowByColumnName) {
  Write("round,global_episode,mean_return,ci95\n1,20,-195.5,55.0\n2,40,-88.25,20.5\n");
  const auto row = ReadLastEvalRow(path_);
  ASSERT_TRUE(row.has_value());
  EXPECT_EQ(row->round, 2);
  EXPECT_DOUBLE_EQ(row->mean_return, -88.25);
  EXPECT_DOUBLE_EQ(row->ci95, 20.5);
}

TEST_F(ReadLastEvalRowTest, IgnoresARowStillBeingWritten) {
  Write("round,global_episode,mean_return,ci95\n1,20,-195.5,55.0\n2,40,-8");
  const auto row = ReadLastEvalRow(path_);
  ASSERT_TRUE(row.has_value());
  EXPECT_EQ(row->round, 1);
}

TEST_F(ReadLastEvalRowTest, HasNothingForAMissingOrHeaderOnlyFile) {
  EXPECT_FALSE(ReadLastEvalRow(path_).has_value());
  Write("round,global_episode,mean_return,ci95\n");
  EXPECT_FALSE(ReadLastEvalRow(path_).has_value());
}

}  // namespace
}  // namespace rqf
