#include "learner/team_learner.h"

#include <span>
#include <utility>

#include "common/config/learning_specs.h"
#include "learner/learner_checkpoint.h"

namespace rqf {
namespace {

// The random streams' names in a checkpoint (checkpoint::RngState.name).
constexpr char kSampleRngName[] = "replay_sampler";
constexpr char kUpdateRngName[] = "update";
// Streams derived from the run seed (rqf::Rng::Derive): fixed numbers, so that a config gives one run.
constexpr uint64_t kTeamStream = 1;
constexpr uint64_t kSampleStream = 2;
constexpr uint64_t kUpdateStream = 3;
constexpr uint64_t kTwinTeamStream = 4;  // learner.target TWIN_MIN: the second networks

QFunctionalSpec SpecFromConfig(const config::RunConfig& config, const ReplayShape& shape) {
  return QFunctionalSpecFromConfig(config, shape.observation_dim, shape.action_dim);
}

AdamOptions AdamFromConfig(const config::LearnerConfig& learner) {
  AdamOptions adam;
  adam.learning_rate = learner.learning_rate();
  adam.beta1 = learner.adam_beta1();
  adam.beta2 = learner.adam_beta2();
  adam.epsilon = learner.adam_epsilon();
  return adam;
}

BootstrapTarget TargetFromConfig(config::LearnerConfig::Target target) {
  switch (target) {
    case config::LearnerConfig::DOUBLE:
      return BootstrapTarget::kDouble;
    case config::LearnerConfig::TOP_FRACTION_MEAN:
      return BootstrapTarget::kTopFractionMean;
    case config::LearnerConfig::TWIN_MIN:
      return BootstrapTarget::kTwinMin;
    default:
      return BootstrapTarget::kMax;
  }
}

UpdateOptions UpdateFromConfig(const config::RunConfig& config) {
  const config::LearnerConfig& learner = config.learner();
  UpdateOptions update;
  update.gamma = learner.gamma();
  update.tau = learner.tau();
  update.maximizer = MaximizerSpecFromConfig(config);
  update.loss.kind = learner.loss() == config::LearnerConfig::HUBER ? TdLoss::kHuber : TdLoss::kSquared;
  update.loss.huber_delta = learner.huber_delta();
  update.target = TargetFromConfig(learner.target());
  update.top_fraction = learner.top_fraction();
  update.max_gradient_norm = learner.max_gradient_norm();
  update.reward_clip = learner.reward_clip();
  update.reward_scale = learner.reward_scale();
  update.team_weight_mean = learner.team_weight_mean();
  update.share_loss_weight = learner.share_loss_weight();
  update.matmul_precision =
      learner.matmul_precision() == config::LearnerConfig::BF16 ? MatmulPrecision::kBf16 : MatmulPrecision::kFp32;
  return update;
}

std::vector<AgentNetworks<float>> MakeTeamOf(const config::RunConfig& config, const ReplayShape& shape,
                                             uint64_t stream) {
  return MakeTeam<float>(shape.num_agents, SpecFromConfig(config, shape), AdamFromConfig(config.learner()),
                         Rng(config.run().seed()).Derive(stream));
}

}  // namespace

std::string TeamLearner::CheckConfig(const config::RunConfig& config, const ReplayShape& shape) {
  const QFunctionalSpec spec = SpecFromConfig(config, shape);
  if (const std::string error = spec.Validate(); !error.empty()) return "network: " + error;
  const UpdateOptions update = UpdateFromConfig(config);
  if (const std::string error = update.maximizer.Validate(spec.basis); !error.empty())
    return "action_maximizer: " + error;
  if (const std::string error = update.Validate(spec.basis); !error.empty()) return "learner: " + error;
  return "";
}

TeamLearner::TeamLearner(const config::RunConfig& config, const ReplayShape& shape, ThreadPool* pool)
    : algorithm_(config.learner().algorithm()),
      batch_size_(config.learner().batch_size()),
      returns_{.n = config.learner().n_step(), .gamma = config.learner().gamma()},
      team_(MakeTeamOf(config, shape, kTeamStream)),
      twin_team_(config.learner().target() == config::LearnerConfig::TWIN_MIN
                     ? MakeTeamOf(config, shape, kTwinTeamStream)
                     : std::vector<AgentNetworks<float>>{}),
      updater_(UpdateFromConfig(config), pool),
      sample_rng_(Rng(config.run().seed()).Derive(kSampleStream)),
      update_rng_(Rng(config.run().seed()).Derive(kUpdateStream)) {
  if (config.network().observation_normalization()) {
    normalizer_.emplace(shape.num_agents, shape.observation_dim);
    observed_.emplace(shape.num_agents, shape.observation_dim);
  }
}

void TeamLearner::Observe(const MatrixRef<float>& observations) {
  if (!observed_) return;
  std::lock_guard<std::mutex> lock(observed_mu_);
  observed_->Observe(observations);
}

UpdateDiagnostics TeamLearner::Update(const ReplayBuffer& replay, const RelationalGraph& graph,
                                      std::span<const AppliedActionRule> applied) {
  replay.Sample(batch_size_, sample_rng_, &batch_, returns_, applied);
  if (normalizer_) {
    {
      std::lock_guard<std::mutex> lock(observed_mu_);
      normalizer_->Merge(*observed_);
      observed_->Clear();
    }
    for (int j = 0; j < batch_.num_agents(); ++j) {
      normalizer_->Normalize(j, &batch_.observations[size_t(j)]);
      normalizer_->Normalize(j, &batch_.next_observations[size_t(j)]);
    }
  }
  std::vector<AgentNetworks<float>>* twin = twin_team_.empty() ? nullptr : &twin_team_;
  return algorithm_ == config::LearnerConfig::IQF ? updater_.IndependentUpdate(team_, batch_, update_rng_, twin)
                                                  : updater_.RelationalUpdate(team_, batch_, graph, update_rng_, twin);
}

void TeamLearner::FillWeights(Params* params) const {
  for (int j = 0; j < int(team_.size()); ++j) {
    AgentWeights weights;
    const Mlp<float>& network = team_[size_t(j)].prediction.network();
    const MlpSpec& spec = network.spec();
    weights.layer_sizes().push_back(uint32_t(spec.input_dim));
    for (int h : spec.hidden_sizes) weights.layer_sizes().push_back(uint32_t(h));
    weights.layer_sizes().push_back(uint32_t(spec.output_dim));
    const Vector<float>& p = network.parameters();
    if (normalizer_) {
      // The actors act on raw observations: the normalisation the network was trained with, folded in.
      weights.values() = normalizer_->FoldIntoFirstLayer(j, spec, std::span<const float>(p.data(), size_t(p.size())));
    } else {
      weights.values().assign(p.data(), p.data() + p.size());
    }
    params->agents().push_back(std::move(weights));
  }
}

void TeamLearner::Encode(checkpoint::Checkpoint* checkpoint) const {
  if (normalizer_) {
    std::lock_guard<std::mutex> lock(observed_mu_);
    for (int j = 0; j < int(team_.size()); ++j) {
      EncodeNormalizedAgent(j, team_[j], *normalizer_, *observed_, checkpoint->add_agents());
    }
  } else {
    for (int j = 0; j < int(team_.size()); ++j) EncodeAgent(j, team_[j], checkpoint->add_agents());
  }
  for (int j = 0; j < int(twin_team_.size()); ++j) EncodeAgent(j, twin_team_[j], checkpoint->add_twin_agents());
  checkpoint::RngState* rng = checkpoint->add_rng();
  rng->set_name(kSampleRngName);
  rng->set_state(EncodeRngState(sample_rng_.state()));
  rng = checkpoint->add_rng();
  rng->set_name(kUpdateRngName);
  rng->set_state(EncodeRngState(update_rng_.state()));
}

StatusOr<TeamLearner::State> TeamLearner::Decode(const checkpoint::Checkpoint& checkpoint,
                                                 const std::string& where) const {
  if (checkpoint.agents_size() != int(team_.size()) || checkpoint.twin_agents_size() != int(twin_team_.size())) {
    return FailedPreconditionError(where + ": " + std::to_string(checkpoint.agents_size()) + " agents and " +
                                   std::to_string(checkpoint.twin_agents_size()) + " twin agents, expected " +
                                   std::to_string(team_.size()) + " and " + std::to_string(twin_team_.size()));
  }
  std::map<std::string, Rng::State> rngs;
  for (const checkpoint::RngState& rng : checkpoint.rng()) {
    RQF_ASSIGN_OR_RETURN(rngs[rng.name()], DecodeRngState(rng.state()));
  }
  if (!rngs.count(kSampleRngName) || !rngs.count(kUpdateRngName)) {
    return DataLossError(where + ": an RNG state is missing");
  }
  // Decoded into copies, so that a bad agent leaves the team as it was.
  State state{.team = team_, .twin_team = twin_team_, .normalizer = normalizer_, .observed = std::nullopt,
              .sample_rng = rngs[kSampleRngName], .update_rng = rngs[kUpdateRngName]};
  if (observed_) {
    std::lock_guard<std::mutex> lock(observed_mu_);
    state.observed = observed_;
  }
  for (int j = 0; j < int(state.team.size()); ++j) {
    if (state.normalizer) {
      RQF_RETURN_IF_ERROR(
          DecodeNormalizedAgent(checkpoint.agents(j), &state.team[j], &*state.normalizer, &*state.observed)
              .Annotate(where));
    } else {
      RQF_RETURN_IF_ERROR(DecodeAgent(checkpoint.agents(j), &state.team[j]));
    }
  }
  for (int j = 0; j < int(state.twin_team.size()); ++j) {
    RQF_RETURN_IF_ERROR(DecodeAgent(checkpoint.twin_agents(j), &state.twin_team[j]));
  }
  return state;
}

void TeamLearner::SetState(State state) {
  team_ = std::move(state.team);
  twin_team_ = std::move(state.twin_team);
  normalizer_ = std::move(state.normalizer);
  {
    std::lock_guard<std::mutex> lock(observed_mu_);
    observed_ = std::move(state.observed);
  }
  sample_rng_.set_state(state.sample_rng);
  update_rng_.set_state(state.update_rng);
}

}  // namespace rqf
