#include "learner/learner_engine.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <set>
#include <utility>

#include <spdlog/spdlog.h>

#include "common/atomic_file.h"
#include "common/blas_threads.h"
#include "common/config/config_hash.h"
#include "common/process/json_line.h"
#include "learner/learner_checkpoint.h"
#include "learner/replay_snapshot.h"

namespace rqf {
namespace {

RateLimiterOptions LimiterFromConfig(const config::LearnerConfig& learner) {
  RateLimiterOptions limiter;
  limiter.env_steps_per_update = learner.env_steps_per_update();
  limiter.warmup_env_steps = learner.warmup_env_steps();
  // The config's tolerance is in env steps; the limiter's slack is in updates (rounded up).
  limiter.slack_updates = (learner.rate_limiter_tolerance_env_steps() + learner.env_steps_per_update() - 1) /
                          learner.env_steps_per_update();
  limiter.asynchronous = learner.asynchronous();
  return limiter;
}

uint8_t WireMalfunctionMode(config::MalfunctionConfig::Mode mode) {
  switch (mode) {
    case config::MalfunctionConfig::ZERO_ACTION:
      return kMalfunctionZeroAction;
    case config::MalfunctionConfig::LOCKED_JOINT:
      return kMalfunctionLockedJoint;
    case config::MalfunctionConfig::NOISY:
      return kMalfunctionActionNoise;
    case config::MalfunctionConfig::INVERTED:
      return kMalfunctionInverted;
  }
  return kMalfunctionNone;
}

}  // namespace

std::string LearnerEngineOptions::Validate() const {
  if (run_id.empty()) return "run_id must not be empty";
  if (shape.num_agents < 1 || shape.observation_dim < 1 || shape.action_dim < 1)
    return "shape must be positive";
  if (update_threads < 1) return "update_threads must be >= 1";
  if (stats_every_updates < 1) return "stats_every_updates must be >= 1";
  if (keep_checkpoints < 1) return "keep_checkpoints must be >= 1";
  if (wait_for_train_actors < 0) return "wait_for_train_actors must be >= 0";
  return "";
}

StatusOr<std::unique_ptr<LearnerEngine>> LearnerEngine::Create(const config::RunConfig& config,
                                                               LearnerEngineOptions options) {
  if (const std::string error = options.Validate(); !error.empty()) {
    return InvalidArgumentError("learner options: " + error);
  }
  if (const std::string error = TeamLearner::CheckConfig(config, options.shape); !error.empty()) {
    return InvalidArgumentError(error);
  }
  if (config.learner().replay_capacity() < 1 || config.learner().batch_size() < 1 ||
      config.learner().env_steps_per_update() < 1 || config.learner().publish_every_updates() < 1) {
    return InvalidArgumentError(
        "learner: replay_capacity, batch_size, env_steps_per_update and "
        "publish_every_updates must be >= 1 (is the config resolved?)");
  }
  auto schedule = ExperimentSchedule::Create(config, options.shape.num_agents);
  if (!schedule.ok()) return schedule.status();
  std::unique_ptr<MalfunctionWatch> watch;
  if (config.detection().enabled()) {
    RQF_ASSIGN_OR_RETURN(watch, MalfunctionWatch::Create(config.detection(), options.shape));
  }
  std::unique_ptr<LearnerEngine> engine(
      new LearnerEngine(config, std::move(options), std::move(schedule).value()));
  engine->watch_ = std::move(watch);
  if (!engine->options_.run_dir.empty()) {
    std::vector<std::string> reasons;
    for (int r = 0; r < kNumRejectReasons; ++r) reasons.push_back(RejectReasonName(RejectReason(r)));
    auto metrics = LearnerMetrics::Open(engine->options_.run_dir, engine->options_.shape.num_agents, reasons);
    if (!metrics.ok()) return metrics.status();
    engine->metrics_.emplace(std::move(metrics).value());
    if (engine->watch_) RQF_RETURN_IF_ERROR(engine->metrics_->OpenDetections());
  }
  {
    std::lock_guard<std::mutex> lock(engine->mu_);
    engine->AdvanceLocked();  // events at episode 0
  }
  if (const std::string pinned = BlasKernelPinnedWarning(); !pinned.empty()) spdlog::warn("learner: {}", pinned);
  spdlog::info("learner: {} with {} agents, {} parameters each, replay {} ({:.1f} MB), config hash {}",
               config::LearnerConfig::Algorithm_Name(engine->algorithm_), engine->team().size(),
               engine->team()[0].prediction.network().num_parameters(), engine->replay_.capacity(),
               engine->replay_.memory_bytes() / 1e6, ConfigHashHex(engine->config_hash_));
  return engine;
}

LearnerEngine::LearnerEngine(const config::RunConfig& config, LearnerEngineOptions options,
                             ExperimentSchedule schedule)
    : config_(config),
      options_(std::move(options)),
      config_hash_(ConfigHash(config)),
      algorithm_(config.learner().algorithm()),
      pool_(options_.update_threads > 1 ? std::make_unique<ThreadPool>(options_.update_threads) : nullptr),
      validator_(SampleExpectations{.run_id = options_.run_id,
                                    .config_hash = config_hash_,
                                    .shape = options_.shape,
                                    .transport = options_.transport}),
      replay_(config.learner().replay_capacity(), options_.shape),
      limiter_(LimiterFromConfig(config.learner())),
      epsilon_(config.exploration()),
      team_learner_(config, options_.shape, pool_.get()),
      schedule_(std::move(schedule)),
      update_graph_(RelationalGraph::Identity(options_.shape.num_agents)),
      eval_(config.evaluation().every_episodes(), config.evaluation().episodes_per_round(),
            config.evaluation().trajectories_to_keep(), config.evaluation().final_test_episodes()) {
  std::lock_guard<std::mutex> lock(mu_);
  RefreshUpdateGraphLocked();
  actors_joined_ = options_.wait_for_train_actors <= 0;
}

LearnerEngine::~LearnerEngine() {
  Status status = FlushMetrics();
  if (!status.ok()) spdlog::error("learner: {}", status.ToString());
}

void LearnerEngine::RefreshUpdateGraphLocked() {
  update_graph_ = algorithm_ == config::LearnerConfig::SUM
                      ? RelationalGraph::Identity(options_.shape.num_agents)
                      : schedule_.graph();
  applied_rules_.assign(size_t(options_.shape.num_agents), AppliedActionRule{});
  using MalfunctionedAgent = config::LearnerConfig::MalfunctionedAgent;
  const auto target = config_.learner().malfunctioned_agent_target();
  if (target != MalfunctionedAgent::APPLIED && target != MalfunctionedAgent::APPLIED_ALL) return;
  const bool every_transition = target == MalfunctionedAgent::APPLIED_ALL;
  // A LOCKED_JOINT agent is held from the first refresh that sees it (kept across refreshes while in force).
  for (auto it = locked_since_.begin(); it != locked_since_.end();) {
    auto in_force = schedule_.malfunctions().find(it->first);
    const bool locked = in_force != schedule_.malfunctions().end() &&
                        in_force->second.mode() == config::MalfunctionConfig::LOCKED_JOINT;
    it = locked ? std::next(it) : locked_since_.erase(it);
  }
  for (const auto& [agent, malfunction] : schedule_.malfunctions()) {
    if (agent < 0 || agent >= options_.shape.num_agents) continue;
    if (malfunction.mode() == config::MalfunctionConfig::ZERO_ACTION) {
      zero_action_agents_.insert(agent);
      if (every_transition) applied_rules_[size_t(agent)] = {.on = true, .zero_recorded_action = false, .from_index = 0};
    } else if (malfunction.mode() == config::MalfunctionConfig::LOCKED_JOINT) {
      const int64_t since = locked_since_.try_emplace(agent, replay_.inserted()).first->second;
      applied_rules_[size_t(agent)] = {.on = true, .zero_recorded_action = false,
                                       .from_index = every_transition ? 0 : since};
    }
  }
  // Zeroed transitions are the ones the data show, whatever the mode in force now (a detected agent's is unknown).
  for (int agent : zero_action_agents_) {
    AppliedActionRule& rule = applied_rules_[size_t(agent)];
    if (!rule.on) rule = {.on = true, .zero_recorded_action = true, .from_index = 0};
  }
}

void LearnerEngine::ReportMetricsError(const Status& status) const {
  if (status.ok()) return;
  spdlog::error("learner: metrics: {}", status.ToString());
  if (IsDiskFull(status)) disk_full_.store(true);
}

std::optional<RejectReason> LearnerEngine::Ingest(const TransitionBatch& batch) {
  if (auto reason = validator_.Check(batch)) return reason;
  if (watch_) watch_->Observe(batch);
  const ReplayShape& shape = options_.shape;
  const int64_t obs_block = int64_t(shape.num_agents) * shape.observation_dim;
  const int64_t action_block = int64_t(shape.num_agents) * shape.action_dim;
  const int64_t steps = batch.num_steps();
  // Step t of the batch is, per field, one contiguous (dim x num_agents) column-major block.
  auto insert = [&](int64_t t) {
    using ConstMap = Eigen::Map<const Matrix<float>>;
    team_learner_.Observe(ConstMap(batch.obs().data() + t * obs_block, shape.observation_dim, shape.num_agents));
    episode_chains_.Insert(
        &replay_, batch.actor_id(),
        ConstMap(batch.obs().data() + t * obs_block, shape.observation_dim, shape.num_agents),
        ConstMap(batch.actions().data() + t * action_block, shape.action_dim, shape.num_agents),
        batch.team_reward()[t], batch.terminal()[t], batch.truncated()[t],
        ConstMap(batch.next_obs().data() + t * obs_block, shape.observation_dim, shape.num_agents));
  };
  if (config_.learner().lockstep()) {
    std::lock_guard<std::mutex> update_lock(update_mu_);
    for (int64_t t = 0; t < steps; ++t) {
      insert(t);
      limiter_.OnInserted(1);
      while (limiter_.PendingUpdates() > 0) RunOneUpdateLocked();
    }
  } else {
    for (int64_t t = 0; t < steps; ++t) insert(t);
    limiter_.OnInserted(steps);
  }
  // Each agent's mean square action over the batch, into its recent average (weight of the batch: its steps).
  std::vector<double> batch_square(size_t(shape.num_agents), 0.0);
  for (int64_t t = 0; t < steps; ++t) {
    for (int j = 0; j < shape.num_agents; ++j) {
      for (int k = 0; k < shape.action_dim; ++k) {
        const double a = batch.actions()[size_t(t * action_block + j * shape.action_dim + k)];
        batch_square[size_t(j)] += a * a / double(steps * shape.action_dim);
      }
    }
  }
  std::lock_guard<std::mutex> lock(mu_);
  if (recent_action_square_.empty()) {
    if (steps > 0) recent_action_square_ = batch_square;
  } else {
    const double keep = std::pow(1.0 - 1.0 / kRecentActionSpan, double(steps));
    for (size_t j = 0; j < batch_square.size(); ++j) {
      recent_action_square_[j] = keep * recent_action_square_[j] + (1.0 - keep) * batch_square[j];
    }
  }
  if (batch.policy_version() <= published_version_) {
    window_.policy_lag += double(published_version_ - batch.policy_version());
    ++window_.lag_batches;
  }
  return std::nullopt;
}

bool LearnerEngine::OnEpisode(const EpisodeReport& report) {
  const std::string problem = CheckEpisodeReport(report, options_.run_id);
  std::lock_guard<std::mutex> lock(mu_);
  ++episode_reports_;
  if (!problem.empty()) {
    ++episodes_rejected_[problem];
    int64_t suppressed = 0;
    if (episode_log_throttle_.ShouldLog(problem, &suppressed)) {
      spdlog::warn("learner: rejected an episode report of actor {}: {} ({} more since the last report)",
                   report.actor_id(), problem, suppressed);
    }
    return false;
  }
  if (report.role() == kRoleEval) {
    EvalEpisode episode;
    episode.round_id = report.eval_round_id();
    episode.policy_version = report.policy_version();
    episode.episode_return = report.episode_return();
    episode.length = report.length();
    episode.flipped = report.flipped();
    episode.trajectory_xy = &report.trajectory_xy();
    bool counted = false;
    auto result = eval_.AddEpisode(episode, &counted);
    if (!counted) return false;
    round_progress_at_ = std::chrono::steady_clock::now();
    republish_hold_ = false;  // its eval actor has the version published again
    if (result) {
      spdlog::info(
          "learner: evaluation round {}{}: mean return {:.2f} +- {:.2f} (95% CI, t), stable {:.2f}, "
          "version {}",
          result->request.round_id, result->request.final_test ? " (final test)" : "", result->mean_return,
          result->ci95, result->stable_fraction, result->request.pinned_version);
      if (metrics_) ReportMetricsError(metrics_->AppendEval(*result));
      if (result->request.final_test && global_episodes_ >= config_.total_training_episodes() &&
          end_test_queued_ && !eval_.final_test_pending()) {
        end_test_done_ = true;
      }
      last_eval_ = std::move(result);
      AdvanceLocked();
    }
    return true;
  }
  // A training episode.
  ++global_episodes_;
  if (watch_) {
    if (auto graph_switch = watch_->OnEpisode(global_episodes_, report.episode_return())) {
      ApplyDetectionLocked(*graph_switch);
    }
  }
  if (metrics_) {
    TrainEpisodeRow row;
    row.global_episode = global_episodes_;
    row.actor = report.actor_id();
    row.episode_return = report.episode_return();
    row.length = report.length();
    row.flipped = report.flipped();
    row.r_stable = report.reward_terms().stable();
    row.r_forward = report.reward_terms().forward();
    row.r_control = report.reward_terms().control();
    row.r_flip_penalty = report.reward_terms().flip_penalty();
    row.epsilon = epsilon_.At(global_episodes_ - 1);
    row.policy_version = report.policy_version();
    row.malfunction = report.malfunction_in_force();
    row.phase = schedule_.phase();
    ReportMetricsError(metrics_->AppendTrain(row));
  }
  // A periodic round due at the very end is left to the end-of-training test when there is one.
  const int64_t last_periodic =
      config_.total_training_episodes() - (config_.evaluation().final_test_episodes() > 0 ? 1 : 0);
  if (global_episodes_ <= last_periodic) {
    const uint64_t version = EvalPinVersionLocked();  // a periodic round measures the policy where it fell due
    eval_.OnTrainingEpisodes(global_episodes_, version, WeightsEpisodeLocked(version));
  }
  AdvanceLocked();
  return true;
}

void LearnerEngine::ApplyDetectionLocked(const MalfunctionWatch::GraphSwitch& graph_switch) {
  const Detection& d = graph_switch.detection;
  DetectionRow row;
  row.global_episode = d.episode;
  row.alarm_episode = d.alarm_episode;
  row.agent = d.agent;
  row.statistic = d.statistic;
  row.evidence = d.evidence;
  row.runner_up = d.runner_up;
  row.by_evidence = d.by_evidence;
  row.graph_applied = graph_switch.graph_name;
  for (const auto& [agent, malfunction] : schedule_.malfunctions()) {
    const std::string sep = row.true_agent.empty() ? "" : ";";
    row.true_agent += sep + std::to_string(agent);
    row.true_mode += sep + config::MalfunctionConfig::Mode_Name(malfunction.mode());
  }
  spdlog::warn("learner: episode {}: the detector names agent {} (alarm at episode {}, {}; evidence {:.2f}, next "
               "{:.2f}); applying graph {}{}",
               d.episode, d.agent, d.alarm_episode,
               d.by_evidence ? "by its evidence" : fmt::format("return statistic {:.1f}", d.statistic), d.evidence,
               d.runner_up, graph_switch.graph_name,
               row.true_agent.empty() ? " (no malfunction is scheduled)"
                                      : " (scheduled: agent " + row.true_agent + " " + row.true_mode + ")");
  schedule_.ReplaceGraph(graph_switch.graph);
  ++detections_;
  last_detected_agent_ = d.agent;
  if (d.agent >= 0 && d.agent < options_.shape.num_agents) zero_action_agents_.insert(d.agent);
  RefreshUpdateGraphLocked();
  if (metrics_) ReportMetricsError(metrics_->AppendDetection(row));
}

CommandReply LearnerEngine::ApplyCommand(const OperatorCommand& command) {
  CommandReply reply;
  reply.run_id(options_.run_id);
  reply.command_id(command.command_id());
  StatusOr<OperatorRequest> request = ParseOperatorCommand(command, options_.run_id, options_.shape.num_agents);
  std::optional<std::string> first_message;  // of the first reply to this command id, if it was applied before
  if (request.ok()) {
    std::lock_guard<std::mutex> lock(mu_);
    if (const CommandLedger::Entry* first = commands_.Find(command.command_id())) {
      if (first->request == request->Describe()) {
        first_message = first->reply.message();
      } else {
        // The same id for another command is an operator's mistake, not a retransmission: applying nothing
        // while answering "duplicate" would leave, say, a paused run paused after a "resume".
        request = InvalidArgumentError(fmt::format(
            "command id '{}' was already used for another command ('{}'); '{}' is not applied: give it a new id",
            command.command_id(), first->request, request->Describe()));
      }
    } else if (request->kind == OperatorRequest::Kind::kRepair &&
               !schedule_.malfunctions().contains(request->malfunction.agent())) {
      request = InvalidArgumentError(fmt::format("agent {} is not broken (no malfunction in force): nothing to repair",
                                                 request->malfunction.agent()));
    }
  }
  // A checkpoint is written before mu_ is taken: WriteCheckpoint takes the update lock, which comes first.
  StatusOr<std::filesystem::path> checkpoint = FailedPreconditionError("no checkpoint was asked for");
  if (request.ok() && !first_message && request->kind == OperatorRequest::Kind::kCheckpoint) {
    checkpoint = options_.run_dir.empty()
                     ? StatusOr<std::filesystem::path>(FailedPreconditionError("the learner has no run directory"))
                     : WriteCheckpoint();
  }

  std::lock_guard<std::mutex> lock(mu_);
  if (!request.ok()) {
    reply.result(kReplyRejected);
    reply.message(request.status().message());
  } else if (first_message) {
    reply.result(kReplyDuplicate);
    reply.message(*first_message);
  } else if (request->kind == OperatorRequest::Kind::kCheckpoint) {
    reply.result(checkpoint.ok() ? kReplyApplied : kReplyFailed);
    reply.message(checkpoint.ok() ? "checkpoint " + checkpoint->string()
                                  : "checkpoint failed: " + checkpoint.status().ToString());
  } else {
    reply.result(kReplyApplied);
    reply.message(ApplyRequestLocked(*request));
  }
  reply.status_json(StatusJsonLocked());
  // A rejected command changed nothing, so there is nothing to protect from a repeat.
  if (reply.result() == kReplyApplied || reply.result() == kReplyFailed) commands_.Remember(reply, request->Describe());

  const char* result = ReplyResultName(reply.result());
  const std::string text = fmt::format("learner: episode {}: operator '{}' command {} ({}) {}: {}", global_episodes_,
                                       command.operator_name(), command.command_id(), CommandKindName(command.kind()),
                                       result, reply.message());
  if (reply.result() == kReplyRejected || reply.result() == kReplyFailed) {
    spdlog::error(text);
  } else if (command.kind() == kCommandStatus || reply.result() == kReplyDuplicate) {
    spdlog::info(text);
  } else {
    spdlog::warn(text);  // the run changes course: as visible as a detection
  }
  if (metrics_) {
    EventRow row;
    row.global_episode = global_episodes_;
    row.env_steps = env_steps_base_ + limiter_.inserted();
    row.updates = TotalUpdatesLocked();
    row.command_id = command.command_id();
    row.operator_name = command.operator_name();
    row.kind = std::string(CommandKindName(command.kind()));
    row.request = request.ok() ? request->Describe() : "";
    row.result = result;
    row.message = reply.message();
    ReportMetricsError(metrics_->AppendEvent(row));
  }
  return reply;
}

std::string LearnerEngine::ApplyRequestLocked(const OperatorRequest& request) {
  switch (request.kind) {
    case OperatorRequest::Kind::kStatus:
      return "status";
    case OperatorRequest::Kind::kMalfunction:
    case OperatorRequest::Kind::kRepair:
      schedule_.ChangeMalfunction(request.malfunction);
      // A repaired leg may break again, and the detector may name it again.
      if (request.kind == OperatorRequest::Kind::kRepair && watch_) watch_->Readmit(request.malfunction.agent());
      RefreshUpdateGraphLocked();
      ActivateEvalLocked();
      return request.Describe() + fmt::format(" (phase {} begins; actors apply it from their next episode)",
                                              schedule_.phase());
    case OperatorRequest::Kind::kGraph: {
      schedule_.ReplaceGraph(*request.graph);
      RefreshUpdateGraphLocked();
      std::string text = request.Describe() + ": " + request.graph->ToString();
      if (algorithm_ == config::LearnerConfig::SUM) text += " (SUM's update keeps the identity graph)";
      return text;
    }
    case OperatorRequest::Kind::kPause:
      operator_paused_ = true;
      return "pause: the train actors get no insert credit until resume";
    case OperatorRequest::Kind::kResume: {
      const bool was = operator_paused_;
      operator_paused_ = false;
      return was ? "resume: the train actors get insert credit again" : "resume: the run was not paused";
    }
    case OperatorRequest::Kind::kStop:
      return "stop: the learner stops the run (a final checkpoint; resumable)";
    case OperatorRequest::Kind::kCheckpoint:
      break;  // ApplyCommand writes it
  }
  return request.Describe();
}

std::string LearnerEngine::StatusJson() const {
  std::lock_guard<std::mutex> lock(mu_);
  return StatusJsonLocked();
}

std::string LearnerEngine::StatusJsonLocked() const {
  const bool done = DoneLocked();
  const char* control_phase = done ? "done"
                              : TotalUpdatesLocked() == 0 && limiter_.inserted() < config_.learner().warmup_env_steps()
                                  ? "warmup"
                                  : "training";
  std::string edges = "[";
  for (const RelationalEdge& edge : update_graph_.edges()) {
    edges += fmt::format("{}[{},{},{:g}]", edges.size() > 1 ? "," : "", edge.from, edge.to, edge.weight);
  }
  edges += "]";
  std::string team_weights = "[";
  for (double c : update_graph_.team_weights()) team_weights += fmt::format("{}{:g}", team_weights.size() > 1 ? "," : "", c);
  team_weights += "]";
  std::string malfunctions = "[";
  for (const auto& [agent, m] : schedule_.malfunctions()) {
    JsonLine entry;
    entry.Add("agent", agent).Add("mode", config::MalfunctionConfig::Mode_Name(m.mode()));
    if (m.mode() == config::MalfunctionConfig::NOISY) entry.Add("sigma", m.sigma());
    malfunctions += (malfunctions.size() > 1 ? "," : "") + entry.str();
  }
  malfunctions += "]";
  std::string action_rms = "[";
  for (double square : recent_action_square_) {
    action_rms += fmt::format("{}{:.4g}", action_rms.size() > 1 ? "," : "", std::sqrt(square));
  }
  action_rms += "]";
  JsonLine detection;
  detection.Add("enabled", watch_ != nullptr).Add("detections", detections_);
  if (last_detected_agent_ >= 0) {
    detection.Add("last_agent", last_detected_agent_);
  } else {
    detection.Raw("last_agent", "null");
  }
  JsonLine json;
  json.Add("run_id", options_.run_id)
      .Add("algorithm", config::LearnerConfig::Algorithm_Name(algorithm_))
      .Add("control_phase", control_phase)
      .Add("phase", schedule_.phase())
      .Add("global_episodes", global_episodes_)
      .Add("total_training_episodes", config_.total_training_episodes())
      .Add("env_steps", env_steps_base_ + limiter_.inserted())
      .Add("updates", TotalUpdatesLocked())
      .Add("replay_size", int64_t(replay_.size()))
      // Replayed steps linked to their episode's previous step (n-step returns): about 99% of all with
      // 100-step episodes; far fewer would mean the links are not found.
      .Add("replay_linked_steps", episode_chains_.linked())
      .Add("epsilon", epsilon_.At(global_episodes_))
      .Add("weights_version", published_version_)
      .Add("operator_paused", operator_paused_)
      .Add("waiting_for_train_actors",
           actors_joined_ ? 0 : options_.wait_for_train_actors - int(train_actors_joined_.size()))
      .Add("final_test_pending", eval_.final_test_pending())
      .Raw("graph", JsonLine().Raw("edges", edges).Raw("team_weights", team_weights).str())
      .Raw("malfunctions", malfunctions)
      .Raw("recent_action_rms", action_rms)
      .Raw("detection", detection.str());
  if (last_eval_) {
    json.Raw("last_eval", JsonLine()
                              .Add("round", last_eval_->request.round_id)
                              .Add("global_episode", last_eval_->request.global_episode)
                              .Add("final_test", last_eval_->request.final_test)
                              .Add("mean_return", last_eval_->mean_return)
                              .Add("ci95", last_eval_->ci95)
                              .str());
  } else {
    json.Raw("last_eval", "null");
  }
  return json.str();
}

void LearnerEngine::AdvanceLocked() {
  const bool tests = config_.evaluation().final_test_episodes() > 0;
  while (schedule_.NextEventDue(global_episodes_)) {
    const int event = schedule_.next_event();
    const bool ends_phase =
        schedule_.NextEventChangesMalfunctions() && schedule_.NextEvent().at_episode() > 0;
    if (tests && ends_phase) {
      if (final_test_for_event_ != event) {
        final_test_for_event_ = event;
        eval_.QueueFinalTest(global_episodes_, schedule_.phase());
        policy_phase_queued_ = schedule_.phase();  // its policy file is written once the test is pinned
        spdlog::info("learner: end of phase {} at episode {}: final test before schedule event {}",
                     schedule_.phase(), global_episodes_, event);
        break;
      }
      if (eval_.final_test_pending()) break;
    }
    schedule_.ApplyNextEvent();
    RefreshUpdateGraphLocked();
  }
  if (global_episodes_ >= config_.total_training_episodes() && !end_test_queued_ &&
      !schedule_.NextEventDue(global_episodes_)) {
    end_test_queued_ = true;
    if (!tests || !eval_.QueueFinalTest(global_episodes_, schedule_.phase())) end_test_done_ = true;
    spdlog::info("learner: {} training episodes reached{}", global_episodes_,
                 end_test_done_ ? "" : "; final test before stopping");
  }
  ActivateEvalLocked();
}

uint64_t LearnerEngine::EvalPinVersionLocked() const {
  const auto now = std::chrono::steady_clock::now();
  uint64_t pin = 0;
  for (const auto& [id, held] : eval_actor_versions_) {
    if (held.version == 0 || now - held.heard > kEvalActorHeardWindow) continue;
    pin = pin == 0 ? held.version : std::min(pin, held.version);
  }
  // A heartbeat's version is up to a second old: with versions published faster than that, the eval actor
  // may have let it go (it keeps its last 16) before the round reaches it. Only a recent one is pinned, and only
  // one this learner published itself and still holds (a round keeps its version to the end, and the learner
  // publishes it again when an eval actor lost it): not the version a learner resumed with, nor one an eval actor
  // still reports from the learner before the resume. None held (before the first publication): 0, wait.
  if (pin != 0 && pin <= published_version_ && published_version_ - pin <= kEvalPinSlack &&
      recent_weights_.count(pin) > 0) {
    return pin;
  }
  return recent_weights_.empty() ? 0 : recent_weights_.rbegin()->first;
}

int64_t LearnerEngine::WeightsEpisodeLocked(uint64_t version) const {
  const auto it = version_episodes_.find(version);
  return it == version_episodes_.end() ? -1 : it->second;
}

void LearnerEngine::ActivateEvalLocked() {
  const uint64_t version = EvalPinVersionLocked();
  if (eval_.Activate(version, schedule_.phase(), WeightsEpisodeLocked(version))) {
    // A round that waited in the queue: its version may be gone from rqf/params and from what the eval actors
    // keep, so it is published again (kEvalPinSlack: where a version an eval actor reported stops being pinned).
    const uint64_t pinned = eval_.active()->pinned_version;
    if (published_version_ > pinned + kEvalPinSlack) republish_version_ = pinned;
  }
  TrackEvalRoundsLocked();
  NotePhasePolicyLocked();
}

void LearnerEngine::TrackEvalRoundsLocked() {
  const std::vector<uint64_t> pinned = eval_.PinnedVersions();
  for (auto it = pinned_weights_.begin(); it != pinned_weights_.end();) {
    if (std::find(pinned.begin(), pinned.end(), it->first) == pinned.end()) {
      it = pinned_weights_.erase(it);
    } else {
      ++it;
    }
  }
  for (const uint64_t version : pinned) {
    if (pinned_weights_.count(version) > 0) continue;
    if (const auto it = recent_weights_.find(version); it != recent_weights_.end()) {
      pinned_weights_.emplace(version, it->second);
    }
  }
  for (const MissedEvalRound& missed : eval_.TakeMissed()) {
    ++eval_rounds_missed_;
    if (metrics_) ReportMetricsError(metrics_->AppendMissedEval(missed));
  }
}

std::optional<Params> LearnerEngine::TakeRepublication() {
  std::lock_guard<std::mutex> lock(mu_);
  if (republish_version_ == 0) return std::nullopt;
  const uint64_t version = std::exchange(republish_version_, 0);
  const auto it = pinned_weights_.find(version);
  if (it == pinned_weights_.end()) {
    spdlog::warn("learner: weights version {} is not kept; it cannot be published again", version);
    return std::nullopt;
  }
  republished_at_ = std::chrono::steady_clock::now();
  republish_hold_ = true;
  ++weights_republished_;
  spdlog::info("learner: weights version {} published again for evaluation round {}", version,
               eval_.active() ? eval_.active()->round_id : 0);
  return it->second;
}

void LearnerEngine::NotePhasePolicyLocked() {
  const auto& active = eval_.active();
  if (!active || !active->final_test || active->phase != policy_phase_queued_ || active->round_id == policy_round_)
    return;
  policy_round_ = active->round_id;
  phase_policy_version_ = active->pinned_version;
  const auto it = pinned_weights_.find(active->pinned_version);
  phase_policy_weights_.reset();
  if (it != pinned_weights_.end()) phase_policy_weights_ = it->second;
  phase_policy_due_ = active->phase;
}

void LearnerEngine::OnEvalActorVersion(uint32_t actor_id, uint64_t version,
                                       std::chrono::steady_clock::time_point now) {
  std::lock_guard<std::mutex> lock(mu_);
  eval_actor_versions_[actor_id] = {version, now};
}

bool LearnerEngine::TrainingFrozenLocked() const {
  return !actors_joined_ || operator_paused_ || eval_.final_test_pending() ||
         global_episodes_ >= config_.total_training_episodes();
}

bool LearnerEngine::DoneLocked() const { return end_test_done_ && eval_.idle(); }

void LearnerEngine::RunOneUpdateLocked() {
  RelationalGraph graph = RelationalGraph::Identity(options_.shape.num_agents);
  std::vector<AppliedActionRule> applied;
  {
    std::lock_guard<std::mutex> lock(mu_);
    graph = update_graph_;
    applied = applied_rules_;
  }
  UpdateDiagnostics diagnostics = team_learner_.Update(replay_, graph, applied);
  limiter_.OnUpdated();
  if (!std::isfinite(diagnostics.loss)) {
    spdlog::error("learner: update {} gave a non-finite loss", limiter_.updates());
  }
  std::lock_guard<std::mutex> lock(mu_);
  ++window_.updates;
  window_.loss += diagnostics.loss;
  window_.mean_q += diagnostics.mean_q;
  window_.mean_abs_td += diagnostics.mean_abs_td;
  window_.gradient_norm += diagnostics.gradient_norm;
  for (auto [sum, value] : {std::pair{&window_.agent_q, &diagnostics.agent_mean_q},
                             std::pair{&window_.agent_target_max, &diagnostics.agent_mean_target_max},
                             std::pair{&window_.agent_greedy_square, &diagnostics.agent_greedy_square},
                             std::pair{&window_.agent_greedy_saturation, &diagnostics.agent_greedy_saturation},
                             std::pair{&window_.agent_applied, &diagnostics.agent_applied_fraction}}) {
    sum->resize(value->size(), 0.0);
    for (size_t j = 0; j < value->size(); ++j) (*sum)[j] += (*value)[j];
  }
  last_update_ = std::move(diagnostics);
  const int64_t updates = TotalUpdatesLocked();
  if (updates % options_.stats_every_updates == 0) {
    const auto now = std::chrono::steady_clock::now();
    const double seconds = std::chrono::duration<double>(now - window_.start).count();
    LearnerRow row;
    row.updates = updates;
    row.env_steps = env_steps_base_ + limiter_.inserted();
    row.replay_size = replay_.size();
    const double n = double(window_.updates);
    row.loss = window_.loss / n;
    row.mean_q = window_.mean_q / n;
    row.mean_abs_td = window_.mean_abs_td / n;
    row.gradient_norm = window_.gradient_norm / n;
    for (double q : window_.agent_q) row.agent_mean_q.push_back(q / n);
    for (double m : window_.agent_target_max) row.agent_mean_target_max.push_back(m / n);
    for (double a2 : window_.agent_greedy_square) row.agent_greedy_square.push_back(a2 / n);
    for (double f : window_.agent_greedy_saturation) row.agent_greedy_saturation.push_back(f / n);
    for (double f : window_.agent_applied) row.agent_applied_fraction.push_back(f / n);
    row.team_weights = graph.team_weights();
    if (algorithm_ == config::LearnerConfig::IQF) row.team_weights.assign(options_.shape.num_agents, 1.0);
    row.updates_per_second = seconds > 0 ? n / seconds : 0;
    row.policy_lag = window_.lag_batches > 0 ? window_.policy_lag / double(window_.lag_batches) : 0;
    row.weights_version = published_version_;
    row.rejected_by_reason = validator_.RejectedByReason();
    if (metrics_) ReportMetricsError(metrics_->AppendLearner(row));
    window_ = Window{};
    window_.start = now;
  }
}

int64_t LearnerEngine::RunPendingUpdates(int64_t max_updates) {
  std::lock_guard<std::mutex> update_lock(update_mu_);
  int64_t done = 0;
  while (done < max_updates && limiter_.PendingUpdates() > 0) {
    RunOneUpdateLocked();
    ++done;
  }
  return done;
}

bool LearnerEngine::WaitForPendingUpdate(std::chrono::milliseconds timeout) {
  return limiter_.WaitForPendingUpdate(timeout);
}

Params LearnerEngine::WeightsLocked(uint64_t version) const {
  Params params;
  params.run_id(options_.run_id);
  params.version(version);
  {
    std::lock_guard<std::mutex> lock(mu_);
    params.update_count(uint64_t(TotalUpdatesLocked()));
  }
  team_learner_.FillWeights(&params);
  return params;
}

std::optional<Params> LearnerEngine::MaybeWeights() {
  std::lock_guard<std::mutex> update_lock(update_mu_);
  const int64_t updates = limiter_.updates();
  if (!publish_pending_ && updates - last_publish_updates_ < config_.learner().publish_every_updates()) {
    return std::nullopt;
  }
  uint64_t version;
  {
    std::lock_guard<std::mutex> lock(mu_);
    // A version published again for an evaluation round stays rqf/params' last sample until the round has an
    // episode (its eval actor has it), or kRepublishHold. Not in lockstep: versions there follow the data alone.
    if (republish_hold_ && !config_.learner().lockstep() &&
        std::chrono::steady_clock::now() - republished_at_ < kRepublishHold) {
      return std::nullopt;
    }
    publish_pending_ = false;
    last_publish_updates_ = updates;
    version = ++published_version_;
    ++weights_published_;
  }
  Params params = WeightsLocked(version);
  std::lock_guard<std::mutex> lock(mu_);
  version_episodes_[version] = global_episodes_;
  while (version_episodes_.size() > kVersionEpisodesKept) version_episodes_.erase(version_episodes_.begin());
  // For the rounds that fall due next, which may be pinned to a version an eval actor reported holding.
  recent_weights_[version] = params;
  while (recent_weights_.size() > kRecentWeightsKept) recent_weights_.erase(recent_weights_.begin());
  ActivateEvalLocked();  // a round may have waited for the first weights
  return params;
}

Params LearnerEngine::CurrentWeights() const {
  std::lock_guard<std::mutex> update_lock(update_mu_);
  uint64_t version;
  {
    std::lock_guard<std::mutex> lock(mu_);
    version = published_version_;
  }
  return WeightsLocked(version);
}

Control LearnerEngine::ControlState() const {
  std::lock_guard<std::mutex> lock(mu_);
  Control control;
  control.run_id(options_.run_id);
  control.config_hash(config_hash_);
  control.episode_reports(uint64_t(episode_reports_));
  const bool done = DoneLocked();
  const int64_t env_steps = env_steps_base_ + limiter_.inserted();
  if (done) {
    control.phase(kPhaseDone);
  } else if (TotalUpdatesLocked() == 0 && limiter_.inserted() < config_.learner().warmup_env_steps()) {
    control.phase(kPhaseWarmup);
  } else {
    control.phase(kPhaseTraining);
  }
  control.global_episodes(uint64_t(global_episodes_));
  control.global_env_steps(uint64_t(env_steps));
  control.epsilon(float(epsilon_.At(global_episodes_)));
  for (const RelationalEdge& edge : update_graph_.edges()) {
    GraphEdge wire;
    wire.i(uint32_t(edge.from));
    wire.j(uint32_t(edge.to));
    wire.w(float(edge.weight));
    control.graph_edges().push_back(wire);
  }
  for (const auto& [agent, m] : schedule_.malfunctions()) {
    Malfunction wire;
    wire.agent(uint32_t(agent));
    wire.mode(WireMalfunctionMode(m.mode()));
    wire.sigma(m.mode() == config::MalfunctionConfig::NOISY ? float(m.sigma()) : 0.0f);
    control.malfunctions().push_back(wire);
  }
  const bool asynchronous = config_.learner().asynchronous();
  control.rate_limited(!asynchronous);
  // The credit of all actors together, shared evenly (rounded up) among the train actors: those the
  // config announces (ids 0 .. num_train_actors - 1) and any other that has sent.
  const bool frozen = TrainingFrozenLocked() || done;
  const int64_t credit = frozen ? 0 : limiter_.InsertCredit();
  std::map<uint32_t, ActorLedger> actors = validator_.actors();
  for (int a = 0; a < config_.actors().num_train_actors(); ++a) actors.try_emplace(uint32_t(a));
  const int64_t n = std::max<int64_t>(1, int64_t(actors.size()));
  for (const auto& [id, ledger] : actors) {
    InsertCredit wire;
    wire.actor_id(id);
    wire.env_steps_received(uint64_t(ledger.env_steps_received));
    wire.env_steps_lost(uint64_t(ledger.env_steps_lost));
    if (asynchronous && !frozen) {
      wire.env_steps_allowed(std::numeric_limits<uint64_t>::max());
    } else {
      // Lost steps count as spent: granted against received alone, they would hold the credit forever.
      wire.env_steps_allowed(uint64_t(ledger.env_steps_accounted() + (credit + n - 1) / n));
    }
    control.insert_credit().push_back(wire);
  }
  EvalRequest request;
  if (const auto& active = eval_.active()) {
    request.round_id(active->round_id);
    request.pinned_version(active->pinned_version);
    request.episodes(uint32_t(active->episodes));
  }
  control.eval_request(request);
  control.stop(done);
  return control;
}

int64_t LearnerEngine::OnActorSentCount(uint32_t actor_id, uint64_t env_steps_sent,
                                        std::chrono::steady_clock::time_point now) {
  const int64_t lost =
      validator_.OnActorSentCount(actor_id, env_steps_sent, now, options_.lost_transitions_grace);
  std::lock_guard<std::mutex> lock(mu_);
  if (train_actors_joined_.insert(actor_id).second && !actors_joined_ &&
      int(train_actors_joined_.size()) >= options_.wait_for_train_actors) {
    actors_joined_ = true;
    spdlog::info("learner: {} train actors joined; training starts", train_actors_joined_.size());
  }
  return lost;
}

bool LearnerEngine::ReissueStalledEvalRound(std::chrono::steady_clock::time_point now) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto& active = eval_.active();
  if (!active) {
    watched_round_ = 0;
    return false;
  }
  if (active->round_id != watched_round_) {
    watched_round_ = active->round_id;
    round_progress_at_ = now;
    return false;
  }
  const auto timeout = std::chrono::duration<double>(config_.evaluation().stalled_round_timeout_s());
  if (now - round_progress_at_ < timeout) return false;
  if (config_.learner().lockstep()) {
    // Lockstep: the rounds follow the data -- a replay's recorded eval episodes carry the round ids -- so the round
    // keeps its id, and the learner says what it waits for; its version is published again for an eval actor
    // that lost it (a restarted one plays the round's episodes afresh).
    round_progress_at_ = now;
    republish_version_ = active->pinned_version;
    spdlog::warn(
        "learner: evaluation round {} ({}due at episode {}, weights version {}) has had no episode for {:.0f} s; it "
        "waits for its episodes (in lockstep a round is not issued again: a replay's recording must hold them)",
        active->round_id, active->final_test ? "final test, " : "", active->global_episode, active->pinned_version,
        timeout.count());
    return false;
  }
  // A version whose weights the learner no longer holds cannot be published again: the round takes the newest.
  uint64_t repin = 0;
  if (pinned_weights_.count(active->pinned_version) == 0 && !recent_weights_.empty()) {
    repin = recent_weights_.rbegin()->first;
    spdlog::warn("learner: evaluation round {}'s weights version {} is not held here; it is issued with version {}",
                 active->round_id, active->pinned_version, repin);
  }
  const auto reissued = eval_.Reissue(repin, repin == 0 ? -1 : WeightsEpisodeLocked(repin));
  if (!reissued) return false;
  TrackEvalRoundsLocked();
  republish_version_ = reissued->pinned_version;  // for an eval actor that never held it
  NotePhasePolicyLocked();
  watched_round_ = reissued->round_id;
  round_progress_at_ = now;
  return true;
}

