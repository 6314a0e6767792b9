// The learner finds the malfunction itself (config `detection`): fed a run in which a leg's joints stop
// following their actions and the team return falls, with no graph in the schedule, it names the leg, applies
// graph_on_detection as a scheduled graph event would (the update's c_j and the control state's edges), and
// writes the detection -- with the schedule's true malfunction beside it -- to detections.csv. A healthy run
// switches nothing.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "learner/learner_engine.h"
#include "tests/learner/learner_test_util.h"

namespace rqf {
namespace {

constexpr int kSteps = 20;                // env steps per constructed episode
constexpr int64_t kBreakAt = 200;         // the schedule's malfunction of agent 2
constexpr int64_t kEpisodes = 420;

std::string DetectionConfig(bool malfunction, const std::string& extra = "") {
  std::string text = R"pb(
    total_training_episodes: 420
    evaluation { every_episodes: 100000 }
    detection {
      enabled: true
      warmup_episodes: 50
      baseline_episodes: 30
      fast_samples: 400
      slow_samples: 4000
      strong_episodes: 3
      identify_within_episodes: 100
    }
  )pb";
  text += extra;
  if (malfunction) {
    text += "schedule { event { at_episode: 200 malfunction { agent: 2 mode: LOCKED_JOINT } } }";
  }
  return text;
}

// One episode of actor 0: joints that respond to their actions (v' = 0.8 v + 0.5 a + noise), agent 2's held
// still from kBreakAt on when `broken`; the velocities sit where the Ant's observation has them.
// With `zeroed`, agent 2's recorded actions are zeros once broken, as the actor records them under ZERO_ACTION.
TransitionBatch Episode(uint64_t config_hash, uint64_t sequence, bool broken, std::mt19937_64& rng,
                        std::vector<std::array<float, 2>>& velocity, bool zeroed = false) {
  Rng fill(sequence + 1);
  TransitionBatch batch = testing::MakeBatch(config_hash, 0, sequence, kSteps, fill);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int t = 0; t < kSteps; ++t) {
    for (int j = 0; j < 4; ++j) {
      for (int k = 0; k < 2; ++k) {
        const double a = uniform(rng);
        const float v = velocity[j][k];
        const float next = broken && j == 2 ? 0.0f : float(0.8 * v + 0.5 * a + noise(rng));
        const size_t obs = size_t((t * 4 + j) * 42 + 2 + k);  // obs_index::kHipVelocity + k
        batch.obs()[obs] = v;
        batch.next_obs()[obs] = next;
        batch.actions()[size_t((t * 4 + j) * 2 + k)] = broken && j == 2 && zeroed ? 0.0f : float(a);
        velocity[j][k] = next;
      }
    }
  }
  return batch;
}

struct Fed {
  std::unique_ptr<LearnerEngine> engine;
  std::filesystem::path run_dir;
};

// `malfunction`: agent 2 breaks at kBreakAt in the data, and (`scheduled`) in the config's schedule too.
Fed FeedRun(bool malfunction, const std::string& name, bool scheduled = true, bool zeroed = false,
            const std::string& extra = "") {
  Fed fed;
  fed.run_dir = std::filesystem::temp_directory_path() / ("rqf-detection-" + name);
  std::filesystem::remove_all(fed.run_dir);
  const config::RunConfig config = testing::SmallConfig(DetectionConfig(malfunction && scheduled, extra));
  LearnerEngineOptions options;
  options.run_id = testing::kRunId;
  options.run_dir = fed.run_dir;
  auto engine = LearnerEngine::Create(config, options);
  EXPECT_TRUE(engine.ok()) << engine.status().ToString();
  fed.engine = std::move(engine).value();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 5.0);
  std::vector<std::array<float, 2>> velocity(4, {0.0f, 0.0f});
  for (int64_t e = 0; e < kEpisodes; ++e) {
    const bool broken = malfunction && e >= kBreakAt;
    EXPECT_FALSE(
        fed.engine->Ingest(Episode(fed.engine->config_hash(), uint64_t(e), broken, rng, velocity, zeroed)));
    const double team_return = -100 + noise(rng) - (broken ? 60 : 0);
    EXPECT_TRUE(fed.engine->OnEpisode(testing::MakeTrainReport(0, float(team_return))));
  }
  EXPECT_TRUE(fed.engine->FlushMetrics().ok());
  return fed;
}

