// learner.malfunctioned_agent_target APPLIED in the learner: once the schedule breaks an agent in a mode
// whose action no longer reaches the ant, its transitions from after the malfunction bootstrap at the applied
// action (learner.csv's applied_j, the fraction of sampled transitions), for RQF, IQF and SUM alike; its
// transitions from before keep the max, the healthy agents always do, and MAX (the paper's rule) never
// changes the target.
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

#include "learner/learner_engine.h"
#include "tests/learner/learner_test_util.h"

namespace rqf {
namespace {

constexpr int kBroken = 3;
constexpr int kBreakAt = 4;  // episodes

std::string Schedule(const std::string& mode) {
  return "schedule { event { at_episode: 4 malfunction { agent: 3 mode: " + mode +
         " } graph { preset: PAPER_AFTER agent: 3 } } }";
}

// Batches of 25 env steps from two actors, an episode report after every 100 steps of an actor; from the
// kBreakAt-th episode on, agent kBroken's recorded actions are zeros when `zeroed` (what the actor records
// under ZERO_ACTION).
// Batches [from, num_batches) of that one stream (the same batches whatever `from`).
void FeedRun(LearnerEngine& engine, int num_batches, bool zeroed, int from = 0) {
  Rng rng(10);
  uint64_t sequence[2] = {0, 0};
  int episodes = 0;
  for (int b = 0; b < num_batches; ++b) {
    const uint32_t actor = b % 2;
    TransitionBatch batch = testing::MakeBatch(engine.config_hash(), actor, sequence[actor]++, 25, rng);
    if (b < from) {  // drawn to keep the stream the same, fed by an earlier call
      if (sequence[actor] % 4 == 0) ++episodes;
      continue;
    }
    if (zeroed && episodes >= kBreakAt) {
      for (uint32_t t = 0; t < batch.num_steps(); ++t) {
        for (int k = 0; k < 2; ++k) batch.actions()[size_t((t * 4 + kBroken) * 2 + k)] = 0.0f;
      }
    }
    ASSERT_EQ(engine.Ingest(batch), std::nullopt) << "batch " << b;
    if (sequence[actor] % 4 == 0) {
      ASSERT_TRUE(engine.OnEpisode(testing::MakeTrainReport(actor, 1.0f)));
      ++episodes;
    }
  }
}

std::map<std::string, std::vector<double>> LearnerCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> columns;
  for (std::string line; std::getline(in, line);) {
    std::stringstream row(line);
    size_t c = 0;
    for (std::string f; std::getline(row, f, ','); ++c) {
      if (names.size() <= c) {
        names.push_back(f);
      } else if (!f.empty()) {
        columns[names[c]].push_back(std::stod(f));
      }
    }
  }
  return columns;
}

struct TrainedRun {
  std::map<std::string, std::vector<double>> learner_csv;
};

TrainedRun TrainWith(const std::string& extra, bool zeroed, const std::string& name) {
  const auto run_dir =
      std::filesystem::temp_directory_path() / ("rqf_applied_" + name + std::to_string(::getpid()));
  std::filesystem::remove_all(run_dir);
  LearnerEngineOptions options;
  options.run_id = testing::kRunId;
  options.run_dir = run_dir;
  options.stats_every_updates = 10;
  auto engine = LearnerEngine::Create(testing::SmallConfig(extra), options);
  EXPECT_TRUE(engine.ok()) << engine.status().ToString();
  FeedRun(**engine, 60, zeroed);  // 15 episodes, 140 updates
  EXPECT_TRUE((*engine)->FlushMetrics().ok());
  engine->reset();
  TrainedRun run{LearnerCsv(run_dir / "learner.csv")};
  std::filesystem::remove_all(run_dir);
  return run;
}

TEST(LearnerAppliedTargetTest,
     AfterAZeroActionMalfunctionTheBrokenAgentsZeroedTransitionsTakeTheAppliedAction) {
  for (const char* algorithm : {"RQF", "IQF", "SUM"}) {
    SCOPED_TRACE(algorithm);
    const TrainedRun run = TrainWith(Schedule("ZERO_ACTION") + " learner { algorithm: " + algorithm +
                                         " malfunctioned_agent_target: APPLIED }",
                                     /*zeroed=*/true, algorithm);
    const std::vector<double>& applied = run.learner_csv.at("applied_3");
    ASSERT_GE(applied.size(), 5u);
    EXPECT_EQ(applied.front(), 0.0) << "before the malfunction every agent takes the max";
    // The replay fills with zeroed transitions after the break: a growing share of the samples.
    EXPECT_GT(applied.back(), 0.3);
    EXPECT_LT(applied.back(), 1.0);
    for (int healthy = 0; healthy < 3; ++healthy) {
      for (double f : run.learner_csv.at("applied_" + std::to_string(healthy))) EXPECT_EQ(f, 0.0);
    }
  }
}

TEST(LearnerAppliedTargetTest, ThePapersMaxIsTheDefaultAndNeverChangesTheTarget) {
  const TrainedRun run = TrainWith(Schedule("ZERO_ACTION"), /*zeroed=*/true, "max");
  for (double f : run.learner_csv.at("applied_3")) EXPECT_EQ(f, 0.0);
}

TEST(LearnerAppliedTargetTest, ModesWhoseActionStillActsKeepTheMax) {
  for (const char* mode : {"INVERTED", "NOISY"}) {
    SCOPED_TRACE(mode);
    const std::string noisy = std::string(mode) == "NOISY" ? " sigma: 0.3" : "";
    const std::string schedule =
        "schedule { event { at_episode: 4 malfunction { agent: 3 mode: " + std::string(mode) + noisy +
        " } } }";
    // Even with zeros recorded (not what these modes record), the learner does not hold the action as
    // ignored.
    const TrainedRun run =
        TrainWith(schedule + " learner { malfunctioned_agent_target: APPLIED }", /*zeroed=*/true, mode);
    for (double f : run.learner_csv.at("applied_3")) EXPECT_EQ(f, 0.0);
  }
}

TEST(LearnerAppliedTargetTest, ALockedJointsTransitionsSinceTheLockTakeTheAppliedActionWhateverWasRecorded) {
  // Under LOCKED_JOINT the actor records the policy's actions, so the learner goes by when it began to hold
  // it.
  const TrainedRun run =
      TrainWith(Schedule("LOCKED_JOINT") + " learner { malfunctioned_agent_target: APPLIED }",
                /*zeroed=*/false, "locked");
  const std::vector<double>& applied = run.learner_csv.at("applied_3");
  EXPECT_EQ(applied.front(), 0.0);
  EXPECT_GT(applied.back(), 0.3);
  EXPECT_LT(applied.back(), 1.0);
}

// APPLIED_ALL: once the agent is held broken, every sampled transition of it bootstraps at the applied action,
// those from before the malfunction too (with APPLIED they keep the max and are a shrinking share of the
// replay); before the malfunction, and for the healthy agents, nothing changes.
TEST(LearnerAppliedTargetTest, WithAppliedAllEveryTransitionOfTheBrokenAgentTakesTheAppliedActionAfterTheSwitch) {
  for (const char* mode : {"ZERO_ACTION", "LOCKED_JOINT"}) {
    SCOPED_TRACE(mode);
    const TrainedRun run = TrainWith(Schedule(mode) + " learner { malfunctioned_agent_target: APPLIED_ALL }",
                                     /*zeroed=*/std::string(mode) == "ZERO_ACTION", std::string("all_") + mode);
    const std::vector<double>& applied = run.learner_csv.at("applied_3");
    ASSERT_GE(applied.size(), 5u);
    EXPECT_EQ(applied.front(), 0.0) << "before the malfunction every agent takes the max";
    EXPECT_EQ(applied.back(), 1.0) << "after it, all of the broken agent's transitions";
    for (int healthy = 0; healthy < 3; ++healthy) {
      for (double f : run.learner_csv.at("applied_" + std::to_string(healthy))) EXPECT_EQ(f, 0.0);
    }
  }
}

// The learner's memory of a lock (when it began to hold it) and of zeroed agents survives a checkpoint: a run
// restored halfway (with its replay) ends bit-identical to one that ran straight through.
TEST(LearnerAppliedTargetTest, ACheckpointKeepsWhichTransitionsTakeTheAppliedActionForEveryMode) {
  for (const char* mode : {"LOCKED_JOINT", "ZERO_ACTION"}) {
    SCOPED_TRACE(mode);
    const config::RunConfig config =
        testing::SmallConfig(Schedule(mode) + " learner { malfunctioned_agent_target: APPLIED }");
    const bool zeroed = std::string(mode) == "ZERO_ACTION";
    auto make = [&](const std::filesystem::path& run_dir) {
      LearnerEngineOptions options;
      options.run_id = testing::kRunId;
      options.run_dir = run_dir;
      options.snapshot_replay = true;
      auto engine = LearnerEngine::Create(config, options);
      EXPECT_TRUE(engine.ok()) << engine.status().ToString();
      return std::move(engine).value();
    };
    auto straight = make({});
    FeedRun(*straight, 60, zeroed);

    const auto run_dir =
        std::filesystem::temp_directory_path() / ("rqf_applied_ckpt_" + std::string(mode) + std::to_string(::getpid()));
    std::filesystem::remove_all(run_dir);
    std::filesystem::path checkpoint;
    {
      auto first = make(run_dir);
      FeedRun(*first, 40, zeroed, /*from=*/0);  // 10 episodes: the lock began at episode 4
      auto written = first->WriteCheckpoint();
      ASSERT_TRUE(written.ok()) << written.status().ToString();
      checkpoint = *written;
    }
    auto resumed = make(run_dir);
    ASSERT_TRUE(resumed->Restore(checkpoint).ok());
    FeedRun(*resumed, 60, zeroed, /*from=*/40);
    for (size_t j = 0; j < straight->team().size(); ++j) {
      EXPECT_TRUE(straight->team()[j].prediction.network().parameters() ==
                  resumed->team()[j].prediction.network().parameters())
          << "agent " << j;
    }
    resumed.reset();
    std::filesystem::remove_all(run_dir);
  }
}

}  // namespace
}  // namespace rqf