LearnerStats LearnerEngine::Stats() const {
  LearnerStats stats;
  stats.rejected_by_reason = validator_.RejectedByReason();
  stats.rejected_total = validator_.rejected_total();
  for (const auto& [id, ledger] : validator_.actors()) {
    if (ledger.env_steps_lost > 0) stats.env_steps_lost_by_actor[id] = ledger.env_steps_lost;
    stats.env_steps_lost += ledger.env_steps_lost;
  }
  stats.replay_size = replay_.size();
  stats.replay_linked_steps = episode_chains_.linked();
  std::lock_guard<std::mutex> lock(mu_);
  stats.updates = TotalUpdatesLocked();
  stats.env_steps = env_steps_base_ + limiter_.inserted();
  stats.global_episodes = global_episodes_;
  stats.phase = schedule_.phase();
  stats.epsilon = epsilon_.At(global_episodes_);
  stats.weights_version = published_version_;
  stats.weights_published = weights_published_;
  stats.insert_credit = TrainingFrozenLocked() ? 0 : limiter_.InsertCredit();
  stats.training_paused = eval_.final_test_pending();
  stats.operator_paused = operator_paused_;
  stats.train_actors_joined = int(train_actors_joined_.size());
  stats.waiting_for_actors = !actors_joined_;
  stats.done = DoneLocked();
  stats.eval_rounds_done = eval_.rounds_done();
  stats.final_tests_done = eval_.final_tests_done();
  stats.stale_eval_episodes = eval_.stale_episodes();
  stats.eval_rounds_missed = eval_rounds_missed_;
  stats.eval_rounds_reissued = eval_.reissued_rounds();
  stats.weights_republished = weights_republished_;
  stats.last_eval = last_eval_;
  stats.episodes_rejected = episodes_rejected_;
  stats.last_update = last_update_;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  stats.updates_per_second = seconds > 0 ? double(limiter_.updates() - updates_at_start_) / seconds : 0;
  return stats;
}

