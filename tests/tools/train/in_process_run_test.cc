#include "tools/train/in_process_run.h"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

#include "common/config/config_loader.h"

namespace rqf {
namespace {

// A CSV file as rows of column name -> text.
std::vector<std::map<std::string, std::string>> ReadCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::map<std::string, std::string>> rows;
  std::string line;
  std::vector<std::string> header;
  auto split = [](const std::string& text) {
    std::vector<std::string> cells;
    std::stringstream ss(text);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    return cells;
  };
  if (!std::getline(in, line)) return rows;
  header = split(line);
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split(line);
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

// The smoke config scaled down to ~3k env steps: 30 episodes, the malfunction of agent 0 and the graph
// switch at episode 14, a round of 3 episodes every 10, final tests of 3.
constexpr int kSwitchEpisode = 14;

config::RunConfig SmallSmokeConfig(const std::filesystem::path& root) {
  auto config = LoadRunConfig(
      std::filesystem::path(RQF_SOURCE_DIR) / "configs/smoke.textproto",
      {"run.root_dir=" + root.string(), "run.name=in-process-test", "total_training_episodes=30",
       "network.hidden_sizes=[32]", "schedule.event[0].at_episode=" + std::to_string(kSwitchEpisode),
       "evaluation.every_episodes=10", "evaluation.episodes_per_round=3", "evaluation.final_test_episodes=3",
       "learner.warmup_env_steps=500", "learner.checkpoint_every_updates=100",
       "exploration.epsilon_decay_episodes=20"});
  EXPECT_TRUE(config.ok()) << config.status().ToString();
  return config.value();
}

struct ControlSeen {
  uint64_t global_episodes;
  size_t malfunctions;
  std::vector<std::tuple<uint32_t, uint32_t, float>> edges;
};

TEST(InProcessRunTest, SmokeRunCompletesWithAgreeingCountersEvalRoundsAndTheSwitchOnSchedule) {
  const std::filesystem::path root =
      std::filesystem::temp_directory_path() / ("rqf_in_process_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(root);
  const config::RunConfig config = SmallSmokeConfig(root);

  InProcessOptions options;
  options.time_limit = std::chrono::seconds(300);
  std::vector<ControlSeen> controls;
  options.on_control = [&](const Control& c) {
    ControlSeen seen{c.global_episodes(), c.malfunctions().size(), {}};
    for (const GraphEdge& e : c.graph_edges()) seen.edges.emplace_back(e.i(), e.j(), e.w());
    controls.push_back(std::move(seen));
  };
  auto result = RunInProcess(config, options);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  const InProcessResult& r = result.value();

  // The run finished, and every transition sent was inserted or counted as rejected.
  EXPECT_TRUE(r.learner.done);
  // 30 episodes, plus a few that finished on credit granted before the end: an actor learns of the end only
  // from the next control state (<= 2 ms later), and short (flipped) episodes fit into the credit it had.
  const int train_envs = config.actors().num_train_actors() * config.actors().envs_per_actor();
  constexpr int kControlLagEpisodes = 6;
  EXPECT_GE(r.learner.global_episodes, 30);
  EXPECT_LE(r.learner.global_episodes, 30 + kControlLagEpisodes);
  const InProcessTraffic& t = r.traffic;
  EXPECT_GE(t.steps_sent, 30);
  EXPECT_EQ(t.steps_sent, t.steps_accepted + t.steps_rejected);
  EXPECT_EQ(t.batches_sent, t.batches_accepted + t.batches_rejected);
  EXPECT_EQ(t.steps_rejected, 0);
  EXPECT_EQ(r.learner.rejected_total, 0);
  EXPECT_EQ(r.learner.env_steps, t.steps_accepted);
  int64_t worker_steps = 0;
  for (const ActorWorkerStats& s : r.train_actors) worker_steps += s.steps_sent;
  EXPECT_EQ(worker_steps, t.steps_sent);
  // The rate limiter held the update-to-data ratio: one update per 10 inserted env steps after warm-up.
  EXPECT_GT(r.learner.updates, 0);
  EXPECT_LE(r.learner.updates, (r.learner.env_steps - 500) / 10 + 1);
  EXPECT_GE(r.learner.updates, (r.learner.env_steps - 500) / 10 - 60);

  // Eval rounds: periodic ones at 10, 20 (30 coincides with the end) and the two final tests.
  EXPECT_GE(r.learner.eval_rounds_done, 2);
  EXPECT_EQ(r.learner.final_tests_done, 2);
  const auto eval_rows = ReadCsv(r.run_dir / "eval.csv");
  int final_tests = 0;
  int64_t eval_episodes = 0;
  for (const auto& row : eval_rows) {
    final_tests += row.at("final_test") == "1";
    eval_episodes += std::stoi(row.at("episodes"));
  }
  EXPECT_EQ(final_tests, 2);
  EXPECT_GE(eval_rows.size(), 4u);
  // Every eval episode the eval actor sent went into a round (or was counted stale).
  ASSERT_EQ(r.eval_actors.size(), 1u);
  EXPECT_EQ(r.eval_actors[0].episodes_reported, eval_episodes + r.learner.stale_eval_episodes);
  EXPECT_EQ(r.eval_actors[0].steps_sent, 0);

  // The malfunction and the graph switch. The learner first runs the final test of phase 0 (train actors
  // get no new credit meanwhile, but episodes already running may still finish on the credit they had), so
  // the switch comes at episode 14 plus a few (see kControlLagEpisodes), once, and stays.
  ASSERT_FALSE(controls.empty());
  const auto before_edges = controls.front().edges;
  std::optional<uint64_t> switched_at;
  for (const ControlSeen& c : controls) {
    if (!switched_at && c.malfunctions > 0) switched_at = c.global_episodes;
    if (!switched_at) {
      EXPECT_EQ(c.malfunctions, 0u) << "at episode " << c.global_episodes;
      EXPECT_EQ(c.edges, before_edges) << "at episode " << c.global_episodes;
    } else {
      EXPECT_EQ(c.malfunctions, 1u) << "at episode " << c.global_episodes;
      EXPECT_NE(c.edges, before_edges)
          << "the graph switches with the malfunction, at episode " << c.global_episodes;
    }
  }
  ASSERT_TRUE(switched_at.has_value());
  EXPECT_GE(*switched_at, uint64_t(kSwitchEpisode));
  EXPECT_LE(*switched_at, uint64_t(kSwitchEpisode + kControlLagEpisodes));
  // train.csv: phase 1 from the switch on; episodes with the malfunction only in phase 1, and in phase 1
  // all have it but those started before the actor saw the switch (one running per env, plus a few).
  const auto train_rows = ReadCsv(r.run_dir / "train.csv");
  ASSERT_EQ(int64_t(train_rows.size()), r.learner.global_episodes);
  int in_flight = 0;
  int64_t episode_steps = 0;
  for (const auto& row : train_rows) {
    episode_steps += std::stoi(row.at("length"));
    const int episode = std::stoi(row.at("global_episode"));
    const bool malfunction = row.at("malfunction") == "1";
    const bool phase1 = row.at("phase") == "1";
    if (episode <= kSwitchEpisode) {
      EXPECT_FALSE(phase1) << "episode " << episode;
    }
    if (episode > kSwitchEpisode + kControlLagEpisodes) {
      EXPECT_TRUE(phase1) << "episode " << episode;
    }
    if (malfunction) {
      EXPECT_TRUE(phase1) << "episode " << episode;
    }
    if (phase1 && !malfunction) ++in_flight;
  }
  EXPECT_LE(in_flight, kControlLagEpisodes);
  // The inserted steps are the reported episodes' steps plus the unfinished episodes' (at most one per env).
  EXPECT_LE(episode_steps, r.learner.env_steps);
  EXPECT_LE(r.learner.env_steps - episode_steps, int64_t(train_envs) * config.env().episode_steps());

  // The run directory is complete and resumable.
  EXPECT_TRUE(std::filesystem::exists(r.run_dir / "learner.csv"));
  EXPECT_TRUE(std::filesystem::exists(r.last_checkpoint));
  std::filesystem::remove_all(root);
}

TEST(InProcessRunTest, ASecondRunOfTheSameConfigGoesToANewFolderAndLeavesTheFirstAsItWas) {
  // The README's commands: rqf-launch and then rqf-train of one config, both defaulting to run.root_dir/run.name.
  const std::filesystem::path root =
      std::filesystem::temp_directory_path() / ("rqf_in_process_twice_" + std::to_string(::getpid()));
  std::filesystem::remove_all(root);
  config::RunConfig config = SmallSmokeConfig(root);
  config.set_total_training_episodes(6);
  config.mutable_schedule()->Clear();
  config.mutable_evaluation()->set_final_test_episodes(0);
  InProcessOptions options;
  options.time_limit = std::chrono::seconds(120);
  auto first = RunInProcess(config, options);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  const std::filesystem::path first_dir = first->run_dir;
  const auto first_train = ReadCsv(first_dir / "train.csv");
  std::ifstream first_id_file(first_dir / "run_id");
  std::string first_id;
  std::getline(first_id_file, first_id);

  auto second = RunInProcess(config, options);
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_EQ(second->run_dir, first_dir.string() + "-2");
  EXPECT_EQ(ReadCsv(first_dir / "train.csv").size(), first_train.size()) << "the first run's rows are its own";
  std::ifstream again(first_dir / "run_id");
  std::string id_after;
  std::getline(again, id_after);
  EXPECT_EQ(id_after, first_id);

  // An explicit folder that holds a run is refused, not written over.
  options.run_dir = first_dir;
  auto third = RunInProcess(config, options);
  ASSERT_FALSE(third.ok());
  EXPECT_EQ(third.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadCsv(first_dir / "train.csv").size(), first_train.size());
  std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace rqf
