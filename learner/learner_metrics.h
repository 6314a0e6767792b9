// LearnerMetrics: the run's CSV metrics in the run directory, one file per kind of row:
//   train.csv    one row per training episode (key: global_episode, the count including this episode)
//   eval.csv     one row per finished evaluation round (key: round)
//   eval_missed.csv  one row per round that fell due and will have no eval.csv row, with the reason (key:
//                global_episode, where it fell due); written from the first such round on
//   learner.csv  one row every stats_every_updates updates (key: updates)
//   trajectories/round_<round>.csv   the kept x-y torso paths of a round (episode, step, x, y)
//   detections.csv  with `detection` enabled: one row per malfunction the learner detected (key: global_episode)
//   events.csv   one row per operator command the learner got (rqf-ctl), from the first (key: global_episode)
// The first column of each file is its key, so that a resumed run can drop the rows written after the
// checkpoint it resumes from (DropRowsAfter) and continue without duplicates.
//
// Thread safety: none (the learner guards it).
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/status.h"
#include "learner/csv_writer.h"
#include "learner/evaluation_rounds.h"

namespace rqf {

struct TrainEpisodeRow {
  int64_t global_episode = 0;
  uint32_t actor = 0;
  double episode_return = 0;
  int64_t length = 0;
  bool flipped = false;
  double r_stable = 0, r_forward = 0, r_control = 0, r_flip_penalty = 0;  // summed over the episode
  double epsilon = 0;  // the learner's epsilon when the episode was reported
  uint64_t policy_version = 0;
  bool malfunction = false;  // a malfunction was in force in the actor's environment
  int phase = 0;
};

struct LearnerRow {
  int64_t updates = 0;
  int64_t env_steps = 0;
  int64_t replay_size = 0;
  // Means over the updates since the previous row.
  double loss = 0, mean_q = 0, mean_abs_td = 0, gradient_norm = 0;
  std::vector<double> team_weights;  // c_j of the graph in force, one per agent
  // Per agent j, means over the batches: Q_j(s_j, a_j) at the replayed actions (q_j) and
  // max_a' Q_j^target(s'_j, a') at the next states (target_max_j). target_max_j - q_j well above
  // (r_team's share) / (1 - gamma) is the maximisation overestimation that bootstrapping compounds.
  std::vector<double> agent_mean_q, agent_mean_target_max;
  // Per agent j, means over the batches of the greedy action a'* = argmax_a' Q_j^target(s'_j, a'):
  // greedy_a2_j = mean a'*^2 (1/3 if a'* were uniform in the box, 1 at its corners) and greedy_sat_j =
  // fraction of components with |a'*| >= 0.9 (0.1 if uniform). For a broken leg under zero_action every
  // replayed action is 0, so its a'* is wherever an unconstrained quadratic happens to peak.
  std::vector<double> agent_greedy_square, agent_greedy_saturation;
  // Per agent j, the fraction of sampled transitions bootstrapped at the applied action (applied_j;
  // learner.malfunctioned_agent_target APPLIED), in which target_max_j is that value, not the max.
  std::vector<double> agent_applied_fraction;
  double updates_per_second = 0;     // wall clock, since the previous row
  double policy_lag = 0;             // mean over accepted batches since the previous row, in versions
  uint64_t weights_version = 0;
  std::map<std::string, int64_t> rejected_by_reason;  // cumulative
};

// A malfunction the learner detected (learner/malfunction_watch.h), with the schedule's truth beside it.
struct DetectionRow {
  int64_t global_episode = 0;  // the training episode at which the agent was named
  int64_t alarm_episode = 0;
  int agent = -1;
  double statistic = 0, evidence = 0, runner_up = 0;
  bool by_evidence = false;
  std::string true_agent;  // the schedule's malfunctions in force then, "2" (or "0;2"); "" if none
  std::string true_mode;   // their modes, "LOCKED_JOINT" (or "ZERO_ACTION;NOISY")
  std::string graph_applied;  // "PAPER_AFTER(2)" or "edges"
};

// An operator's command (idl/command.idl) as the learner took it: applied, a repeat of one applied, rejected or
// failed.
struct EventRow {
  int64_t global_episode = 0;  // training episodes counted when it arrived
  int64_t env_steps = 0;
  int64_t updates = 0;
  std::string command_id;
  std::string operator_name;
  std::string kind;     // "malfunction", "graph", ...
  std::string request;  // "malfunction agent 1 ZERO_ACTION", "graph PAPER_AFTER(1)"; "" when rejected
  std::string result;   // "applied", "duplicate", "rejected", "failed"
  std::string message;
};

class LearnerMetrics {
 public:
  // Creates `run_dir` (and trajectories/) if needed and opens the three files for appending.
  // `num_agents` fixes learner.csv's c_j columns; `reject_reasons` its rejected_<reason> columns.
  static StatusOr<LearnerMetrics> Open(const std::filesystem::path& run_dir, int num_agents,
                                       const std::vector<std::string>& reject_reasons);

  // train.csv rows are flushed at most once per `flush_interval` (and by Flush()); others at once.
  Status AppendTrain(const TrainEpisodeRow& row);
  Status AppendEval(const EvalRoundResult& result);
  Status AppendMissedEval(const MissedEvalRound& missed);
  Status AppendLearner(const LearnerRow& row);
  // Opens detections.csv (once; with `detection` enabled), then appends to it.
  Status OpenDetections();
  Status AppendDetection(const DetectionRow& row);
  // Opens events.csv at the first event, then appends to it.
  Status AppendEvent(const EventRow& row);
  Status Flush();
  // Drops rows after the given keys (see above).
  // eval.csv keeps the rounds up to `last_eval_round` but those in `unfinished_eval_rounds`; eval_missed.csv
  // also drops the rows of rounds due at `unfinished_due_episodes` (periodic rounds unfinished at the
  // checkpoint, which the resumed learner lists as missed itself).
  Status DropRowsAfter(int64_t global_episodes, int64_t last_eval_round, int64_t updates,
                       const std::set<int64_t>& unfinished_eval_rounds = {},
                       const std::set<int64_t>& unfinished_due_episodes = {});

  void set_flush_interval(std::chrono::milliseconds interval) { flush_interval_ = interval; }

 private:
  LearnerMetrics(std::filesystem::path run_dir, CsvWriter train, CsvWriter eval, CsvWriter learner,
                 std::vector<std::string> reject_reasons)
      : run_dir_(std::move(run_dir)),
        train_(std::move(train)),
        eval_(std::move(eval)),
        learner_(std::move(learner)),
        reject_reasons_(std::move(reject_reasons)) {}

  std::filesystem::path run_dir_;
  CsvWriter train_;
  CsvWriter eval_;
  CsvWriter learner_;
  std::optional<CsvWriter> detections_;
  std::optional<CsvWriter> events_;
  std::optional<CsvWriter> eval_missed_;
  std::vector<std::string> reject_reasons_;
  std::chrono::milliseconds flush_interval_{1000};
  bool eval_weights_episode_ = true;  // eval.csv has the weights_episode column (not in a run begun before it)
  std::chrono::steady_clock::time_point last_train_flush_ = std::chrono::steady_clock::now();
};

}  // namespace rqf
