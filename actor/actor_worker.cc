#include "actor/actor_worker.h"

#include "common/config/learning_specs.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <spdlog/spdlog.h>

#include "actor/ant_env.h"
#include "actor/ant_model.h"
#include "actor/vector_env.h"
#include "common/learning/basis.h"

namespace rqf {
namespace {

// Streams of the run seed (rqf::Rng::Derive) owned by the actors; the learner uses 1..3.
constexpr uint64_t kEnvStreamBase = 1000;
constexpr uint64_t kActStreamBase = 2000;

QFunctionalSpec SpecFromConfig(const config::RunConfig& config) {
  return QFunctionalSpecFromConfig(config, kObsDim, kActionDim);
}

// The wire's malfunction (control.idl) as the env's; nullopt for an unknown mode or bad sigma.
std::optional<MalfunctionSpec> FromWire(const Malfunction& wire) {
  switch (wire.mode()) {
    case kMalfunctionNone:
      return MalfunctionSpec::None();
    case kMalfunctionZeroAction:
      return MalfunctionSpec::ZeroAction();
    case kMalfunctionLockedJoint:
      return MalfunctionSpec::LockedJoint();
    case kMalfunctionActionNoise:
      if (!(wire.sigma() > 0.0f) || !std::isfinite(wire.sigma())) return std::nullopt;
      return MalfunctionSpec::Noisy(wire.sigma());
    case kMalfunctionInverted:
      return MalfunctionSpec::Inverted();
    default:
      return std::nullopt;
  }
}

}  // namespace

const char* TickOutcomeName(TickOutcome outcome) {
  switch (outcome) {
    case TickOutcome::kStepped:
      return "stepped";
    case TickOutcome::kWaitingForWeights:
      return "waiting_for_weights";
    case TickOutcome::kNoCredit:
      return "no_credit";
    case TickOutcome::kIdle:
      return "idle";
    case TickOutcome::kWaitingForPinnedVersion:
      return "waiting_for_pinned_version";
    case TickOutcome::kBackPressure:
      return "back_pressure";
    case TickOutcome::kStopped:
      return "stopped";
  }
  return "unknown";
}

std::string ActorWorkerOptions::Validate() const {
  if (run_id.empty()) return "run_id must not be empty";
  if (eval_index < 0) return "eval_index must be >= 0";
  if (weights_history < 1) return "weights_history must be >= 1";
  return "";
}

StatusOr<std::unique_ptr<ActorWorker>> ActorWorker::Create(const config::RunConfig& config,
                                                           ActorWorkerOptions options, ActorSink* sink) {
  if (const std::string error = options.Validate(); !error.empty()) {
    return InvalidArgumentError("actor options: " + error);
  }
  if (sink == nullptr) return InvalidArgumentError("actor: sink must not be null");
  if (options.role == ActorRole::kEval && options.eval_index >= config.actors().num_eval_actors()) {
    return InvalidArgumentError("actor options: eval_index " + std::to_string(options.eval_index) +
                                " >= actors.num_eval_actors " +
                                std::to_string(config.actors().num_eval_actors()));
  }
  const int num_envs = config.actors().envs_per_actor();
  if (num_envs < 1)
    return InvalidArgumentError("actors.envs_per_actor must be >= 1 (is the config resolved?)");
  if (config.actors().steps_per_batch() < 1)
    return InvalidArgumentError("actors.steps_per_batch must be >= 1");
  const QFunctionalSpec spec = SpecFromConfig(config);
  if (const std::string error = spec.Validate(); !error.empty())
    return InvalidArgumentError("network: " + error);
  const MaximizerSpec maximizer = MaximizerSpecFromConfig(config);
  if (const std::string error = maximizer.Validate(spec.basis); !error.empty()) {
    return InvalidArgumentError("action_maximizer: " + error);
  }
  std::shared_ptr<const AntModel> model = options.model;
  const Rng run_rng(config.run().seed());
  std::unique_ptr<VectorEnv> envs;
  try {
    if (!model) model = AntModel::Load(config.env().asset_dir());
    const uint64_t env_seed = run_rng.Derive(kEnvStreamBase + options.actor_id).Next();
    envs = std::make_unique<VectorEnv>(model, AntEnvConfigFromRunConfig(config, env_seed), num_envs);
  } catch (const std::exception& e) {
    return InvalidArgumentError(std::string("actor: the Ant environment: ") + e.what());
  }
  auto policy = std::make_unique<ActingPolicy>(kNumAgents, spec, maximizer);
  Rng rng = run_rng.Derive(kActStreamBase + options.actor_id);
  return std::unique_ptr<ActorWorker>(
      new ActorWorker(config, std::move(options), sink, std::move(envs), std::move(policy), rng));
}

ActorWorker::ActorWorker(const config::RunConfig& config, ActorWorkerOptions options, ActorSink* sink,
                         std::unique_ptr<VectorEnv> envs, std::unique_ptr<ActingPolicy> policy, Rng rng)
    : config_(config),
      options_(std::move(options)),
      sink_(sink),
      steps_per_batch_(config.actors().steps_per_batch()),
      gaussian_sigma_(config.exploration().gaussian_sigma()),
      num_envs_(envs->size()),
      envs_(std::move(envs)),
      policy_(std::move(policy)),
      rng_(rng),
      slots_(envs_->size()),
      observations_(kObsDim, kNumAgents * envs_->size()) {
  for (EnvSlot& slot : slots_) ResetBatch(slot);
}

ActorWorker::~ActorWorker() = default;

MalfunctionSpec ActorWorker::env_malfunction(int k, int agent) const {
  return envs_->env(k).malfunction(agent);
}

Status ActorWorker::OfferWeights(const Params& params) {
  auto reject = [&](std::string why) {
    std::lock_guard<std::mutex> lock(inbox_mu_);
    ++shared_stats_.weights_rejected;
    spdlog::warn("actor {}: weights version {} rejected: {}", options_.actor_id, params.version(), why);
    return FailedPreconditionError("weights rejected: " + why);
  };
  if (params.run_id() != options_.run_id) {
    return reject("run id '" + params.run_id() + "' is not this run's '" + options_.run_id + "'");
  }
  if (params.version() == 0) return reject("version 0 is not a published version");
  if (params.agents().size() != size_t(kNumAgents)) {
    return reject("expected " + std::to_string(kNumAgents) + " agents, got " +
                  std::to_string(params.agents().size()));
  }
  const MlpSpec net = SpecFromConfig(config_).network_spec();
  std::vector<uint32_t> sizes{uint32_t(net.input_dim)};
  for (int h : net.hidden_sizes) sizes.push_back(uint32_t(h));
  sizes.push_back(uint32_t(net.output_dim));
  for (size_t j = 0; j < params.agents().size(); ++j) {
    const AgentWeights& agent = params.agents()[j];
    if (agent.layer_sizes() != sizes) return reject("agent " + std::to_string(j) + " has other layer sizes");
    if (int64_t(agent.values().size()) != policy_->parameters_per_agent()) {
      return reject("agent " + std::to_string(j) + " has " + std::to_string(agent.values().size()) +
                    " parameters, expected " + std::to_string(policy_->parameters_per_agent()));
    }
    for (float v : agent.values()) {
      if (!std::isfinite(v)) return reject("agent " + std::to_string(j) + " has a non-finite parameter");
    }
  }
  {
    std::lock_guard<std::mutex> lock(inbox_mu_);
    // Eval: an older version the learner publishes again is taken when it is the one the round in force pins.
    const bool pinned_again = options_.role == ActorRole::kEval && params.version() < offered_version_ &&
                              params.version() == requested_pinned_version_;
    if (params.version() <= offered_version_ && !pinned_again) {
      ++shared_stats_.weights_rejected;
      return FailedPreconditionError("weights rejected: version " + std::to_string(params.version()) +
                                     " is not newer than " + std::to_string(offered_version_));
    }
    if (pinned_again) {
      ++shared_stats_.pinned_versions_received_again;
    } else {
      offered_version_ = params.version();
      shared_stats_.weights_version = params.version();
    }
    pending_weights_.push_back(params);
    ++shared_stats_.weights_applied;
  }
  inbox_cv_.notify_all();
  return Status::Ok();
}

Status ActorWorker::OfferControl(const Control& control) {
  auto reject = [&](std::string why) {
    std::lock_guard<std::mutex> lock(inbox_mu_);
    ++shared_stats_.controls_rejected;
    spdlog::warn("actor {}: control state rejected: {}", options_.actor_id, why);
    return FailedPreconditionError("control rejected: " + why);
  };
  if (control.run_id() != options_.run_id) {
    return reject("run id '" + control.run_id() + "' is not this run's '" + options_.run_id + "'");
  }
  if (control.config_hash() != options_.config_hash) return reject("another config hash");
  if (!(control.epsilon() >= 0.0f && control.epsilon() <= 1.0f)) {
    return reject("epsilon " + std::to_string(control.epsilon()) + " is not in [0, 1]");
  }
  for (const Malfunction& m : control.malfunctions()) {
    if (m.agent() >= uint32_t(kNumAgents)) return reject("malfunction of agent " + std::to_string(m.agent()));
    if (!FromWire(m)) return reject("malfunction mode " + std::to_string(int(m.mode())) + " or its sigma");
  }
  {
    std::lock_guard<std::mutex> lock(inbox_mu_);
    pending_control_ = control;
    requested_pinned_version_ = control.eval_request().round_id() != 0 ? control.eval_request().pinned_version() : 0;
  }
  inbox_cv_.notify_all();
  return Status::Ok();
}

void ActorWorker::OnNewLearner() {
  {
    std::lock_guard<std::mutex> lock(inbox_mu_);
    // What waits in the inbox came from the old learner.
    offered_version_ = 0;
    requested_pinned_version_ = 0;
    pending_weights_.clear();
    pending_control_.reset();
    new_learner_ = true;
    ++shared_stats_.learners_seen;
  }
  inbox_cv_.notify_all();
}

void ActorWorker::RequestWake() {
  {
    std::lock_guard<std::mutex> lock(inbox_mu_);
    wake_ = true;
  }
  inbox_cv_.notify_all();
}

ActorWorkerStats ActorWorker::stats() const {
  std::lock_guard<std::mutex> lock(inbox_mu_);
  return shared_stats_;
}

void ActorWorker::TakeInbox() {
  std::optional<Control> control;
  std::vector<Params> weights;
  bool new_learner = false;
  {
    std::lock_guard<std::mutex> lock(inbox_mu_);
    control.swap(pending_control_);
    weights.swap(pending_weights_);
    std::swap(new_learner, new_learner_);
  }
  if (new_learner) {
    rebase_credit_ = true;
    replace_weights_ = true;
    if (options_.role == ActorRole::kEval) {
      // The new learner's versions may reuse numbers of the old one's: hold none of the old weights, and
      // run its rounds (re-issued with the ids of its checkpoint) afresh.
      weights_.clear();
      eval_round_ = 0;
      eval_round_finished_ = false;
      for (EnvSlot& slot : slots_) slot.in_episode = false;
    }
    spdlog::info("actor {}: a new learner; weights versions and the insert credit start over",
                 options_.actor_id);
  }
  if (!weights.empty() && replace_weights_) {
    weights_.clear();
    replace_weights_ = false;
  }
  for (Params& p : weights) {
    const uint64_t version = p.version();
    weights_.emplace(version, std::move(p));
    stats_.weights_version = std::max(stats_.weights_version, version);
  }
  const size_t keep = options_.role == ActorRole::kEval ? size_t(options_.weights_history) : 1;
  // Eval: the version that the round in force pins stays, however many newer ones arrive during the round.
  uint64_t pinned = 0;
  if (options_.role == ActorRole::kEval) {
    const std::optional<Control>& in_force = control ? control : control_;
    if (in_force && in_force->eval_request().round_id() != 0) pinned = in_force->eval_request().pinned_version();
  }
  while (weights_.size() > keep) {
    auto oldest = weights_.begin();
    if (oldest->first == pinned) ++oldest;  // keep >= 1, so there is a second entry
    weights_.erase(oldest);
  }
  if (control) {
    std::array<MalfunctionSpec, kNumAgents> in_force{};
    for (const Malfunction& m : control->malfunctions()) in_force[m.agent()] = *FromWire(m);
    if (in_force != malfunctions_) {
      for (int j = 0; j < kNumAgents; ++j) {
        if (in_force[j] != malfunctions_[j]) {
          spdlog::info("actor {}: agent {} malfunction {} from its next episode on", options_.actor_id, j,
                       in_force[j].ToString());
        }
      }
      malfunctions_ = in_force;
    }
    control_ = std::move(control);
    if (rebase_credit_) {
      uint64_t received = 0;  // or counted lost: what the new learner counts this actor's credit against
      for (const InsertCredit& credit : control_->insert_credit()) {
        if (credit.actor_id() == options_.actor_id) received = credit.env_steps_received() + credit.env_steps_lost();
      }
      // Steps recorded but not sent yet (partial batches, the outbox) still count; the others the new
      // learner has, or has lost.
      uint64_t unsent = 0;
      for (const EnvSlot& slot : slots_) unsent += slot.batch.num_steps();
      for (const OutItem& item : outbox_) {
        if (const auto* batch = std::get_if<TransitionBatch>(&item)) unsent += batch->num_steps();
      }
      const uint64_t rebased = received + unsent;
      if (rebased != credit_used_) {
        spdlog::info("actor {}: {} env steps counted against the credit, rebased to {} for the new learner",
                     options_.actor_id, credit_used_, rebased);
      }
      credit_used_ = rebased;
      stats_.credit_steps_sent = received;
      rebase_credit_ = false;
    }
    if (control_->stop() && !stopped_) {
      stopped_ = true;
      spdlog::info("actor {}: the learner says stop", options_.actor_id);
    }
  }
}

bool ActorWorker::FlushOutbox() {
  while (!outbox_.empty()) {
    const OutItem& item = outbox_.front();
    if (auto* batch = std::get_if<TransitionBatch>(&outbox_.front())) {
      // Stamped when sent, not when queued: a rebase for a new learner renumbers what is still queued.
      batch->env_steps_before(stats_.credit_steps_sent);
      if (!sink_->Send(*batch)) {
        ++stats_.back_pressure_refusals;
        return false;
      }
      ++stats_.batches_sent;
      stats_.steps_sent += batch->num_steps();
      stats_.credit_steps_sent += batch->num_steps();
    } else {
      if (!SendEpisodeReport(std::get<ActorEpisode>(item), *sink_)) {
        ++stats_.back_pressure_refusals;
        return false;
      }
      ++stats_.episodes_reported;
    }
    outbox_.pop_front();
  }
  return true;
}

TickOutcome ActorWorker::Tick() {
  TakeInbox();
  TickOutcome outcome;
  if (stopped_) {
    outcome = TickOutcome::kStopped;
  } else if (!FlushOutbox()) {
    outcome = TickOutcome::kBackPressure;
  } else if (weights_.empty() || !control_) {
    outcome = TickOutcome::kWaitingForWeights;
  } else {
    outcome = options_.role == ActorRole::kTrain ? TickTrain() : TickEval();
  }
  std::lock_guard<std::mutex> lock(inbox_mu_);
  // The counters of the inbox are the shared copy's own; the rest comes from the acting thread.
  ActorWorkerStats merged = stats_;
  merged.weights_applied = shared_stats_.weights_applied;
  merged.weights_rejected = shared_stats_.weights_rejected;
  merged.pinned_versions_received_again = shared_stats_.pinned_versions_received_again;
  merged.controls_rejected = shared_stats_.controls_rejected;
  merged.weights_version = shared_stats_.weights_version;
  merged.learners_seen = shared_stats_.learners_seen;
  shared_stats_ = merged;
  return outcome;
}

void ActorWorker::Run(const std::atomic<bool>& cancel, std::chrono::microseconds idle_wait,
                      std::chrono::microseconds retry_wait) {
  while (!cancel.load(std::memory_order_relaxed)) {
    const TickOutcome outcome = Tick();
    if (outcome == TickOutcome::kStepped) continue;
    if (outcome == TickOutcome::kStopped) return;
    std::unique_lock<std::mutex> lock(inbox_mu_);
    if (outcome == TickOutcome::kBackPressure) {
      inbox_cv_.wait_for(lock, retry_wait, [&] { return wake_; });
    } else {
      inbox_cv_.wait_for(lock, idle_wait,
                         [&] { return wake_ || pending_control_ || !pending_weights_.empty(); });
    }
    wake_ = false;
  }
}

bool ActorWorker::UsePolicyVersion(uint64_t version) {
  if (stats_.acting_version == version) return true;
  const auto it = weights_.find(version);
  if (it == weights_.end()) return false;
  for (int j = 0; j < kNumAgents; ++j) {
    const auto& values = it->second.agents()[j].values();
    // Shapes were checked by OfferWeights, so this cannot fail.
    policy_->SetWeights(j, std::span<const float>(values.data(), values.size()));
  }
  stats_.acting_version = version;
  return true;
}

void ActorWorker::ResetBatch(EnvSlot& slot) const {
  TransitionBatch& b = slot.batch;
  b = TransitionBatch();
  b.run_id(options_.run_id);
  b.config_hash(options_.config_hash);
  b.actor_id(options_.actor_id);
  b.num_agents(kNumAgents);
  b.obs_dim(kObsDim);
  b.action_dim(kActionDim);
  b.num_steps(0);
  const size_t obs_values = size_t(steps_per_batch_) * kNumAgents * kObsDim;
  b.obs().reserve(obs_values);
  b.next_obs().reserve(obs_values);
  b.actions().reserve(size_t(steps_per_batch_) * kNumAgents * kActionDim);
}

void ActorWorker::QueueBatch(int k) {
  EnvSlot& slot = slots_[k];
  if (slot.batch.num_steps() == 0) return;
  slot.batch.sequence_number(next_sequence_++);
  outbox_.emplace_back(std::move(slot.batch));
  ResetBatch(slot);
}

void ActorWorker::BeginEpisode(int k) {
  AntEnv& env = envs_->env(k);
  bool any = false;
  for (int j = 0; j < kNumAgents; ++j) {
    if (env.malfunction(j) != malfunctions_[j]) env.SetMalfunction(j, malfunctions_[j]);
    any = any || malfunctions_[j].active();
  }
  env.Reset();
  EnvSlot& slot = slots_[k];
  slot.in_episode = true;
  slot.malfunction_in_force = any;
  slot.episode_return = 0;
  slot.length = 0;
  slot.flipped = false;
  slot.stable = slot.forward = slot.control_cost = slot.flip_penalty = 0;
  slot.trajectory_xy.clear();
}

int ActorWorker::StepEnvs(const std::vector<bool>& step, bool greedy, uint64_t version) {
  const int num_envs = envs_->size();
  for (int k = 0; k < num_envs; ++k) {
    const JointObservation& s = envs_->env(k).observations();
    for (int j = 0; j < kNumAgents; ++j) {
      for (int d = 0; d < kObsDim; ++d) observations_(d, k * kNumAgents + j) = s[j][d];
    }
  }
  if (greedy) {
    policy_->Greedy(observations_, rng_, &actions_);
  } else {
    ExplorationOptions exploration;
    exploration.epsilon = control_->epsilon();
    exploration.gaussian_sigma = gaussian_sigma_;
    policy_->Act(observations_, exploration, rng_, &actions_);
  }
  int stepped = 0;
  for (int k = 0; k < num_envs; ++k) {
    if (!step[k]) continue;
    AntEnv& env = envs_->env(k);
    JointAction action;
    for (int j = 0; j < kNumAgents; ++j) {
      for (int d = 0; d < kActionDim; ++d) action[j][d] = actions_(d, k * kNumAgents + j);
    }
    const JointObservation s = env.observations();  // the step overwrites the env's copy
    const StepResult result = env.Step(action);
    ++stepped;
    EnvSlot& slot = slots_[k];
    if (result.diverged) {
      ++stats_.diverged_steps;
      spdlog::warn("actor {}: env {} diverged at step {}; the step is dropped and the episode ends",
                   options_.actor_id, k, result.step);
    } else {
      slot.length = result.step;
      slot.episode_return += result.reward.total;
      slot.stable += result.reward.stable;
      // A flip step's reward is the flip penalty alone: its forward and control terms are not in the return.
      if (!result.upside_down) {
        slot.forward += result.reward.forward;
        slot.control_cost += result.reward.ctrl_cost;
      }
      slot.flip_penalty -= result.reward.flip;  // the env's flip term is negative
      slot.flipped = slot.flipped || result.upside_down;
      if (options_.role == ActorRole::kEval) {
        slot.trajectory_xy.push_back(float(result.torso_x));
        slot.trajectory_xy.push_back(float(result.torso_y));
      } else {
        RecordTransition(k, result, s, version);
      }
    }
    if (result.done()) FinishEpisode(k, version);
  }
  return stepped;
}

void ActorWorker::RecordTransition(int k, const StepResult& result, const JointObservation& s,
                                   uint64_t version) {
  EnvSlot& slot = slots_[k];
  TransitionBatch& b = slot.batch;
  if (b.num_steps() == 0) b.policy_version(version);
  // A batch carries one version: weights that changed mid-batch start a new batch.
  if (b.policy_version() != version) {
    QueueBatch(k);
    b.policy_version(version);
  }
  for (int j = 0; j < kNumAgents; ++j) {
    b.obs().insert(b.obs().end(), s[j].begin(), s[j].end());
    b.next_obs().insert(b.next_obs().end(), result.observations[j].begin(), result.observations[j].end());
    b.actions().insert(b.actions().end(), result.recorded_action[j].begin(), result.recorded_action[j].end());
  }
  b.team_reward().push_back(float(result.reward.total));
  b.terminal().push_back(result.terminal);
  b.truncated().push_back(result.truncated);
  b.num_steps(b.num_steps() + 1);
  ++stats_.env_steps;
  ++credit_used_;
  if (int(b.num_steps()) >= steps_per_batch_) QueueBatch(k);
}

void ActorWorker::FinishEpisode(int k, uint64_t version) {
  EnvSlot& slot = slots_[k];
  slot.in_episode = false;
  ++stats_.episodes_finished;
  ActorEpisode episode;
  episode.run_id = options_.run_id;
  episode.actor_id = options_.actor_id;
  episode.eval = options_.role == ActorRole::kEval;
  episode.policy_version = version;
  episode.eval_round_id = episode.eval ? slot.eval_round : 0;
  episode.episode_return = slot.episode_return;
  episode.length = slot.length;
  episode.flipped = slot.flipped;
  episode.malfunction_in_force = slot.malfunction_in_force;
  episode.stable = slot.stable;
  episode.forward = slot.forward;
  episode.control_cost = slot.control_cost;
  episode.flip_penalty = slot.flip_penalty;
  episode.trajectory_xy = std::move(slot.trajectory_xy);
  slot.trajectory_xy.clear();
  outbox_.emplace_back(std::move(episode));
}

TickOutcome ActorWorker::TickTrain() {
  const uint64_t version = weights_.rbegin()->first;
  UsePolicyVersion(version);
  const int num_envs = envs_->size();
  int64_t available = num_envs;
  if (control_->rate_limited()) {
    uint64_t allowed = 0;
    for (const InsertCredit& credit : control_->insert_credit()) {
      if (credit.actor_id() == options_.actor_id) allowed = credit.env_steps_allowed();
    }
    available = allowed > credit_used_ ? int64_t(std::min<uint64_t>(allowed - credit_used_, num_envs))
                    : 0;
  }
  if (available <= 0) {
    // The learner grants more only after it has these steps: hand over the partial batches.
    for (int k = 0; k < num_envs; ++k) QueueBatch(k);
    FlushOutbox();
    ++stats_.credit_pauses;
    return TickOutcome::kNoCredit;
  }
  std::vector<bool> step(num_envs, false);
  for (int k = 0; k < num_envs && available > 0; ++k, --available) {
    if (!slots_[k].in_episode) BeginEpisode(k);
    step[k] = true;
  }
  StepEnvs(step, /*greedy=*/false, version);
  FlushOutbox();
  return TickOutcome::kStepped;
}

TickOutcome ActorWorker::TickEval() {
  const EvalRequest& request = control_->eval_request();
  if (request.round_id() == 0) return TickOutcome::kIdle;
  const int num_envs = envs_->size();
  if (request.round_id() != eval_round_) {
    // A new round: this worker's share of its episodes; episodes of an older round are abandoned.
    const int workers = std::max(1, config_.actors().num_eval_actors());
    const int episodes = int(request.episodes());
    eval_round_ = request.round_id();
    eval_quota_ = episodes / workers + (options_.eval_index < episodes % workers ? 1 : 0);
    eval_started_ = 0;
    eval_round_finished_ = false;
    for (EnvSlot& slot : slots_) slot.in_episode = false;
    spdlog::debug("actor {}: eval round {} with version {}: {} of its {} episodes", options_.actor_id,
                  eval_round_, request.pinned_version(), eval_quota_, episodes);
  }
  if (eval_round_finished_) return TickOutcome::kIdle;
  const uint64_t pinned = request.pinned_version();
  if (!UsePolicyVersion(pinned)) {
    // An older version than those held (this actor joined after it, or let it go): the learner publishes it
    // again (LearnerEngine::TakeRepublication), and the round waits for it as for a newer one.
    if (!weights_.empty() && pinned < weights_.rbegin()->first && eval_waited_round_ != eval_round_) {
      eval_waited_round_ = eval_round_;
      ++stats_.eval_rounds_waited_for_older_version;
      spdlog::info("actor {}: eval round {} pins version {}, older than those it holds (oldest {}); it waits for "
                   "the learner to publish it again",
                   options_.actor_id, eval_round_, pinned, weights_.begin()->first);
    }
    return TickOutcome::kWaitingForPinnedVersion;
  }
  std::vector<bool> step(num_envs, false);
  bool any = false;
  for (int k = 0; k < num_envs; ++k) {
    if (!slots_[k].in_episode && eval_started_ < eval_quota_) {
      BeginEpisode(k);
      slots_[k].eval_round = eval_round_;
      ++eval_started_;
    }
    step[k] = slots_[k].in_episode;
    any = any || step[k];
  }
  if (!any) {
    eval_round_finished_ = true;
    ++stats_.eval_rounds_run;
    return TickOutcome::kIdle;
  }
  StepEnvs(step, /*greedy=*/true, pinned);
  FlushOutbox();
  return TickOutcome::kStepped;
}

AntEnvConfig AntEnvConfigFromRunConfig(const config::RunConfig& config, uint64_t seed) {
  AntEnvConfig env;
  env.ctrl_cost_weight = config.env().ctrl_cost_weight();
  env.stable_reward = config.env().stable_reward();
  env.flip_penalty = -config.env().flip_penalty();  // the config gives its size, the env its sign
  env.max_episode_steps = config.env().episode_steps();
  env.frame_skip = config.env().frame_skip();
  env.reset_noise_scale = config.env().reset_noise();
  env.seed = seed;
  return env;
}

}  // namespace rqf