std::vector<std::string> Lines(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(LearnerDetectionTest, ABrokenLegIsNamedItsGraphAppliedAndTheDetectionWritten) {
  Fed fed = FeedRun(/*malfunction=*/true, "broken");
  // PAPER_AFTER(2): every edge into agent 2 at 0.1, so c_2 = 0.4 and the others 4.
  const Control control = fed.engine->ControlState();
  int into_two = 0;
  for (const GraphEdge& edge : control.graph_edges()) {
    if (edge.j() == 2) {
      EXPECT_FLOAT_EQ(edge.w(), 0.1f) << edge.i() << " -> 2";
      ++into_two;
    } else {
      EXPECT_FLOAT_EQ(edge.w(), 1.0f);
    }
  }
  EXPECT_EQ(into_two, 4);

  const std::vector<std::string> lines = Lines(fed.run_dir / "detections.csv");
  ASSERT_EQ(lines.size(), 2u) << "a header and one detection";
  EXPECT_EQ(lines[0],
            "global_episode,alarm_episode,agent,statistic,evidence,runner_up,by_evidence,"
            "true_agent,true_mode,graph_applied");
  std::stringstream row(lines[1]);
  std::vector<std::string> fields;
  for (std::string f; std::getline(row, f, ',');) fields.push_back(f);
  ASSERT_EQ(fields.size(), 10u) << lines[1];
  const int64_t episode = std::stoll(fields[0]);
  EXPECT_GE(episode, kBreakAt);
  EXPECT_LE(episode, kBreakAt + 100);
  EXPECT_EQ(fields[2], "2");
  EXPECT_EQ(fields[7], "2");
  EXPECT_EQ(fields[8], "LOCKED_JOINT");
  EXPECT_EQ(fields[9], "PAPER_AFTER(2)");
  // The graph came from the detection, not from the schedule (which has none): learner.csv's c_2 fell.
  const std::vector<std::string> learner = Lines(fed.run_dir / "learner.csv");
  ASSERT_GE(learner.size(), 3u);
  EXPECT_NE(learner.back().find(",0.4,"), std::string::npos) << learner.back();
  std::filesystem::remove_all(fed.run_dir);
}

// learner.csv as columns by name.
std::map<std::string, std::vector<std::string>> Columns(const std::filesystem::path& path) {
  const std::vector<std::string> lines = Lines(path);
  std::vector<std::string> names;
  std::map<std::string, std::vector<std::string>> columns;
  for (size_t i = 0; i < lines.size(); ++i) {
    std::stringstream row(lines[i]);
    size_t c = 0;
    for (std::string f; std::getline(row, f, ','); ++c) {
      if (i == 0) {
        names.push_back(f);
      } else if (c < names.size()) {
        columns[names[c]].push_back(f);
      }
    }
  }
  return columns;
}

TEST(LearnerDetectionTest, WithAppliedTargetsTheDetectedAgentsZeroedTransitionsBootstrapAtTheAppliedAction) {
  // No malfunction in the schedule: only the detector tells the learner that agent 2 broke.
  Fed fed = FeedRun(/*malfunction=*/true, "applied", /*scheduled=*/false, /*zeroed=*/true,
                    "learner { malfunctioned_agent_target: APPLIED }");
  const std::vector<std::string> detections = Lines(fed.run_dir / "detections.csv");
  ASSERT_EQ(detections.size(), 2u) << "a header and one detection";
  EXPECT_EQ(detections[1].substr(detections[1].find(',', detections[1].find(',') + 1) + 1, 2), "2,");
  auto columns = Columns(fed.run_dir / "learner.csv");
  const std::vector<std::string>& c2 = columns.at("c_2");
  const std::vector<std::string>& applied = columns.at("applied_2");
  ASSERT_EQ(applied.size(), c2.size());
  bool seen_after = false;
  for (size_t i = 0; i < applied.size(); ++i) {
    if (c2[i] == "4") {
      EXPECT_EQ(applied[i], "0") << "row " << i << ": before the detection every agent takes the max";
    } else {
      seen_after = true;
    }
    EXPECT_EQ(columns.at("applied_0")[i], "0") << "row " << i;
  }
  ASSERT_TRUE(seen_after);
  // The last row's window (updates 700-800, env steps 7,100-8,100) samples a replay of 4,000 steps whose share
  // from after the break (episode 200 = step 4,000) rises from 0.78 to 1: its mean is about 0.9.
  EXPECT_GT(std::stod(applied.back()), 0.8);
  std::filesystem::remove_all(fed.run_dir);
}

TEST(LearnerDetectionTest, AHealthyRunSwitchesNoGraphAndWritesNoDetection) {
  Fed fed = FeedRun(/*malfunction=*/false, "healthy");
  const Control control = fed.engine->ControlState();
  for (const GraphEdge& edge : control.graph_edges()) EXPECT_FLOAT_EQ(edge.w(), 1.0f);
  const std::vector<std::string> lines = Lines(fed.run_dir / "detections.csv");
  EXPECT_EQ(lines.size(), 1u) << "only the header";
  std::filesystem::remove_all(fed.run_dir);
}

TEST(LearnerDetectionTest, AGraphOnDetectionThatCannotBeBuiltIsAStartupError) {
  config::RunConfig config = testing::SmallConfig(DetectionConfig(false));
  config.mutable_detection()->mutable_graph_on_detection()->add_edge()->set_i(7);
  config.mutable_detection()->mutable_graph_on_detection()->mutable_edge(0)->set_j(0);
  LearnerEngineOptions options;
  options.run_id = testing::kRunId;
  const auto engine = LearnerEngine::Create(config, options);
  ASSERT_FALSE(engine.ok());
  EXPECT_NE(engine.status().message().find("detection.graph_on_detection"), std::string::npos)
      << engine.status().ToString();
}

}  // namespace
}  // namespace rqf