bool LearnerEngine::done() const {
  std::lock_guard<std::mutex> lock(mu_);
  return DoneLocked();
}

Status LearnerEngine::FlushMetrics() {
  std::lock_guard<std::mutex> lock(mu_);
  return metrics_ ? metrics_->Flush() : Status::Ok();
}

Status LearnerEngine::MaybeCheckpoint() {
  if (options_.run_dir.empty()) return Status::Ok();
  int phase_policy = -1;
  std::optional<Params> tested;
  {
    std::lock_guard<std::mutex> lock(mu_);
    std::swap(phase_policy, phase_policy_due_);
    if (phase_policy >= 0) tested = phase_policy_weights_;
  }
  if (phase_policy >= 0) {
    const std::filesystem::path dir = options_.run_dir / "checkpoints";
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return IoError("cannot create " + dir.string() + ": " + ec.message());
    RQF_RETURN_IF_ERROR(
        SavePolicyOf(PhasePolicyPath(dir, phase_policy), tested ? &*tested : nullptr));
  }
  const int64_t every = config_.learner().checkpoint_every_updates();
  if (every <= 0) return Status::Ok();
  {
    std::lock_guard<std::mutex> update_lock(update_mu_);
    if (limiter_.updates() - last_checkpoint_updates_ < every) return Status::Ok();
  }
  return WriteCheckpoint().status();
}

