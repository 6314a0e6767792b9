#include "learner/evaluation_rounds.h"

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

void EvaluationRounds::OnTrainingEpisodes(int64_t global_episodes) {
  if (every_episodes_ <= 0 || episodes_per_round_ <= 0) return;
  while (next_periodic_due_ <= global_episodes) {
    const int64_t due = next_periodic_due_;
    next_periodic_due_ += every_episodes_;
    // Coalesce with a periodic round still waiting in the queue: it is re-dated to the newer due point.
    bool coalesced = false;
    for (EvalRoundRequest& queued : queue_) {
      if (!queued.final_test) {
        queued.global_episode = due;
        ++coalesced_rounds_;
        coalesced = true;
        break;
      }
    }
    if (coalesced) continue;
    EvalRoundRequest request;
    request.episodes = episodes_per_round_;
    request.global_episode = due;
    queue_.push_back(request);
  }
}

bool EvaluationRounds::QueueFinalTest(int64_t global_episodes, int phase) {
  if (final_test_episodes_ <= 0) return false;
  EvalRoundRequest request;
  request.episodes = final_test_episodes_;
  request.global_episode = global_episodes;
  request.final_test = true;
  request.phase = phase;
  // A final test goes before periodic rounds still waiting: it measures the end of the phase now.
  auto it = queue_.begin();
  while (it != queue_.end() && it->final_test) ++it;
  queue_.insert(it, request);
  return true;
}

void EvaluationRounds::Activate(uint64_t version, int current_phase, int64_t weights_episode) {
  if (active_ || queue_.empty() || version == 0) return;
  EvalRoundRequest request = queue_.front();
  queue_.pop_front();
  if (!request.final_test) request.phase = current_phase;
  request.round_id = next_round_id_++;
  request.pinned_version = version;
  request.weights_episode = weights_episode;
  active_ = request;
  returns_.clear();
  stable_ = 0;
  total_length_ = 0;
  trajectories_.clear();
  spdlog::info("learner: evaluation round {} ({} episodes{}, due at episode {}) requested with weights version {} "
               "(of episode {})",
               request.round_id, request.episodes, request.final_test ? ", final test" : "",
               request.global_episode, request.pinned_version, request.weights_episode);
}

std::optional<EvalRoundRequest> EvaluationRounds::Reissue(uint64_t version, int64_t weights_episode) {
  if (!active_ || version == 0) return std::nullopt;
  const uint64_t old_id = active_->round_id, old_version = active_->pinned_version;
  active_->round_id = next_round_id_++;
  active_->pinned_version = version;
  active_->weights_episode = weights_episode;
  returns_.clear();
  stable_ = 0;
  total_length_ = 0;
  trajectories_.clear();
  ++reissued_rounds_;
  spdlog::warn(
      "learner: evaluation round {} (version {}) is issued again as round {} with weights version {}; it stays "
      "filed at episode {}, its weights are of episode {} (eval.csv's weights_episode)",
      old_id, old_version, active_->round_id, version, active_->global_episode, weights_episode);
  return active_;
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

void EvaluationRounds::Restore(int64_t rounds_done, int64_t final_tests_done, int64_t global_episodes) {
  rounds_done_ = rounds_done;
  final_tests_done_ = final_tests_done;
  next_round_id_ = uint64_t(rounds_done + final_tests_done) + 1;
  queue_.clear();
  active_.reset();
  if (every_episodes_ > 0) next_periodic_due_ = (global_episodes / every_episodes_ + 1) * every_episodes_;
}

}  // namespace rqf
