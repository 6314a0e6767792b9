// EvaluationRounds: the learner's bookkeeping of greedy evaluation. Every `every_episodes` training
// episodes a round of `episodes_per_round` greedy episodes is due (the paper: 100 every 100); at the end of
// each phase a final test round of `final_test_episodes` (the paper's Table I: 1000). A round is requested
// with a pinned weights version, so that all its episodes measure the same policy; eval-role actors run
// it and report episodes tagged with the round id; when the round has all its episodes it is summarised
// (mean, 95% CI from Student's t, fraction of episodes that never flipped, some x-y trajectories).
//
// One round is active at a time. Periodic rounds that fall due while one is active or queued are
// coalesced into one (the skipped count is kept): evaluation cannot fall arbitrarily behind training.
// Final tests are never coalesced. Episodes of another round or version are counted as stale and dropped.
//
// Thread safety: none (the learner guards it).
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

namespace rqf {

struct EvalRoundRequest {
  uint64_t round_id = 0;        // 1, 2, 3, ... over all rounds of the run, periodic and final
  uint64_t pinned_version = 0;  // the weights version every episode of the round must use
  int episodes = 0;
  int64_t global_episode = 0;  // training episodes when the round fell due (where eval.csv plots it)
  // Training episodes when pinned_version was published: the episode the measured weights are of
  // (<= global_episode for a round pinned at once; larger for a round issued again with newer weights),
  // -1 if unknown (a version published before a resume).
  int64_t weights_episode = -1;
  bool final_test = false;     // end-of-phase test (Table I) rather than a periodic round
  int phase = 0;               // schedule phase the round measures
};

struct EvalRoundResult {
  EvalRoundRequest request;
  int episodes = 0;
  double mean_return = 0;
  double ci95 = 0;  // half-width, Student's t (NaN for a round of one episode)
  double stddev = 0;
  double stable_fraction = 0;  // episodes that never ended upside down / episodes
  double mean_length = 0;
  std::vector<std::vector<float>> trajectories;  // the first trajectories_to_keep non-empty x-y paths,
                                                 // each (length x 2) row-major
};

struct EvalEpisode {
  uint64_t round_id = 0;
  uint64_t policy_version = 0;
  double episode_return = 0;
  int64_t length = 0;
  bool flipped = false;
  const std::vector<float>* trajectory_xy = nullptr;  // may be null or empty
};

class EvaluationRounds {
 public:
  EvaluationRounds(int64_t every_episodes, int episodes_per_round, int trajectories_to_keep,
                   int final_test_episodes);

  // Queues the periodic rounds that fell due up to `global_episodes` (at every multiple of every_episodes).
  void OnTrainingEpisodes(int64_t global_episodes);
  // Queues a final test round of phase `phase` (no-op when final_test_episodes is 0); returns whether one
  // was queued.
  bool QueueFinalTest(int64_t global_episodes, int phase);
  // Activates the first queued round if none is active, pinned to `version` (published at training episode
  // `weights_episode`); a periodic round measures `current_phase` (the schedule's phase now: the malfunctions
  // its episodes run with), a final test the phase it was queued for. Nothing is activated while version is
  // 0 (no weights yet).
  void Activate(uint64_t version, int current_phase = 0, int64_t weights_episode = -1);

  // Issues the active round again under a new round id, pinned to `version` (published at `weights_episode`),
  // dropping the episodes it has (for a round nobody can run: see evaluation.stalled_round_timeout_s). The
  // round keeps its global_episode (where it fell due); its weights_episode becomes the new version's.
  // Returns the new request, or nullopt if no round is active or version is 0.
  std::optional<EvalRoundRequest> Reissue(uint64_t version, int64_t weights_episode = -1);

  const std::optional<EvalRoundRequest>& active() const { return active_; }
  bool idle() const { return !active_ && queue_.empty(); }
  // True iff a final test is active or queued.
  bool final_test_pending() const;

  // Adds one eval episode. Returns the round's result when this episode completes it. An episode of
  // another round or version, or beyond the round's count, is stale: counted and dropped; *counted (if not
  // null) says which.
  std::optional<EvalRoundResult> AddEpisode(const EvalEpisode& episode, bool* counted = nullptr);

  int64_t rounds_done() const { return rounds_done_; }
  int64_t final_tests_done() const { return final_tests_done_; }
  int64_t stale_episodes() const { return stale_episodes_; }
  int64_t coalesced_rounds() const { return coalesced_rounds_; }
  int64_t reissued_rounds() const { return reissued_rounds_; }

  // For a resumed learner: rounds completed so far; the next periodic round is the next multiple of
  // every_episodes after global_episodes. An unfinished round is not resumed (it is requested anew when
  // it falls due again).
  void Restore(int64_t rounds_done, int64_t final_tests_done, int64_t global_episodes);

 private:
  const int64_t every_episodes_;
  const int episodes_per_round_;
  const int trajectories_to_keep_;
  const int final_test_episodes_;

  int64_t next_periodic_due_;
  uint64_t next_round_id_ = 1;
  std::deque<EvalRoundRequest> queue_;
  std::optional<EvalRoundRequest> active_;
  std::vector<double> returns_;
  int64_t stable_ = 0;
  int64_t total_length_ = 0;
  std::vector<std::vector<float>> trajectories_;

  int64_t rounds_done_ = 0;
  int64_t final_tests_done_ = 0;
  int64_t stale_episodes_ = 0;
  int64_t coalesced_rounds_ = 0;
  int64_t reissued_rounds_ = 0;
};

}  // namespace rqf
