// EvaluationRounds: the learner's bookkeeping of greedy evaluation. Every `every_episodes` training
// episodes a round of `episodes_per_round` greedy episodes is due (the paper: 100 every 100); at the end of
// each phase a final test round of `final_test_episodes` (the paper's Table I: 1000). A round is requested
// with a pinned weights version, so that all its episodes measure the same policy; eval-role actors run
// it and report episodes tagged with the round id; when the round has all its episodes it is summarised
// (mean, 95% CI from Student's t, fraction of episodes that never flipped, some x-y trajectories).
//
// A periodic round is pinned to the weights version at hand when it falls due (the policy at the training
// episode eval.csv files it under), and keeps that version until it is done, also when it is issued again
// after a stall: the learner keeps the weights of every pinned version (learner_engine.h) and publishes them
// again for an eval actor that no longer holds them.
//
// One round is active at a time. A periodic round that falls due while another periodic round is still
// queued replaces it, so that evaluation cannot fall arbitrarily behind training; the replaced round is
// listed as missed, with the reason (TakeMissed; the learner writes eval_missed.csv). Final tests are never
// replaced, and go after the periodic round queued before them (which measures the phase it fell due in).
// Episodes of another round or version are counted as stale and dropped.
//
// Thread safety: none (the learner guards it).
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace rqf {

struct EvalRoundRequest {
  uint64_t round_id = 0;        // 1, 2, 3, ... over all rounds of the run, periodic and final
  uint64_t pinned_version = 0;  // the weights version every episode of the round must use (0: not yet pinned)
  int episodes = 0;
  int64_t global_episode = 0;  // training episodes when the round fell due (where eval.csv plots it)
  // Training episodes when pinned_version was published: the episode the measured weights are of
  // (<= global_episode), -1 if unknown (a version published before a resume).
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

// A round that fell due and will have no row in eval.csv.
struct MissedEvalRound {
  int64_t global_episode = 0;  // where it fell due
  uint64_t pinned_version = 0;
  std::string reason;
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

  // Queues the periodic rounds that fell due up to `global_episodes` (at every multiple of every_episodes),
  // pinned to `version` (published at training episode `weights_episode`; 0: pinned when activated).
  void OnTrainingEpisodes(int64_t global_episodes, uint64_t version = 0, int64_t weights_episode = -1);
  // Queues a final test round of phase `phase` (no-op when final_test_episodes is 0); returns whether one
  // was queued.
  bool QueueFinalTest(int64_t global_episodes, int phase);
  // Activates the first queued round if none is active: with the version it was pinned to when it fell
  // due, else with `version` (published at training episode `weights_episode`); a periodic round measures
  // `current_phase` (the schedule's phase now: the malfunctions its episodes run with), a final test the
  // phase it was queued for. A round not yet pinned is not activated while version is 0 (no weights yet).
  // Returns whether a round was activated.
  bool Activate(uint64_t version, int current_phase = 0, int64_t weights_episode = -1);

  // Issues the active round again under a new round id with the same pinned version, dropping the episodes
  // it has (for a round whose eval actors died: see evaluation.stalled_round_timeout_s); with `repin_version`
  // (published at `weights_episode`), pinned to that one instead -- for a round whose version's weights the
  // learner no longer holds. Returns the new request, or nullopt if no round is active.
  std::optional<EvalRoundRequest> Reissue(uint64_t repin_version = 0, int64_t weights_episode = -1);

  // The weights versions the active and queued rounds are pinned to (the learner keeps their weights).
  std::vector<uint64_t> PinnedVersions() const;
  // The rounds missed since the last call, in the order they were dropped.
  std::vector<MissedEvalRound> TakeMissed();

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
  int64_t coalesced_rounds() const { return coalesced_rounds_; }  // periodic rounds replaced (missed)
  int64_t reissued_rounds() const { return reissued_rounds_; }

  // The id the next requested round gets.
  uint64_t next_round_id() const { return next_round_id_; }
  // The rounds active or queued (due, not finished): a checkpoint keeps them, so that a learner resumed from
  // it lists the periodic ones as missed.
  std::vector<EvalRoundRequest> UnfinishedRounds() const;

  // For a resumed learner: rounds completed so far; the next periodic round is the next multiple of
  // every_episodes after global_episodes; round ids go on from `next_round_id` (0: rounds done + final tests
  // + 1, as in a checkpoint without it). An unfinished round is not resumed: the periodic ones in
  // `unfinished` are listed as missed (TakeMissed), a final test is queued again by the learner.
  void Restore(int64_t rounds_done, int64_t final_tests_done, int64_t global_episodes,
               uint64_t next_round_id = 0, const std::vector<EvalRoundRequest>& unfinished = {});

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
  std::vector<MissedEvalRound> missed_;

  int64_t rounds_done_ = 0;
  int64_t final_tests_done_ = 0;
  int64_t stale_episodes_ = 0;
  int64_t coalesced_rounds_ = 0;
  int64_t reissued_rounds_ = 0;
};

}  // namespace rqf
