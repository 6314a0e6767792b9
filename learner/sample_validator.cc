#include "learner/sample_validator.h"

#include <cmath>
#include <vector>

#include <spdlog/spdlog.h>

namespace rqf {
namespace {

bool AllFinite(const std::vector<float>& values) {
  for (float v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

}  // namespace

const char* RejectReasonName(RejectReason reason) {
  switch (reason) {
    case RejectReason::kForeignRun:
      return "foreign_run";
    case RejectReason::kConfigHash:
      return "config_hash";
    case RejectReason::kShape:
      return "shape";
    case RejectReason::kNonFinite:
      return "non_finite";
    case RejectReason::kActionRange:
      return "action_range";
    case RejectReason::kDuplicateSequence:
      return "duplicate_sequence";
  }
  return "unknown";
}

SampleValidator::SampleValidator(SampleExpectations expectations) : expectations_(std::move(expectations)) {}

std::optional<RejectReason> SampleValidator::CheckContents(const TransitionBatch& batch,
                                                           std::string* detail) const {
  if (batch.run_id() != expectations_.run_id) {
    *detail = "run id '" + batch.run_id() + "'";
    return RejectReason::kForeignRun;
  }
  if (batch.config_hash() != expectations_.config_hash) {
    *detail = "config hash " + std::to_string(batch.config_hash());
    return RejectReason::kConfigHash;
  }
  const ReplayShape& shape = expectations_.shape;
  if (int64_t(batch.num_agents()) != shape.num_agents || int64_t(batch.obs_dim()) != shape.observation_dim ||
      int64_t(batch.action_dim()) != shape.action_dim) {
    *detail = "agents x obs x action = " + std::to_string(batch.num_agents()) + "x" +
              std::to_string(batch.obs_dim()) + "x" + std::to_string(batch.action_dim());
    return RejectReason::kShape;
  }
  const int64_t steps = batch.num_steps();
  if (steps < 1 || steps > expectations_.max_steps_per_batch) {
    *detail = "num_steps " + std::to_string(steps);
    return RejectReason::kShape;
  }
  const size_t obs_values = size_t(steps) * shape.num_agents * shape.observation_dim;
  const size_t action_values = size_t(steps) * shape.num_agents * shape.action_dim;
  if (batch.obs().size() != obs_values || batch.next_obs().size() != obs_values ||
      batch.actions().size() != action_values || batch.team_reward().size() != size_t(steps) ||
      batch.terminal().size() != size_t(steps) || batch.truncated().size() != size_t(steps)) {
    *detail = "sequence lengths obs " + std::to_string(batch.obs().size()) + ", next_obs " +
              std::to_string(batch.next_obs().size()) + ", actions " +
              std::to_string(batch.actions().size()) + ", rewards " +
              std::to_string(batch.team_reward().size()) + ", terminal " +
              std::to_string(batch.terminal().size()) + ", truncated " +
              std::to_string(batch.truncated().size()) + " for " + std::to_string(steps) + " steps";
    return RejectReason::kShape;
  }
  if (!AllFinite(batch.obs()) || !AllFinite(batch.next_obs()) || !AllFinite(batch.actions()) ||
      !AllFinite(batch.team_reward())) {
    *detail = "NaN or Inf";
    return RejectReason::kNonFinite;
  }
  const float bound = 1.0f + expectations_.action_tolerance;
  for (float a : batch.actions()) {
    if (std::fabs(a) > bound) {
      *detail = "action " + std::to_string(a);
      return RejectReason::kActionRange;
    }
  }
  return std::nullopt;
}

std::optional<RejectReason> SampleValidator::Check(const TransitionBatch& batch) {
  std::string detail;
  if (auto reason = CheckContents(batch, &detail)) {
    Reject(*reason, batch, detail);
    return reason;
  }
  const uint64_t sequence = batch.sequence_number();
  bool restarted = false;
  uint64_t batches_gap = 0;
  int64_t steps_lost = 0, actor_steps_lost = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto [it, is_new] = actors_.try_emplace(batch.actor_id());
    ActorLedger& ledger = it->second;
    if (!is_new && sequence < ledger.next_sequence && sequence != 0) {
      detail = "sequence " + std::to_string(sequence) + ", expected " + std::to_string(ledger.next_sequence);
    } else {
      if (!is_new && sequence < ledger.next_sequence) {  // sequence 0 again: a new actor process
        ledger.OnRestart();
        restarted = true;
      } else if (sequence > ledger.next_sequence) {
        // A first batch of sequence S from an actor this learner has not heard: batches 0..S-1 were sent
        // before it matched the actor's writer (or while it was down) and never arrived.
        batches_gap = sequence - ledger.next_sequence;
        ledger.batches_lost += int64_t(batches_gap);
      }
      ledger.next_sequence = sequence + 1;
      steps_lost = ledger.OnBatch(batch.env_steps_before(), batch.num_steps());
      actor_steps_lost = ledger.env_steps_lost;
    }
  }
  if (!detail.empty()) {
    Reject(RejectReason::kDuplicateSequence, batch, detail);
    return RejectReason::kDuplicateSequence;
  }
  if (restarted)
    spdlog::info("learner: actor {} restarted (its sequence numbers begin again at 0)", batch.actor_id());
  if (batches_gap > 0 || steps_lost > 0) {
    int64_t suppressed = 0;
    if (log_throttle_.ShouldLog("lost_batches", &suppressed)) {
      const std::string what = batches_gap > 0
          ? fmt::format("{} batches ({} env steps) before sequence {} were lost on the way", batches_gap, steps_lost,
                        sequence)
          : fmt::format("{} env steps before sequence {} never arrived, though no batch number is missing (the "
                        "actor counts them as sent)",
                        steps_lost, sequence);
      spdlog::warn("learner: actor {}: {}; the insert credit counts them as lost ({} env steps lost from this actor "
                   "so far; {} more such reports since the last)",
                   batch.actor_id(), what, actor_steps_lost, suppressed);
    }
  }
  return std::nullopt;
}

int64_t SampleValidator::OnActorSentCount(uint32_t actor_id, uint64_t env_steps_sent,
                                          ActorLedger::Clock::time_point now, ActorLedger::Clock::duration grace) {
  int64_t lost = 0, actor_lost = 0, received = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = actors_.find(actor_id);
    if (it == actors_.end()) {
      if (env_steps_sent == 0) return 0;
      it = actors_.try_emplace(actor_id).first;  // an actor all of whose batches were lost has a ledger too
    }
    ActorLedger& ledger = it->second;
    lost = ledger.OnSentCount(env_steps_sent, now, grace);
    actor_lost = ledger.env_steps_lost;
    received = ledger.env_steps_received;
  }
  if (lost > 0) {
    spdlog::warn("learner: actor {} has sent {} env steps (its heartbeat), this learner received {}: {} env steps "
                 "sent more than {:.1f} s ago never arrived and count as lost ({} lost from this actor so far)",
                 actor_id, env_steps_sent, received, lost, std::chrono::duration<double>(grace).count(), actor_lost);
  }
  return lost;
}

int64_t SampleValidator::env_steps_lost() const {
  std::lock_guard<std::mutex> lock(mu_);
  int64_t lost = 0;
  for (const auto& [id, ledger] : actors_) lost += ledger.env_steps_lost;
  return lost;
}

void SampleValidator::Reject(RejectReason reason, const TransitionBatch& batch, const std::string& detail) {
  bool new_foreign_run = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++rejected_[int(reason)];
    constexpr size_t kMaxForeignRuns = 16;  // a bound on the set, whatever arrives
    if (reason == RejectReason::kForeignRun && foreign_runs_.size() < kMaxForeignRuns) {
      new_foreign_run = foreign_runs_.insert(batch.run_id()).second;
    }
  }
  if (new_foreign_run) {
    // Two runs that share a domain and prefix each reject the other's samples; say so once, plainly.
    spdlog::warn("learner: another run (run id '{}') is on {}: its actors' samples reach this learner and are "
                 "rejected (this run is '{}'). Give each run its own --dds-domain or --dds-prefix.",
                 batch.run_id(),
                 expectations_.transport.empty() ? "this run's DDS domain and topic prefix" : expectations_.transport,
                 expectations_.run_id);
  }
  int64_t suppressed = 0;
  if (log_throttle_.ShouldLog(RejectReasonName(reason), &suppressed)) {
    spdlog::warn(
        "learner: rejected a batch of actor {} ({}): {} ({} more of this reason since the last report)",
        batch.actor_id(), RejectReasonName(reason), detail, suppressed);
  }
}