StatusOr<std::filesystem::path> LearnerEngine::WriteCheckpoint() {
  if (options_.run_dir.empty()) return FailedPreconditionError("no run directory to write checkpoints into");
  const std::filesystem::path dir = options_.run_dir / "checkpoints";
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return IoError("cannot create " + dir.string() + ": " + ec.message());
  int64_t updates;
  {
    std::lock_guard<std::mutex> update_lock(update_mu_);
    std::lock_guard<std::mutex> lock(mu_);
    updates = TotalUpdatesLocked();
  }
  const std::filesystem::path file = CheckpointPathsFor(dir, updates).checkpoint;
  RQF_RETURN_IF_ERROR(SaveCheckpoint(file));
  RQF_RETURN_IF_ERROR(PruneCheckpoints(dir, options_.keep_checkpoints));
  return file;
}

// REQUIRES: update_mu_ held (the weights, the replay and the update counters stand still).
Status LearnerEngine::FillCheckpoint(checkpoint::Checkpoint* checkpoint, learner::LearnerSidecar* learner_sidecar) {
  checkpoint::Checkpoint& ckpt = *checkpoint;
  learner::LearnerSidecar& sidecar = *learner_sidecar;
  {
    std::lock_guard<std::mutex> lock(mu_);
    ckpt.set_format_version(kCheckpointFormatVersion);
    ckpt.set_run_id(options_.run_id);
    *ckpt.mutable_config() = config_;
    ckpt.set_config_hash(config_hash_);
    ckpt.set_weights_version(published_version_);
    checkpoint::Counters* counters = ckpt.mutable_counters();
    counters->set_updates(TotalUpdatesLocked());
    counters->set_global_episodes(global_episodes_);
    counters->set_env_steps(env_steps_base_ + limiter_.inserted());
    counters->set_transitions_inserted(env_steps_base_ + limiter_.inserted());
    for (const auto& [reason, count] : validator_.RejectedByReason())
      (*counters->mutable_rejected_by_reason())[reason] = count;
    counters->set_eval_rounds_done(eval_.rounds_done());
    counters->set_final_tests_done(eval_.final_tests_done());
    counters->set_weights_published(weights_published_);
    EncodeGraph(schedule_.graph(), ckpt.mutable_graph());
    checkpoint::ScheduleState* schedule = ckpt.mutable_schedule();
    schedule->set_next_event(schedule_.next_event());
    schedule->set_phase(schedule_.phase());
    for (const auto& [agent, m] : schedule_.malfunctions()) *schedule->add_malfunctions_in_force() = m;
    sidecar.set_updates(TotalUpdatesLocked());
    for (const auto& [id, ledger] : validator_.actors()) {
      learner::ActorLedgerState* state = sidecar.add_actors();
      state->set_actor_id(id);
      state->set_next_sequence(ledger.next_sequence);
      state->set_env_steps_received(ledger.env_steps_received);
      state->set_batches_accepted(ledger.batches_accepted);
      state->set_batches_lost(ledger.batches_lost);
      state->set_restarts(ledger.restarts);
      state->set_env_steps_lost(ledger.env_steps_lost);
    }
    for (const auto& [reason, count] : episodes_rejected_)
      (*sidecar.mutable_episodes_rejected())[reason] = count;
    sidecar.set_stale_eval_episodes(eval_.stale_episodes());
    sidecar.set_has_replay_snapshot(options_.snapshot_replay);
    sidecar.set_limiter_inserted(limiter_.inserted());
    sidecar.set_limiter_updates(limiter_.updates());
    for (const auto& [version, episodes] : version_episodes_) (*sidecar.mutable_version_episodes())[version] = episodes;
    for (const auto& [agent, since] : locked_since_) (*sidecar.mutable_locked_since())[agent] = since;
    for (int agent : zero_action_agents_) sidecar.add_zero_action_agents(agent);
    sidecar.set_next_eval_round_id(eval_.next_round_id());
    for (const EvalRoundRequest& round : eval_.UnfinishedRounds()) {
      learner::UnfinishedEvalRound* unfinished = sidecar.add_unfinished_eval_rounds();
      unfinished->set_round_id(round.round_id);
      unfinished->set_global_episode(round.global_episode);
      unfinished->set_pinned_version(round.pinned_version);
      unfinished->set_final_test(round.final_test);
    }
    if (metrics_) RQF_RETURN_IF_ERROR(metrics_->Flush());
  }
  team_learner_.Encode(&ckpt);
  ckpt.set_written_unix_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::system_clock::now().time_since_epoch())
                               .count());
  return Status::Ok();
}

