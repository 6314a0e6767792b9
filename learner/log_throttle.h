// LogThrottle: at most one log line per key per interval, so that a flood of bad samples (a foreign
// participant publishing garbage at kHz) costs counters, not a disk full of identical warnings.
//
// Each key (e.g. a rejection reason) has its own window. ShouldLog(key, now) returns true for the first
// event of a window and tells how many events of that key were suppressed since the last line, so the line
// can say "(N more since last report)".
//
// Thread safety: all methods may be called concurrently.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>

namespace rqf {

class LogThrottle {
 public:
  using Clock = std::chrono::steady_clock;

  explicit LogThrottle(Clock::duration interval = std::chrono::seconds(5)) : interval_(interval) {}

  // True iff a line for `key` should be written now; then *suppressed (if not null) is the number of
  // events of `key` that were not logged since the previous line.
  bool ShouldLog(const std::string& key, Clock::time_point now, int64_t* suppressed);
  bool ShouldLog(const std::string& key, int64_t* suppressed) {
    return ShouldLog(key, Clock::now(), suppressed);
  }

 private:
  struct Window {
    Clock::time_point last_line;
    int64_t suppressed = 0;
    bool ever = false;
  };
  const Clock::duration interval_;
  std::mutex mu_;
  std::map<std::string, Window> windows_;  // guarded by mu_
};

}  // namespace rqf
