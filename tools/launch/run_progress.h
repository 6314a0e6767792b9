// RunProgress: what the launcher knows of a run while it runs -- the learner's control state and
// heartbeat (from DDS) and the last evaluation round (from <run dir>/eval.csv) -- and the progress line it
// shows: episodes, env steps/s, updates/s, the last eval reward, ETA.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace rqf {

struct ProgressSnapshot {
  int64_t global_episodes = 0;     // training episodes the learner has counted
  int64_t total_episodes = 0;      // total_training_episodes of the config
  int64_t global_env_steps = 0;
  // global_env_steps when this launch first heard the learner (0 for a new run; a resumed run's checkpoint
  // count), so that a rate over this launch's time counts this launch's steps only. -1: not heard yet.
  int64_t launch_env_steps_base = -1;
  int64_t episode_reports = 0;     // train and eval episode reports the learner has taken
  bool paused = false;             // the learner holds the run (an operator's pause; its heartbeat says so)
  int phase = 0;                   // idl/control.idl kPhase*
  double epsilon = 0;
  double env_steps_per_s = 0;      // the learner's insert rate (its heartbeat)
  double updates_per_s = 0;
  std::optional<double> last_eval_mean;  // the newest eval.csv row's mean_return, ci95
  std::optional<double> last_eval_ci95;
  int64_t last_eval_round = 0;
  int live_actors = 0;             // actor processes running now
  int actor_restarts = 0;
  int learner_restarts = 0;
  double seconds = 0;              // since the launch
  bool run_complete = false;       // the learner finished the run
};

// Estimates the time left from the episode rate since the first episode was seen (the warm-up and
// process start are not part of the rate). Returns nullopt until there is a rate.
class EtaEstimator {
 public:
  void Observe(int64_t episodes, double seconds);
  std::optional<double> SecondsLeft(int64_t total_episodes) const;

 private:
  std::optional<std::pair<int64_t, double>> first_;  // (episodes, seconds) at the first episode seen
  std::pair<int64_t, double> last_{0, 0};
};

// "episodes 40/80 (50%) | 2,310 env steps/s | 194 updates/s | eval -239.2 ± 59.8 (round 2) | 3 actors |
//  ETA 0:00:03"; at the end "episodes 80/80 (100%) +3 begun before the end | 2,791 env steps/s over the run |
//  eval ... | done | in 0:00:05" ("over this launch" after a resume: the steps since it began, over its time).
// While running, the rates are the learner's over its last heartbeat period (about a second); at the end the
// env steps over the launch's wall time. "round N" is the newest eval.csv row's round id: ids count periodic
// rounds, final tests and re-issued rounds alike (a re-issue takes a new id), so N can exceed the rows; the
// learner's log says "eval rounds P + F final tests", which together are eval.csv's rows.
std::string FormatProgress(const ProgressSnapshot& snapshot, std::optional<double> eta_seconds);

// "1:02:03" (hours not padded), "-" for nullopt.
std::string FormatDuration(std::optional<double> seconds);

// The newest row of an eval.csv (round, mean_return, ci95); nullopt if the file has no complete row yet.
struct EvalRow {
  int64_t round = 0;
  double mean_return = 0;
  double ci95 = 0;
};
std::optional<EvalRow> ReadLastEvalRow(const std::filesystem::path& eval_csv);

}  // namespace rqf
