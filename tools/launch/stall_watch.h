// StallWatch: notices a run that makes no progress while nothing holds it. Every process may be alive and
// waiting for another (issue 22: the learner waiting for transitions, the actors for insert credit, for minutes):
// no process dies, so only the run's counters show it. Progress is any change of the learner's counts of env
// steps, training episodes or episode reports (eval episodes included: a final test moves no training count);
// an operator's pause (the learner's heartbeat says paused) holds the watch.
//
//   no progress for warn_after    -> kWarn, once per stall
//   no progress for recover_after -> kRecover, once per stall (then the watch starts over); 0 = never
//
// Not thread-safe: the launcher's supervision loop owns it.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <tuple>

namespace rqf {

// The learner's counters that move while the run makes progress (its control state).
struct RunCounters {
  int64_t env_steps = 0;
  int64_t episodes = 0;
  int64_t episode_reports = 0;
  bool operator==(const RunCounters& o) const {
    return std::tie(env_steps, episodes, episode_reports) == std::tie(o.env_steps, o.episodes, o.episode_reports);
  }
};

class StallWatch {
 public:
  using Clock = std::chrono::steady_clock;
  enum class Verdict { kFine, kWarn, kRecover };

  // REQUIRES: warn_after > 0; recover_after == 0 or > warn_after.
  StallWatch(Clock::duration warn_after, Clock::duration recover_after);

  // The counters as of `now`, and whether the run is paused. Returns kWarn or kRecover when a stall reaches
  // either bound (each once per stall), else kFine.
  Verdict Observe(const RunCounters& counters, bool paused, Clock::time_point now);
  // Progress by decree (a learner just restarted): the watch starts over at `now`.
  void Restart(Clock::time_point now);

  // How long the counters have not moved (0 while paused or progressing).
  Clock::duration stalled_for(Clock::time_point now) const;

 private:
  const Clock::duration warn_after_, recover_after_;
  std::optional<RunCounters> last_;
  Clock::time_point since_{};
  bool warned_ = false;
};

}  // namespace rqf