Status LearnerEngine::SavePolicy(const std::filesystem::path& policy_file) {
  return SavePolicyOf(policy_file, nullptr);
}

Status LearnerEngine::SavePolicyOf(const std::filesystem::path& policy_file, const Params* weights) {
  std::lock_guard<std::mutex> update_lock(update_mu_);
  checkpoint::Checkpoint ckpt;
  learner::LearnerSidecar sidecar;
  RQF_RETURN_IF_ERROR(FillCheckpoint(&ckpt, &sidecar));
  if (weights != nullptr && int(weights->agents().size()) == ckpt.agents_size()) {
    // The prediction networks of the published version `weights` (the tested policy); the rest as now.
    ckpt.set_weights_version(weights->version());
    ckpt.mutable_counters()->set_updates(int64_t(weights->update_count()));
    {
      // The training episodes when that version was published (eval.csv's weights_episode), not now's.
      std::lock_guard<std::mutex> lock(mu_);
      auto published = version_episodes_.find(weights->version());
      if (published != version_episodes_.end()) ckpt.mutable_counters()->set_global_episodes(published->second);
    }
    for (int j = 0; j < ckpt.agents_size(); ++j) {
      const std::vector<float>& values = weights->agents()[j].values();
      auto* prediction = ckpt.mutable_agents(j)->mutable_prediction();
      prediction->Assign(values.begin(), values.end());
    }
  }
  RQF_RETURN_IF_ERROR(WriteProtoFile(ckpt, policy_file));
  spdlog::info("learner: policy {} ({} updates, {} episodes, weights version {})", policy_file.string(),
               ckpt.counters().updates(), ckpt.counters().global_episodes(), ckpt.weights_version());
  return Status::Ok();
}

