#include "learner/evaluation_rounds.h"

#include <algorithm>

#include <spdlog/spdlog.h>

#include "learner/round_statistics.h"

namespace rqf {

EvaluationRounds::EvaluationRounds(int64_t every_episodes, int episodes_per_round, int trajectories_to_keep,
                                   int final_test_episodes)
    : every_episodes_(every_episodes),
      episodes_per_round_(episodes_per_round),
      trajectories_to_keep_(trajectories_to_keep),
      final_test_episodes_(final_test_episodes),
      next_periodic_due_(every_episodes) {}

void EvaluationRounds::OnTrainingEpisodes(int64_t global_episodes, uint64_t version, int64_t weights_episode) {
  if (every_episodes_ <= 0 || episodes_per_round_ <= 0) return;
  while (next_periodic_due_ <= global_episodes) {
    const int64_t due = next_periodic_due_;
    next_periodic_due_ += every_episodes_;
    EvalRoundRequest request;
    request.episodes = episodes_per_round_;
    request.global_episode = due;
    request.pinned_version = version;
    request.weights_episode = version == 0 ? -1 : weights_episode;
    // A periodic round still waiting in the queue is replaced by the newer one: it is missed.
    bool replaced = false;
    for (EvalRoundRequest& queued : queue_) {
      if (queued.final_test) continue;
      missed_.push_back({queued.global_episode, queued.pinned_version,
                         "the round due at episode " + std::to_string(due) +
                             " fell due before this one could start (evaluation behind training)"});
      spdlog::warn("learner: the evaluation round due at episode {} is missed: the round due at episode {} "
                   "fell due before it could start",
                   queued.global_episode, due);
      queued = request;
      ++coalesced_rounds_;
      replaced = true;
      break;
    }
    if (!replaced) queue_.push_back(request);
  }
}

bool EvaluationRounds::QueueFinalTest(int64_t global_episodes, int phase) {
  if (final_test_episodes_ <= 0) return false;
  EvalRoundRequest request;
  request.episodes = final_test_episodes_;
  request.global_episode = global_episodes;
  request.final_test = true;
  request.phase = phase;
  // After the rounds already queued: a periodic round due before the end of the phase measures that phase,
  // and training stays frozen until the test is done, so the test still measures the end of the phase.
  queue_.push_back(request);
  return true;
}

bool EvaluationRounds::Activate(uint64_t version, int current_phase, int64_t weights_episode) {
  if (active_ || queue_.empty()) return false;
  EvalRoundRequest request = queue_.front();
  if (request.pinned_version == 0) {
    if (version == 0) return false;
    request.pinned_version = version;
    request.weights_episode = weights_episode;
  }
  queue_.pop_front();
  if (!request.final_test) request.phase = current_phase;
  request.round_id = next_round_id_++;
  active_ = request;
  returns_.clear();
  stable_ = 0;
  total_length_ = 0;
  trajectories_.clear();
  spdlog::info("learner: evaluation round {} ({} episodes{}, due at episode {}) requested with weights version {} "
               "(of episode {})",
               request.round_id, request.episodes, request.final_test ? ", final test" : "",
               request.global_episode, request.pinned_version, request.weights_episode);
  return true;
}

std::optional<EvalRoundRequest> EvaluationRounds::Reissue(uint64_t repin_version, int64_t weights_episode) {
  if (!active_) return std::nullopt;
  const uint64_t old_id = active_->round_id;
  active_->round_id = next_round_id_++;
  if (repin_version != 0) {
    active_->pinned_version = repin_version;
    active_->weights_episode = weights_episode;
  }
  returns_.clear();
  stable_ = 0;
  total_length_ = 0;
  trajectories_.clear();
  ++reissued_rounds_;
  spdlog::warn(
      "learner: evaluation round {} is issued again as round {}, with its weights version {} (of episode {}); it "
      "stays filed at episode {}",
      old_id, active_->round_id, active_->pinned_version, active_->weights_episode, active_->global_episode);
  return active_;
}

std::vector<uint64_t> EvaluationRounds::PinnedVersions() const {
  std::vector<uint64_t> versions;
  if (active_) versions.push_back(active_->pinned_version);
  for (const EvalRoundRequest& queued : queue_) {
    if (queued.pinned_version != 0) versions.push_back(queued.pinned_version);
  }
  return versions;
}

std::vector<MissedEvalRound> EvaluationRounds::TakeMissed() {
  std::vector<MissedEvalRound> missed;
  missed.swap(missed_);
  return missed;
}

bool EvaluationRounds::final_test_pending() const {
  if (active_ && active_->final_test) return true;
  for (const EvalRoundRequest& queued : queue_) {
    if (queued.final_test) return true;
  }
  return false;
}

std::optional<EvalRoundResult> EvaluationRounds::AddEpisode(const EvalEpisode& episode, bool* counted) {
  const bool fits =
      active_ && episode.round_id == active_->round_id && episode.policy_version == active_->pinned_version;
  if (counted != nullptr) *counted = fits;
  if (!fits) {
    ++stale_episodes_;
    return std::nullopt;
  }
  returns_.push_back(episode.episode_return);
  if (!episode.flipped) ++stable_;
  total_length_ += episode.length;
  if (episode.trajectory_xy != nullptr && !episode.trajectory_xy->empty() &&
      int(trajectories_.size()) < trajectories_to_keep_) {
    trajectories_.push_back(*episode.trajectory_xy);
  }
  if (int(returns_.size()) < active_->episodes) return std::nullopt;

  EvalRoundResult result;
  result.request = *active_;
  const ReturnSummary summary = SummarizeReturns(returns_);
  result.episodes = summary.count;
  result.mean_return = summary.mean;
  result.ci95 = summary.ci95;
  result.stddev = summary.stddev;
  result.stable_fraction = double(stable_) / double(summary.count);
  result.mean_length = double(total_length_) / double(summary.count);
  result.trajectories = std::move(trajectories_);
  trajectories_.clear();
  (active_->final_test ? final_tests_done_ : rounds_done_) += 1;
  active_.reset();
  return result;
}

std::vector<EvalRoundRequest> EvaluationRounds::UnfinishedRounds() const {
  std::vector<EvalRoundRequest> rounds;
  if (active_) rounds.push_back(*active_);
  rounds.insert(rounds.end(), queue_.begin(), queue_.end());
  return rounds;
}

void EvaluationRounds::Restore(int64_t rounds_done, int64_t final_tests_done, int64_t global_episodes,
                               uint64_t next_round_id, const std::vector<EvalRoundRequest>& unfinished) {
  rounds_done_ = rounds_done;
  final_tests_done_ = final_tests_done;
  next_round_id_ = std::max(next_round_id, uint64_t(rounds_done + final_tests_done) + 1);
  queue_.clear();
  active_.reset();
  missed_.clear();
  for (const EvalRoundRequest& round : unfinished) {
    if (round.final_test) continue;
    missed_.push_back({round.global_episode, round.pinned_version,
                       "not finished when the learner stopped (resumed from a checkpoint)"});
  }
  if (every_episodes_ > 0) next_periodic_due_ = (global_episodes / every_episodes_ + 1) * every_episodes_;
}

}  // namespace rqf
