// LearnerMetrics: the run's CSVs as a reader finds them -- one header each, columns per agent, a row per
// event -- and as a resumed learner leaves them: every file cut back to the checkpoint's keys, nothing
// written twice.
#include "learner/learner_metrics.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/learner/temp_files.h"

namespace rqf {
namespace {

std::filesystem::path TempDir(const std::string& name) { return testing::TempDir("metrics", name); }
std::string Read(const std::filesystem::path& path) { return testing::ReadFile(path); }
std::vector<std::string> Lines(const std::filesystem::path& path) { return testing::ReadLines(path); }

EvalRoundResult Round(uint64_t id, int64_t global_episode) {
  EvalRoundResult result;
  result.request.round_id = id;
  result.request.global_episode = global_episode;
  result.request.pinned_version = id;
  result.episodes = 2;
  result.mean_return = 10.0 * double(id);
  return result;
}

TEST(LearnerMetricsTest, LearnerCsvHasTheColumnsOfEachAgentAndEachRejectReason) {
  const auto dir = TempDir("columns");
  {
    auto metrics = LearnerMetrics::Open(dir, /*num_agents=*/2, /*reject_reasons=*/{"shape", "non_finite"});
    ASSERT_TRUE(metrics.ok()) << metrics.status().ToString();
    LearnerRow row;
    row.updates = 100;
    row.team_weights = {1.0, 0.1};
    row.agent_mean_q = {3.0, 4.0};  // the other per-agent values absent: empty fields
    row.rejected_by_reason = {{"shape", 2}, {"non_finite", 1}};
    ASSERT_TRUE(metrics->AppendLearner(row).ok());
  }
  const std::vector<std::string> lines = Lines(dir / "learner.csv");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(
      lines[0],
      "updates,env_steps,replay_size,loss,mean_q,mean_abs_td,grad_norm,c_0,c_1,q_0,q_1,target_max_0,"
      "target_max_1,greedy_a2_0,greedy_a2_1,greedy_sat_0,greedy_sat_1,applied_0,applied_1,updates_per_s,"
      "policy_lag,weights_version,rejected_total,rejected_shape,rejected_non_finite");
  EXPECT_EQ(lines[1], "100,0,0,0,0,0,0,1,0.1,3,4,,,,,,,,,0,0,0,3,2,1");
  std::filesystem::remove_all(dir);
}

TEST(LearnerMetricsTest, ARoundsTrajectoriesGoToAFileOfTheirOwn) {
  const auto dir = TempDir("trajectories");
  {
    auto metrics = LearnerMetrics::Open(dir, 4, {});
    ASSERT_TRUE(metrics.ok());
    EvalRoundResult result = Round(3, 30);
    result.trajectories = {{0.0f, 0.0f, 0.5f, -0.25f}, {1.0f, 2.0f}};
    ASSERT_TRUE(metrics->AppendEval(result).ok());
  }
  EXPECT_EQ(Read(dir / "trajectories" / "round_3.csv"),
            "episode,step,x,y\n0,0,0,0\n0,1,0.5,-0.25\n1,0,1,2\n");
  EXPECT_EQ(Lines(dir / "eval.csv")[1].substr(0, 8), "3,30,3,2");
  std::filesystem::remove_all(dir);
}

TEST(LearnerMetricsTest, EvalMissedAndEventsExistFromTheirFirstRowOnly) {
  const auto dir = TempDir("lazy");
  auto metrics = LearnerMetrics::Open(dir, 4, {});
  ASSERT_TRUE(metrics.ok());
  EXPECT_FALSE(std::filesystem::exists(dir / "eval_missed.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "events.csv"));
  ASSERT_TRUE(metrics
                  ->AppendMissedEval({/*global_episode=*/20, /*pinned_version=*/4,
                                      "replaced by the round of "
                                      "episode 30"})
                  .ok());
  EventRow event;
  event.global_episode = 21;
  event.command_id = "c1";
  event.kind = "status";
  event.result = "applied";
  event.message = "phase 0, with a comma";
  ASSERT_TRUE(metrics->AppendEvent(event).ok());
  EXPECT_EQ(Read(dir / "eval_missed.csv"),
            "global_episode,version,reason\n20,4,replaced by the round of episode 30\n");
  EXPECT_EQ(Lines(dir / "events.csv")[1], "21,0,0,c1,,status,,applied,\"phase 0, with a comma\"");
  std::filesystem::remove_all(dir);
}

// A learner resumed from a checkpoint at 10 episodes, eval round 2 (round 2, due at 8, unfinished there) and
// 200 updates drops what was written after it in every file, and the unfinished round's rows, and appends
// after what it keeps.
TEST(LearnerMetricsTest, AResumeCutsEveryFileBackToTheCheckpointsKeys) {
  const auto dir = TempDir("resume");
  {
    auto metrics = LearnerMetrics::Open(dir, 1, {});
    ASSERT_TRUE(metrics.ok());
    for (int e = 1; e <= 12; ++e) {
      TrainEpisodeRow row;
      row.global_episode = e;
      ASSERT_TRUE(metrics->AppendTrain(row).ok());
    }
    for (uint64_t r = 1; r <= 3; ++r) ASSERT_TRUE(metrics->AppendEval(Round(r, 4 * int64_t(r))).ok());
    for (int u = 100; u <= 300; u += 100) {
      LearnerRow row;
      row.updates = u;
      row.team_weights = {1.0};
      ASSERT_TRUE(metrics->AppendLearner(row).ok());
    }
    ASSERT_TRUE(metrics->AppendMissedEval({4, 1, "before the checkpoint"}).ok());
    // Round 2, due at 8 and unfinished at the checkpoint, replaced after it: the resumed learner lists it
    // itself.
    ASSERT_TRUE(metrics->AppendMissedEval({8, 2, "replaced after the checkpoint"}).ok());
    ASSERT_TRUE(metrics->AppendMissedEval({11, 3, "after it"}).ok());
    EventRow event;
    event.global_episode = 11;
    event.command_id = "after";
    ASSERT_TRUE(metrics->AppendEvent(event).ok());
    ASSERT_TRUE(metrics->Flush().ok());
  }
  auto resumed = LearnerMetrics::Open(dir, 1, {});
  ASSERT_TRUE(resumed.ok());
  ASSERT_TRUE(resumed
                  ->DropRowsAfter(/*global_episodes=*/10, /*last_eval_round=*/2, /*updates=*/200,
                                  /*unfinished_eval_rounds=*/{2}, /*unfinished_due_episodes=*/{8})
                  .ok());
  TrainEpisodeRow next;
  next.global_episode = 11;
  ASSERT_TRUE(resumed->AppendTrain(next).ok());
  ASSERT_TRUE(resumed->Flush().ok());

  const std::vector<std::string> train = Lines(dir / "train.csv");
  ASSERT_EQ(train.size(), 12u);  // the header, episodes 1..10 and the new 11
  EXPECT_EQ(train[10].substr(0, 3), "10,");
  EXPECT_EQ(train[11].substr(0, 3), "11,");
  const std::vector<std::string> eval = Lines(dir / "eval.csv");
  ASSERT_EQ(eval.size(), 2u) << "round 1 only: round 2 was unfinished at the checkpoint, round 3 came after";
  EXPECT_EQ(eval[1].substr(0, 2), "1,");
  const std::vector<std::string> learner = Lines(dir / "learner.csv");
  ASSERT_EQ(learner.size(), 3u);
  EXPECT_EQ(learner[2].substr(0, 4), "200,");
  EXPECT_EQ(Read(dir / "eval_missed.csv"), "global_episode,version,reason\n4,1,before the checkpoint\n");
  EXPECT_EQ(Lines(dir / "events.csv").size(), 1u) << "the command after the checkpoint is forgotten";
  std::filesystem::remove_all(dir);
}

// A run begun before eval.csv had its weights_episode column resumes: its rows go on without it.
TEST(LearnerMetricsTest, AnEvalCsvBegunWithoutWeightsEpisodeGoesOnWithoutIt) {
  const auto dir = TempDir("old_eval");
  const std::string old_header =
      "round,global_episode,version,episodes,mean_return,ci95,stddev,stable_fraction,mean_length,final_test,"
      "phase\n";
  {
    std::ofstream out(dir / "eval.csv");
    out << old_header << "1,4,1,3,20,24.8,10,0.5,100,0,0\n";
  }
  {
    auto metrics = LearnerMetrics::Open(dir, /*num_agents=*/4, /*reject_reasons=*/{});
    ASSERT_TRUE(metrics.ok()) << metrics.status().ToString();
    EvalRoundResult result;
    result.request.round_id = 2;
    result.request.global_episode = 8;
    result.request.pinned_version = 5;
    result.request.weights_episode = 7;
    result.episodes = 1;
    ASSERT_TRUE(metrics->AppendEval(result).ok());
  }
  const std::string text = Read(dir / "eval.csv");
  EXPECT_EQ(text.substr(0, old_header.size()), old_header);
  EXPECT_NE(text.find("\n2,8,5,1,"), std::string::npos) << text;
  EXPECT_EQ(text.find(",7\n"), std::string::npos) << text;
  // A new run has the column, last.
  const auto fresh = TempDir("new_eval");
  {
    auto metrics = LearnerMetrics::Open(fresh, 4, {});
    ASSERT_TRUE(metrics.ok());
    EvalRoundResult result;
    result.request.round_id = 1;
    result.request.weights_episode = 7;
    result.episodes = 1;
    ASSERT_TRUE(metrics->AppendEval(result).ok());
  }
  const std::string fresh_text = Read(fresh / "eval.csv");
  EXPECT_EQ(
      fresh_text.substr(0, fresh_text.find('\n')),
      "round,global_episode,version,episodes,mean_return,ci95,stddev,stable_fraction,mean_length,final_test,"
      "phase,weights_episode");
  EXPECT_EQ(fresh_text.substr(fresh_text.size() - 3), ",7\n");
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(fresh);
}

}  // namespace
}  // namespace rqf