Status LearnerEngine::SaveCheckpoint(const std::filesystem::path& checkpoint_file) {
  const CheckpointPaths paths = CheckpointPathsFor(checkpoint_file);
  std::lock_guard<std::mutex> update_lock(update_mu_);
  checkpoint::Checkpoint ckpt;
  learner::LearnerSidecar sidecar;
  RQF_RETURN_IF_ERROR(FillCheckpoint(&ckpt, &sidecar));
  // The companions first, the checkpoint last: its presence commits the whole.
  if (options_.snapshot_replay) RQF_RETURN_IF_ERROR(ReplaySnapshot::Write(replay_, paths.replay));
  RQF_RETURN_IF_ERROR(WriteProtoFile(sidecar, paths.sidecar));
  RQF_RETURN_IF_ERROR(WriteProtoFile(ckpt, paths.checkpoint));
  last_checkpoint_updates_ = limiter_.updates();
  spdlog::info("learner: checkpoint {} ({} updates, {} episodes)", paths.checkpoint.string(),
               ckpt.counters().updates(), ckpt.counters().global_episodes());
  return Status::Ok();
}

Status LearnerEngine::RestoreLatest() {
  if (options_.run_dir.empty()) return FailedPreconditionError("no run directory to resume from");
  RQF_ASSIGN_OR_RETURN(const WholeCheckpoint whole, NewestWholeCheckpoint(options_.run_dir / "checkpoints"));
  for (const std::string& why : whole.skipped) spdlog::warn("learner: a damaged checkpoint is skipped: {}", why);
  if (!whole.skipped.empty()) {
    spdlog::warn("learner: resuming from {}, the newest whole checkpoint: the updates after it are redone",
                 whole.checkpoint.string());
  }
  return Restore(whole.checkpoint);
}