int64_t SampleValidator::rejected(RejectReason reason) const {
  std::lock_guard<std::mutex> lock(mu_);
  return rejected_[int(reason)];
}

int64_t SampleValidator::rejected_total() const {
  std::lock_guard<std::mutex> lock(mu_);
  int64_t total = 0;
  for (int64_t n : rejected_) total += n;
  return total;
}

std::map<std::string, int64_t> SampleValidator::RejectedByReason() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::map<std::string, int64_t> counts;
  for (int r = 0; r < kNumRejectReasons; ++r) counts[RejectReasonName(RejectReason(r))] = rejected_[r];
  return counts;
}

std::vector<std::string> SampleValidator::ForeignRuns() const {
  std::lock_guard<std::mutex> lock(mu_);
  return {foreign_runs_.begin(), foreign_runs_.end()};
}

std::map<uint32_t, ActorLedger> SampleValidator::actors() const {
  std::lock_guard<std::mutex> lock(mu_);
  return actors_;
}

bool SampleValidator::Restore(const std::map<std::string, int64_t>& rejected_by_reason,
                              const std::map<uint32_t, ActorLedger>& actors) {
  std::array<int64_t, kNumRejectReasons> counts{};
  for (const auto& [name, count] : rejected_by_reason) {
    int found = -1;
    for (int r = 0; r < kNumRejectReasons; ++r) {
      if (name == RejectReasonName(RejectReason(r))) found = r;
    }
    if (found < 0) return false;
    counts[found] = count;
  }
  std::lock_guard<std::mutex> lock(mu_);
  rejected_ = counts;
  actors_ = actors;
  return true;
}

std::string CheckEpisodeReport(const EpisodeReport& report, const std::string& run_id) {
  if (report.run_id() != run_id) return "foreign_run";
  if (report.role() != kRoleTrain && report.role() != kRoleEval) return "role";
  const EpisodeRewardTerms& terms = report.reward_terms();
  if (!std::isfinite(report.episode_return()) || !std::isfinite(terms.stable()) ||
      !std::isfinite(terms.forward()) || !std::isfinite(terms.control()) ||
      !std::isfinite(terms.flip_penalty()) || !AllFinite(report.trajectory_xy())) {
    return "non_finite";
  }
  const size_t xy = report.trajectory_xy().size();
  if (xy != 0 && xy != 2 * size_t(report.length())) return "trajectory_shape";
  return "";
}

}  // namespace rqf
