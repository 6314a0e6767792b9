// Shared fixtures of the learner engine's tests: a small resolved config (networks of 32 units so that
// updates take microseconds), well-formed transition batches and episode reports.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/config/config_defaults.h"
#include "common/config/config_loader.h"
#include "common/config/config_validator.h"
#include "common/rng.h"
#include "idl/config.pb.h"
#include "idl/episode_report.h"
#include "idl/transition_batch.h"

namespace rqf::testing {

inline constexpr char kRunId[] = "test-run";

// A small lockstep RQF run: warm-up 100 env steps, one update of 16 per 10 env steps, 20 episodes.
// `extra` (text format) is merged over it: its singular fields override, its repeated fields append.
inline config::RunConfig SmallConfig(const std::string& extra = "") {
  const std::string text = R"pb(
    run { name: "test" seed: 3 }
    network { hidden_sizes: [ 32 ] }
    action_maximizer { random_search { num_samples: 16 } }
    learner {
      replay_capacity: 4000
      batch_size: 16
      warmup_env_steps: 100
      env_steps_per_update: 10
      publish_every_updates: 5
      checkpoint_every_updates: 0
      lockstep: true
      rate_limiter_tolerance_env_steps: 100
    }
    exploration { epsilon_start: 1.0 epsilon_end: 0.1 epsilon_decay_episodes: 10 }
    evaluation { every_episodes: 4 episodes_per_round: 3 trajectories_to_keep: 2 final_test_episodes: 0 }
    actors { num_train_actors: 2 }
    total_training_episodes: 20
  )pb";
  auto parsed = ParseRunConfig(text, "small_config");
  EXPECT_TRUE(parsed.ok()) << parsed.status().ToString();
  config::RunConfig config = parsed.value();
  auto overrides = ParseRunConfig(extra, "small_config_extra");
  EXPECT_TRUE(overrides.ok()) << overrides.status().ToString();
  config.MergeFrom(overrides.value());
  ResolveDefaults(&config);
  const Status valid = ValidateRunConfig(config, "small_config");
  EXPECT_TRUE(valid.ok()) << valid.ToString();
  return config;
}

// A valid batch of `steps` env steps of the Ant 4x2 (4 agents, 42 observations, 2 actions) with values
// drawn from `rng`.
inline TransitionBatch MakeBatch(uint64_t config_hash, uint32_t actor, uint64_t sequence, int steps, Rng& rng,
                                 const std::string& run_id = kRunId) {
  TransitionBatch batch;
  batch.run_id(run_id);
  batch.config_hash(config_hash);
  batch.actor_id(actor);
  batch.sequence_number(sequence);
  batch.policy_version(0);
  batch.num_agents(4);
  batch.obs_dim(42);
  batch.action_dim(2);
  batch.num_steps(uint32_t(steps));
  for (int i = 0; i < steps * 4 * 42; ++i) {
    batch.obs().push_back(float(rng.Uniform(-1, 1)));
    batch.next_obs().push_back(float(rng.Uniform(-1, 1)));
  }
  for (int i = 0; i < steps * 4 * 2; ++i) batch.actions().push_back(float(rng.Uniform(-1, 1)));
  for (int t = 0; t < steps; ++t) {
    batch.team_reward().push_back(float(rng.Uniform(-1, 1)));
    batch.terminal().push_back(rng.Uniform() < 0.05);
    batch.truncated().push_back(false);
  }
  return batch;
}

inline EpisodeReport MakeTrainReport(uint32_t actor, float episode_return,
                                     const std::string& run_id = kRunId) {
  EpisodeReport report;
  report.run_id(run_id);
  report.actor_id(actor);
  report.role(kRoleTrain);
  report.global_episode(-1);
  report.episode_return(episode_return);
  report.length(100);
  report.reward_terms().stable(1.0f);
  report.reward_terms().forward(episode_return - 1.0f);
  return report;
}

inline EpisodeReport MakeEvalReport(uint64_t round, uint64_t version, float episode_return, bool flipped,
                                    int trajectory_steps = 0) {
  EpisodeReport report;
  report.run_id(kRunId);
  report.actor_id(100);
  report.role(kRoleEval);
  report.policy_version(version);
  report.eval_round_id(round);
  report.episode_return(episode_return);
  report.length(trajectory_steps > 0 ? uint32_t(trajectory_steps) : 100);
  report.flipped(flipped);
  for (int t = 0; t < trajectory_steps; ++t) {
    report.trajectory_xy().push_back(0.1f * t);
    report.trajectory_xy().push_back(-0.05f * t);
  }
  return report;
}

}  // namespace rqf::testing
