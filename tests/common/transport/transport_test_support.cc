#include "tests/common/transport/transport_test_support.h"

#include <unistd.h>

#include <atomic>
#include <cstdlib>

namespace rqf::transport::testing {

int TestDomainId() { return 10 + static_cast<int>(getpid() % 200); }

std::string UniqueTopicPrefix(const std::string& tag) {
  static std::atomic<int> counter{0};
  return "rqftest_" + std::to_string(getpid()) + "_" + std::to_string(counter++) + "_" + tag + "/";
}

ParticipantOptions TestParticipantOptions(const std::string& tag, const std::string& name) {
  ParticipantOptions options;
  options.domain_id = TestDomainId();
  options.topic_prefix = UniqueTopicPrefix(tag);
  options.name = name;
  options.profile = "local";
  return options;
}

int CleanSharedMemory() { return std::system("fastdds shm clean >/dev/null 2>&1"); }

uint32_t ParameterCount(const std::vector<uint32_t>& layer_sizes) {
  uint32_t count = 0;
  for (size_t l = 1; l < layer_sizes.size(); ++l)
    count += layer_sizes[l - 1] * layer_sizes[l] + layer_sizes[l];
  return count;
}

namespace {

// A float that depends on (seed, index) and is exact in binary, so equality after a round trip is exact.
float Value(uint64_t seed, uint64_t index) {
  return static_cast<float>(static_cast<int64_t>((seed * 7919 + index * 31) % 2001) - 1000) / 1024.0f;
}

}  // namespace

TransitionBatch MakeTransitionBatch(uint64_t sequence_number, uint32_t num_steps, uint64_t seed) {
  constexpr uint32_t kAgents = 4, kObsDim = 42, kActionDim = 2;
  TransitionBatch batch;
  batch.run_id("run-" + std::to_string(seed));
  batch.config_hash(0x9e3779b97f4a7c15ull ^ seed);
  batch.actor_id(static_cast<uint32_t>(seed % 16 + 1));
  batch.sequence_number(sequence_number);
  batch.policy_version(seed + 3);
  batch.num_agents(kAgents);
  batch.obs_dim(kObsDim);
  batch.action_dim(kActionDim);
  batch.num_steps(num_steps);
  const uint64_t obs_size = uint64_t{num_steps} * kAgents * kObsDim;
  const uint64_t action_size = uint64_t{num_steps} * kAgents * kActionDim;
  for (uint64_t k = 0; k < obs_size; ++k) batch.obs().push_back(Value(seed + sequence_number, k));
  for (uint64_t k = 0; k < action_size; ++k) batch.actions().push_back(Value(seed + 1, k) / 1000.0f);
  for (uint32_t t = 0; t < num_steps; ++t) {
    batch.team_reward().push_back(Value(seed + 2, t));
    batch.terminal().push_back(t + 1 == num_steps && seed % 2 == 0);
    batch.truncated().push_back(t + 1 == num_steps && seed % 2 == 1);
  }
  for (uint64_t k = 0; k < obs_size; ++k) batch.next_obs().push_back(Value(seed + sequence_number + 1, k));
  return batch;
}

EpisodeReport MakeEpisodeReport(uint64_t seed, uint32_t length) {
  EpisodeReport report;
  report.run_id("run-" + std::to_string(seed));
  report.actor_id(static_cast<uint32_t>(seed + 2));
  report.role(kRoleEval);
  report.policy_version(seed + 11);
  report.global_episode(static_cast<int64_t>(seed) * 100 - 1);
  report.eval_round_id(seed + 5);
  report.episode_return(Value(seed, 1) * 100.0f);
  report.length(length);
  report.flipped(true);
  report.malfunction_in_force(true);
  EpisodeRewardTerms terms;
  terms.stable(0.01f * static_cast<float>(length));
  terms.forward(Value(seed, 2));
  terms.control(Value(seed, 3) + 2.0f);
  terms.flip_penalty(100.0f);
  report.reward_terms(terms);
  for (uint32_t k = 0; k < 2 * length; ++k) report.trajectory_xy().push_back(Value(seed, k));
  return report;
}

Params MakeParams(uint64_t version, uint32_t num_agents) {
  const std::vector<uint32_t> layers(std::begin(kPaperLayerSizes), std::end(kPaperLayerSizes));
  const uint32_t count = ParameterCount(layers);
  Params params;
  params.run_id("run-params");
  params.version(version);
  params.update_count(version * 50);
  for (uint32_t agent = 0; agent < num_agents; ++agent) {
    AgentWeights weights;
    weights.layer_sizes(layers);
    weights.values().resize(count);
    for (uint32_t k = 0; k < count; ++k) weights.values()[k] = Value(version * 4 + agent, k);
    params.agents().push_back(std::move(weights));
  }
  return params;
}

Control MakeControl(uint64_t seed) {
  Control control;
  control.run_id("run-" + std::to_string(seed));
  control.config_hash(seed * 977);
  control.phase(kPhaseTraining);
  control.global_episodes(seed * 10 + 1);
  control.global_env_steps(seed * 1000 + 7);
  control.epsilon(0.25f);
  for (uint32_t i = 0; i < 4; ++i) {
    for (uint32_t j = 0; j < 4; ++j) {
      GraphEdge edge;
      edge.i(i);
      edge.j(j);
      edge.w(j == 2 ? 0.125f : 1.0f);
      control.graph_edges().push_back(edge);
    }
  }
  Malfunction malfunction;
  malfunction.agent(2);
  malfunction.mode(kMalfunctionActionNoise);
  malfunction.sigma(0.5f);
  control.malfunctions().push_back(malfunction);
  control.rate_limited(true);
  for (uint32_t actor = 1; actor <= 3; ++actor) {
    InsertCredit credit;
    credit.actor_id(actor);
    credit.env_steps_allowed(seed * 100 + actor);
    control.insert_credit().push_back(credit);
  }
  EvalRequest request;
  request.round_id(seed + 1);
  request.pinned_version(seed + 40);
  request.episodes(100);
  control.eval_request(request);
  control.stop(true);
  return control;
}

ProcessHeartbeat MakeHeartbeat(uint64_t seed) {
  ProcessHeartbeat status;
  status.run_id("run-" + std::to_string(seed));
  status.process_kind(kProcessTrainActor);
  status.id(static_cast<uint32_t>(seed + 1));
  status.host("host-" + std::to_string(seed));
  status.pid(static_cast<int32_t>(getpid()));
  status.state(kStateThrottled);
  status.env_steps_per_s(5123.5);
  status.updates_per_s(512.25);
  status.samples_per_s(4096.125);
  status.last_version_seen(seed + 9);
  status.timestamp_ns(1'700'000'000'000'000'000 + static_cast<int64_t>(seed));
  return status;
}

double ParamsChecksum(const Params& params) {
  double sum = 0.0;
  for (const AgentWeights& agent : params.agents()) {
    for (size_t k = 0; k < agent.values().size(); ++k)
      sum += agent.values()[k] * static_cast<double>(k % 97 + 1);
  }
  return sum;
}

}  // namespace rqf::transport::testing