Status LearnerEngine::Restore(const std::filesystem::path& checkpoint_file) {
  const CheckpointPaths paths = CheckpointPathsFor(checkpoint_file);
  checkpoint::Checkpoint ckpt;
  RQF_RETURN_IF_ERROR(ReadProtoFile(paths.checkpoint, &ckpt));
  learner::LearnerSidecar sidecar;
  RQF_RETURN_IF_ERROR(ReadProtoFile(paths.sidecar, &sidecar));
  const std::string where = "resuming from " + paths.checkpoint.string();
  if (ckpt.format_version() != kCheckpointFormatVersion) {
    return FailedPreconditionError(where + ": checkpoint format " + std::to_string(ckpt.format_version()) +
                                   ", this learner reads " + std::to_string(kCheckpointFormatVersion));
  }
  if (ckpt.run_id() != options_.run_id) {
    return FailedPreconditionError(where + ": the checkpoint is of run '" + ckpt.run_id() + "', not '" +
                                   options_.run_id + "'");
  }
  if (ckpt.config_hash() != config_hash_) {
    return FailedPreconditionError(where + ": config hash " + ConfigHashHex(ckpt.config_hash()) +
                                   " differs from this run's " + ConfigHashHex(config_hash_));
  }
  if (sidecar.updates() != ckpt.counters().updates()) {
    return DataLossError(where + ": the sidecar belongs to another checkpoint");
  }
  RQF_ASSIGN_OR_RETURN(RelationalGraph graph, DecodeGraph(ckpt.graph()));

  std::lock_guard<std::mutex> update_lock(update_mu_);
  if (limiter_.inserted() != 0 || limiter_.updates() != 0) {
    return FailedPreconditionError(where + ": the learner has already ingested data");
  }
  RQF_ASSIGN_OR_RETURN(TeamLearner::State team_state, team_learner_.Decode(ckpt, where));
  bool with_replay = sidecar.has_replay_snapshot() && options_.snapshot_replay;
  if (with_replay) {
    // A damaged or missing snapshot costs the replay, not the run: the weights, counters and schedule of a
    // whole checkpoint are resumed with an empty replay that warms up again. (Read leaves the buffer as it
    // was when it fails.)
    const Status read = ReplaySnapshot::Read(paths.replay, &replay_);
    if (read.code() == StatusCode::kDataLoss || read.code() == StatusCode::kNotFound) {
      spdlog::warn("learner: {}: the replay snapshot is unusable ({}); resuming with an empty replay, which "
                   "warms up again ({} env steps)",
                   where, read.message(), config_.learner().warmup_env_steps());
      with_replay = false;
    } else {
      RQF_RETURN_IF_ERROR(read.Annotate(where));
    }
  }
  if (with_replay) {
    if (replay_.inserted() != sidecar.limiter_inserted()) {
      return DataLossError(where + ": the replay snapshot holds " + std::to_string(replay_.inserted()) +
                           " inserts, the checkpoint counts " + std::to_string(sidecar.limiter_inserted()));
    }
  }
  std::map<std::string, int64_t> rejected(ckpt.counters().rejected_by_reason().begin(),
                                          ckpt.counters().rejected_by_reason().end());
  std::map<uint32_t, ActorLedger> ledgers;
  for (const learner::ActorLedgerState& state : sidecar.actors()) {
    ActorLedger& ledger = ledgers[state.actor_id()];
    ledger.next_sequence = state.next_sequence();
    ledger.env_steps_received = state.env_steps_received();
    ledger.batches_accepted = state.batches_accepted();
    ledger.batches_lost = state.batches_lost();
    ledger.restarts = state.restarts();
    ledger.env_steps_lost = state.env_steps_lost();
  }
  if (!validator_.Restore(rejected, ledgers)) return DataLossError(where + ": unknown rejection reason");

  std::lock_guard<std::mutex> lock(mu_);
  std::vector<config::MalfunctionConfig> malfunctions(ckpt.schedule().malfunctions_in_force().begin(),
                                                      ckpt.schedule().malfunctions_in_force().end());
  RQF_RETURN_IF_ERROR(
      schedule_.Restore(ckpt.schedule().next_event(), ckpt.schedule().phase(), malfunctions, graph)
          .Annotate(where));
  team_learner_.SetState(std::move(team_state));
  if (with_replay) {
    limiter_.Restore(sidecar.limiter_inserted(), sidecar.limiter_updates());
    updates_base_ = ckpt.counters().updates() - sidecar.limiter_updates();
    env_steps_base_ = ckpt.counters().env_steps() - sidecar.limiter_inserted();
  } else {
    // Replay starts empty: the limiter counts afresh (warm-up again), the totals continue.
    updates_base_ = ckpt.counters().updates();
    env_steps_base_ = ckpt.counters().env_steps();
  }
  last_publish_updates_ = limiter_.updates();
  last_checkpoint_updates_ = limiter_.updates();
  updates_at_start_ = limiter_.updates();
  started_ = std::chrono::steady_clock::now();
  publish_pending_ = true;
  published_version_ = ckpt.weights_version();
  version_episodes_ = std::map<uint64_t, int64_t>(sidecar.version_episodes().begin(), sidecar.version_episodes().end());
  weights_published_ = ckpt.counters().weights_published();
  global_episodes_ = ckpt.counters().global_episodes();
  std::vector<EvalRoundRequest> unfinished_rounds;
  std::set<int64_t> unfinished_round_ids, unfinished_due_episodes;
  for (const learner::UnfinishedEvalRound& round : sidecar.unfinished_eval_rounds()) {
    EvalRoundRequest request;
    request.round_id = round.round_id();
    request.global_episode = round.global_episode();
    request.pinned_version = round.pinned_version();
    request.final_test = round.final_test();
    unfinished_rounds.push_back(request);
    unfinished_round_ids.insert(int64_t(round.round_id()));
    if (!round.final_test()) unfinished_due_episodes.insert(round.global_episode());
  }
  eval_.Restore(ckpt.counters().eval_rounds_done(), ckpt.counters().final_tests_done(), global_episodes_,
                sidecar.next_eval_round_id(), unfinished_rounds);
  episodes_rejected_.clear();
  for (const auto& [reason, count] : sidecar.episodes_rejected()) episodes_rejected_[reason] = count;
  // Whether the end-of-training test was already done: one final test per phase-ending event applied,
  // plus one at the end.
  final_test_for_event_ = -1;
  end_test_queued_ = false;
  end_test_done_ = false;
  if (global_episodes_ >= config_.total_training_episodes()) {
    int64_t phase_tests = 0;
    for (int e = 0; e < schedule_.next_event(); ++e) {
      const config::ScheduleEvent& event = config_.schedule().event(e);
      if (event.malfunction_size() > 0 && event.at_episode() > 0) ++phase_tests;
    }
    if (config_.evaluation().final_test_episodes() == 0 || ckpt.counters().final_tests_done() > phase_tests) {
      end_test_queued_ = true;
      end_test_done_ = true;
    }
  }
  // A replay that refills from empty holds only transitions from after a lock already in force.
  locked_since_.clear();
  for (const auto& [agent, since] : sidecar.locked_since()) locked_since_[agent] = with_replay ? since : 0;
  zero_action_agents_.clear();
  for (int agent : sidecar.zero_action_agents()) {
    if (agent >= 0 && agent < options_.shape.num_agents) zero_action_agents_.insert(agent);
  }
  RefreshUpdateGraphLocked();
  window_ = Window{};
  if (metrics_) {
    // eval.csv's rows are keyed by round id: those of rounds requested after the checkpoint go, and those of
    // rounds unfinished at it (a row written after it).
    RQF_RETURN_IF_ERROR(metrics_->DropRowsAfter(global_episodes_, int64_t(eval_.next_round_id()) - 1,
                                                ckpt.counters().updates(), unfinished_round_ids,
                                                unfinished_due_episodes));
  }
  AdvanceLocked();
  spdlog::info("learner: resumed from {}: {} updates, {} episodes, {} env steps, weights version {}{}",
               paths.checkpoint.string(), ckpt.counters().updates(), global_episodes_,
               ckpt.counters().env_steps(), published_version_,
               with_replay ? ", replay restored" : ", replay refills (warm-up again)");
  return Status::Ok();
}

}  // namespace rqf
