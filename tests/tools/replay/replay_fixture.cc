#include "tests/tools/replay/replay_fixture.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "common/config/config_hash.h"
#include "common/config/config_loader.h"
#include "common/rng.h"
#include "idl/control.h"
#include "idl/episode_report.h"
#include "idl/transition_batch.h"
#include "tools/record/recording_convert.h"
#include "tools/record/recording_writer.h"

#ifndef RQF_SOURCE_DIR
#error "RQF_SOURCE_DIR must name the source tree"
#endif

namespace rqf::testing {
namespace {

constexpr int kEpisodeSteps = 20;
constexpr int kStepsPerBatch = 10;

TransitionBatch ValidBatch(const std::string& run_id, uint64_t config_hash, uint32_t actor, uint64_t sequence,
                           bool ends_episode, Rng& rng) {
  TransitionBatch batch;
  batch.run_id(run_id);
  batch.config_hash(config_hash);
  batch.actor_id(actor);
  batch.sequence_number(sequence);
  batch.policy_version(sequence / 4);
  batch.num_agents(4);
  batch.obs_dim(42);
  batch.action_dim(2);
  batch.num_steps(kStepsPerBatch);
  for (int i = 0; i < kStepsPerBatch * 4 * 42; ++i) {
    batch.obs().push_back(float(rng.Uniform(-1, 1)));
    batch.next_obs().push_back(float(rng.Uniform(-1, 1)));
  }
  for (int i = 0; i < kStepsPerBatch * 4 * 2; ++i) batch.actions().push_back(float(rng.Uniform(-1, 1)));
  for (int t = 0; t < kStepsPerBatch; ++t) {
    batch.team_reward().push_back(float(rng.Uniform(-0.1, 0.1)));
    batch.terminal().push_back(false);
    batch.truncated().push_back(ends_episode && t == kStepsPerBatch - 1);
  }
  return batch;
}

EpisodeReport TrainEpisode(uint32_t actor, uint64_t version, float episode_return) {
  EpisodeReport report;
  report.run_id(kReplayRunId);
  report.actor_id(actor);
  report.role(kRoleTrain);
  report.policy_version(version);
  report.global_episode(-1);
  report.episode_return(episode_return);
  report.length(kEpisodeSteps);
  report.reward_terms().stable(0.2f);
  report.reward_terms().forward(episode_return - 0.2f);
  return report;
}

}  // namespace

std::vector<std::string> SmallRunOverrides() {
  return {"network.hidden_sizes=[16]",
          "action_maximizer.random_search.num_samples=16",
          "env.episode_steps=" + std::to_string(kEpisodeSteps),
          "actors.steps_per_batch=" + std::to_string(kStepsPerBatch),
          "learner.warmup_env_steps=100",
          "learner.env_steps_per_update=10",
          "learner.batch_size=32",
          "learner.replay_capacity=4000",
          "learner.publish_every_updates=2",
          "learner.lockstep=true",
          "learner.rate_limiter_tolerance_env_steps=100",
          "exploration.epsilon_decay_episodes=12",
          "schedule.event[0].at_episode=12",
          "evaluation.every_episodes=8",
          "evaluation.episodes_per_round=2",
          "evaluation.final_test_episodes=2",
          "total_training_episodes=24"};
}

std::string SmokeConfigPath() { return std::string(RQF_SOURCE_DIR) + "/configs/smoke.textproto"; }

config::RunConfig SmallRunConfig() {
  StatusOr<config::RunConfig> config = LoadRunConfig(SmokeConfigPath(), SmallRunOverrides());
  EXPECT_TRUE(config.ok()) << config.status().ToString();
  return config.ok() ? *config : config::RunConfig();
}

std::vector<recording::Record> SmallRunRecords(int episodes_per_actor, int64_t span_ns) {
  const uint64_t hash = ConfigHash(SmallRunConfig());
  Rng rng(20261212);
  std::vector<recording::Record> records;
  auto add = [&records](auto fill) {
    recording::Record record;
    fill(&record);
    records.push_back(record);
  };
  Control control;
  control.run_id(kReplayRunId);
  control.config_hash(hash);
  add([&](recording::Record* r) { *r->mutable_control() = ToRecording(control); });

  uint64_t sequence[2] = {0, 0};
  for (int episode = 0; episode < episodes_per_actor; ++episode) {
    for (uint32_t actor = 0; actor < 2; ++actor) {
      for (int b = 0; b < kEpisodeSteps / kStepsPerBatch; ++b) {
        const bool ends = b + 1 == kEpisodeSteps / kStepsPerBatch;
        const TransitionBatch batch = ValidBatch(kReplayRunId, hash, actor, sequence[actor]++, ends, rng);
        add([&](recording::Record* r) { *r->mutable_transitions() = ToRecording(batch); });
      }
      const EpisodeReport report = TrainEpisode(actor, sequence[actor] / 4, float(rng.Uniform(0, 2)));
      add([&](recording::Record* r) { *r->mutable_episode() = ToRecording(report); });
    }
    if (episode == 1) {
      // What the learner rejects: another run's batch, a NaN reward, actor 0's last batch again.
      const TransitionBatch foreign = ValidBatch("another-run", hash, 7, 0, false, rng);
      TransitionBatch nan = ValidBatch(kReplayRunId, hash, 1, sequence[1]++, false, rng);
      nan.team_reward()[3] = std::numeric_limits<float>::quiet_NaN();
      const TransitionBatch repeated = ValidBatch(kReplayRunId, hash, 0, sequence[0] - 1, false, rng);
      const TransitionBatch* rejected[] = {&foreign, &nan, &repeated};
      for (const TransitionBatch* batch : rejected)
        add([&](recording::Record* r) { *r->mutable_transitions() = ToRecording(*batch); });
      control.global_episodes(4);
      add([&](recording::Record* r) { *r->mutable_control() = ToRecording(control); });
    }
  }
  for (size_t i = 0; i < records.size(); ++i)
    records[i].set_receive_time_ns(records.size() < 2 ? 0
                                                      : span_ns * int64_t(i) / int64_t(records.size() - 1));
  return records;
}

void WriteSmallRunRecording(const std::filesystem::path& path,
                            const std::vector<recording::Record>& records) {
  recording::RecordingHeader header;
  header.set_run_id(kReplayRunId);
  *header.mutable_config() = SmallRunConfig();
  header.set_config_hash(ConfigHash(header.config()));
  header.set_start_unix_ns(1765540000000000000);
  auto writer = RecordingWriter::Open(path, header);
  ASSERT_TRUE(writer.ok()) << writer.status().ToString();
  for (const auto& record : records) ASSERT_TRUE((*writer)->Append(record).ok());
  ASSERT_TRUE((*writer)->Close().ok());
}

}  // namespace rqf::testing
