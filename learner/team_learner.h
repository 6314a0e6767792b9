// TeamLearner: the update path of the learner, readable alone — what learner.batch_size, n_step, the loss, the
// target, the graph's c_j and the update threads act on. It owns the team's networks (prediction, target, Adam
// state; learner.target TWIN_MIN: a second team), the TD updater (common/learning/td_update.h: RQF, IQF, or SUM
// through the identity graph), the random streams of the replay sampler and of the updater and, with
// network.observation_normalization, the running statistics of the observations.
//
// One update (Update):
//   1. sample learner.batch_size joint transitions from the replay (n-step returns, learner/replay_buffer.h),
//      shapes per agent: observations (42 x B), actions (2 x B), next observations (42 x B), team reward (B);
//   2. with normalisation: merge the observations accepted since the last update into the statistics, and
//      normalise the batch's observations and next observations with them;
//   3. one TD step on every agent (IQF: each agent's own target; RQF: the team target sum_j c_j Q_j with the
//      graph's team weights c_j), the target networks' Polyak step included.
// The published weights (Fill) are the prediction networks on raw observations: the normalisation, if on, is
// folded into their first layer, so that actors, exports and renders never see it.
//
// Threads: Observe may be called from any thread (its own lock). Everything else is for one thread at a time:
// the engine calls it under its update lock (learner/learner_engine.h).
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/learning/observation_normalizer.h"
#include "common/learning/relational_graph.h"
#include "common/learning/td_update.h"
#include "common/rng.h"
#include "common/status.h"
#include "common/thread_pool.h"
#include "idl/checkpoint.pb.h"
#include "idl/config.pb.h"
#include "idl/params.h"
#include "learner/replay_buffer.h"

namespace rqf {

class TeamLearner {
 public:
  // The update's settings of `config` against the network it builds: a message naming the section
  // ("network: ...", "action_maximizer: ...", "learner: ...") if they cannot work together, else empty. The
  // config validator checks the same fields with file:line; this guards a config built in code.
  static std::string CheckConfig(const config::RunConfig& config, const ReplayShape& shape);

  // REQUIRES: CheckConfig(config, shape) is empty. `pool` (null: single-threaded) must outlive this.
  TeamLearner(const config::RunConfig& config, const ReplayShape& shape, ThreadPool* pool);

  // Joins the observations of one accepted env step (observation_dim x num_agents, column j = agent j) to
  // those the next update merges into the statistics. Without normalisation: nothing. Any thread.
  void Observe(const MatrixRef<float>& observations);

  // One update (above) with the team weights of `graph` (RQF and SUM; IQF ignores it) and, per agent, which
  // sampled transitions bootstrap at the applied action (`applied`: empty, or one rule per agent;
  // learner.malfunctioned_agent_target APPLIED). REQUIRES: `replay` holds at least one step.
  UpdateDiagnostics Update(const ReplayBuffer& replay, const RelationalGraph& graph,
                           std::span<const AppliedActionRule> applied = {});

  // Appends each agent's prediction network, as the actors run it (raw observations), to `params`.
  void FillWeights(Params* params) const;

  // The team (networks, optimiser, statistics), the twin team and the random streams, into `checkpoint`.
  void Encode(checkpoint::Checkpoint* checkpoint) const;

  // What a checkpoint restores, decoded and checked before anything changes (SetState commits it).
  struct State {
    std::vector<AgentNetworks<float>> team, twin_team;
    std::optional<ObservationNormalizer> normalizer, observed;
    Rng::State sample_rng, update_rng;
  };
  // kFailedPrecondition if the checkpoint's teams have other counts or shapes, kDataLoss if a random stream is
  // missing or damaged. `where` prefixes the messages ("resuming from <file>").
  StatusOr<State> Decode(const checkpoint::Checkpoint& checkpoint, const std::string& where) const;
  void SetState(State state);

  // The team's networks. REQUIRES: no update running concurrently.
  const std::vector<AgentNetworks<float>>& team() const { return team_; }

 private:
  const config::LearnerConfig::Algorithm algorithm_;
  const int batch_size_;
  const NStepReturns returns_;
  std::vector<AgentNetworks<float>> team_;
  std::vector<AgentNetworks<float>> twin_team_;  // learner.target TWIN_MIN: the second networks; else empty
  TdUpdater<float> updater_;
  Rng sample_rng_;  // replay sampling
  Rng update_rng_;  // the updater's (random-search candidates)
  JointBatch<float> batch_;
  // network.observation_normalization: the statistics the updates normalise with and the weights fold in;
  // they take in observed_ at each update. Else empty.
  std::optional<ObservationNormalizer> normalizer_;
  // The accepted observations since the last update (Observe), guarded by observed_mu_.
  mutable std::mutex observed_mu_;
  std::optional<ObservationNormalizer> observed_;
};

}  // namespace rqf
