#include "tests/tools/record/recording_samples.h"

#include <cstring>
#include <limits>
#include <vector>

namespace rqf::testing {
namespace {

// A NaN whose payload bits are not the default quiet NaN's.
float PayloadNan(uint32_t payload) {
  const uint32_t bits = 0x7FC00000u | (payload & 0x3FFFFFu) | 1u;
  float value;
  std::memcpy(&value, &bits, sizeof(value));
  return value;
}

// Deterministic values in (-1, 1) with a few special ones mixed in.
float Value(uint32_t seed, uint32_t i) {
  const uint32_t h = (seed * 2654435761u) ^ (i * 40503u + 0x9E3779B9u);
  switch (h % 97) {
    case 0:
      return PayloadNan(h);
    case 1:
      return -0.0f;
    case 2:
      return std::numeric_limits<float>::infinity();
    case 3:
      return std::numeric_limits<float>::denorm_min();
    default:
      return float(int32_t(h % 20001u) - 10000) / 10001.0f;
  }
}

bool SameFloats(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

bool SameFloat(float a, float b) { return std::memcmp(&a, &b, sizeof(float)) == 0; }

}  // namespace

TransitionBatch MakeBatch(uint32_t seed, uint32_t steps) {
  TransitionBatch batch;
  batch.run_id("run-" + std::to_string(seed % 3));
  batch.config_hash(0xF00DCAFE12345678ull ^ seed);
  batch.actor_id(seed % 5);
  batch.sequence_number(uint64_t(seed) * 3 + 1);
  batch.env_steps_before(uint64_t(seed) * 50 + 3);
  batch.policy_version(uint64_t(seed) << 33);
  batch.num_agents(4);
  batch.obs_dim(42);
  batch.action_dim(2);
  batch.num_steps(steps);
  for (uint32_t i = 0; i < steps * 4 * 42; ++i) {
    batch.obs().push_back(Value(seed, i));
    batch.next_obs().push_back(Value(seed + 1000, i));
  }
  for (uint32_t i = 0; i < steps * 4 * 2; ++i) batch.actions().push_back(Value(seed + 2000, i));
  for (uint32_t t = 0; t < steps; ++t) {
    batch.team_reward().push_back(Value(seed + 3000, t));
    batch.terminal().push_back((t + seed) % 7 == 3);
    batch.truncated().push_back(t + 1 == steps);
  }
  return batch;
}

EpisodeReport MakeEpisode(uint32_t seed) {
  EpisodeReport report;
  report.run_id("run-" + std::to_string(seed % 3));
  report.actor_id(100 + seed);
  report.role(uint8_t(seed % 3));  // 2 is no role: the learner rejects it
  report.policy_version(seed * 11ull);
  report.global_episode(seed % 2 == 0 ? -1 : int64_t(seed) * 1000);
  report.eval_round_id(seed);
  report.episode_return(Value(seed, 1) * 500.0f);
  report.length(20 + seed);
  report.flipped(seed % 2 == 1);
  report.malfunction_in_force(seed % 4 == 1);
  report.reward_terms().stable(0.01f * float(seed));
  report.reward_terms().forward(Value(seed, 2));
  report.reward_terms().control(Value(seed, 3));
  report.reward_terms().flip_penalty(seed % 2 == 1 ? 100.0f : 0.0f);
  for (uint32_t i = 0; i < 2 * report.length() * (seed % 2); ++i)
    report.trajectory_xy().push_back(Value(seed, i));
  return report;
}

Control MakeControl(uint32_t seed) {
  Control control;
  control.run_id("run-" + std::to_string(seed % 3));
  control.config_hash(0xABCDEF0123456789ull + seed);
  control.phase(uint8_t(seed % 4));  // 3 is no phase
  control.global_episodes(seed * 7ull);
  control.global_env_steps(seed * 700ull);
  control.epsilon(Value(seed, 4));
  for (uint32_t i = 0; i < 4; ++i) {
    for (uint32_t j = 0; j < 4; ++j) {
      GraphEdge edge;
      edge.i(i);
      edge.j(j);
      edge.w(i == j ? 1.0f : 0.1f * float(seed % 10));
      control.graph_edges().push_back(edge);
    }
  }
  for (uint32_t k = 0; k < seed % 3; ++k) {
    Malfunction malfunction;
    malfunction.agent(k);
    malfunction.mode(uint8_t(1 + (seed + k) % 5));  // 5 is no mode
    malfunction.sigma(0.25f * float(k));
    control.malfunctions().push_back(malfunction);
  }
  control.rate_limited(seed % 2 == 0);
  for (uint32_t a = 0; a < 3; ++a) {
    InsertCredit credit;
    credit.actor_id(a);
    credit.env_steps_allowed(1000ull * (a + seed));
    credit.env_steps_received(900ull * (a + seed) + 7);
    credit.env_steps_lost(40ull * (a + seed) + 1);
    control.insert_credit().push_back(credit);
  }
  control.eval_request().round_id(seed / 2);
  control.eval_request().pinned_version(seed * 5ull);
  control.eval_request().episodes(seed % 11);
  control.stop(seed % 5 == 4);
  control.episode_reports(seed * 3ull + 1);
  return control;
}

recording::RecordingHeader MakeHeader(const std::string& run_id) {
  recording::RecordingHeader header;
  header.set_run_id(run_id);
  header.mutable_config()->mutable_run()->set_name("recording_test");
  header.set_config_hash(0x0123456789ABCDEFull);
  recording::TopicInfo* topic = header.add_topics();
  topic->set_topic_name("rqf/transitions");
  topic->set_type_name("rqf::TransitionBatch");
  header.set_start_unix_ns(1765500000123456789);
  return header;
}

bool SameBits(const TransitionBatch& a, const TransitionBatch& b) {
  return a.run_id() == b.run_id() && a.config_hash() == b.config_hash() && a.actor_id() == b.actor_id() &&
         a.sequence_number() == b.sequence_number() && a.env_steps_before() == b.env_steps_before() &&
         a.policy_version() == b.policy_version() &&
         a.num_agents() == b.num_agents() && a.obs_dim() == b.obs_dim() && a.action_dim() == b.action_dim() &&
         a.num_steps() == b.num_steps() && SameFloats(a.obs(), b.obs()) &&
         SameFloats(a.actions(), b.actions()) && SameFloats(a.team_reward(), b.team_reward()) &&
         a.terminal() == b.terminal() && a.truncated() == b.truncated() &&
         SameFloats(a.next_obs(), b.next_obs());
}

bool SameBits(const EpisodeReport& a, const EpisodeReport& b) {
  return a.run_id() == b.run_id() && a.actor_id() == b.actor_id() && a.role() == b.role() &&
         a.policy_version() == b.policy_version() && a.global_episode() == b.global_episode() &&
         a.eval_round_id() == b.eval_round_id() && SameFloat(a.episode_return(), b.episode_return()) &&
         a.length() == b.length() && a.flipped() == b.flipped() &&
         a.malfunction_in_force() == b.malfunction_in_force() &&
         SameFloat(a.reward_terms().stable(), b.reward_terms().stable()) &&
         SameFloat(a.reward_terms().forward(), b.reward_terms().forward()) &&
         SameFloat(a.reward_terms().control(), b.reward_terms().control()) &&
         SameFloat(a.reward_terms().flip_penalty(), b.reward_terms().flip_penalty()) &&
         SameFloats(a.trajectory_xy(), b.trajectory_xy());
}

bool SameBits(const Control& a, const Control& b) {
  if (a.graph_edges().size() != b.graph_edges().size()) return false;
  for (size_t k = 0; k < a.graph_edges().size(); ++k) {
    const GraphEdge &x = a.graph_edges()[k], &y = b.graph_edges()[k];
    if (x.i() != y.i() || x.j() != y.j() || !SameFloat(x.w(), y.w())) return false;
  }
  if (a.malfunctions().size() != b.malfunctions().size()) return false;
  for (size_t k = 0; k < a.malfunctions().size(); ++k) {
    const Malfunction &x = a.malfunctions()[k], &y = b.malfunctions()[k];
    if (x.agent() != y.agent() || x.mode() != y.mode() || !SameFloat(x.sigma(), y.sigma())) return false;
  }
  return a.run_id() == b.run_id() && a.config_hash() == b.config_hash() && a.phase() == b.phase() &&
         a.global_episodes() == b.global_episodes() && a.global_env_steps() == b.global_env_steps() &&
         SameFloat(a.epsilon(), b.epsilon()) && a.rate_limited() == b.rate_limited() &&
         a.insert_credit() == b.insert_credit() && a.eval_request() == b.eval_request() &&
         a.stop() == b.stop();
}

}  // namespace rqf::testing
