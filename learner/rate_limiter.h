// RateLimiter: holds the update-to-data ratio of the paper whatever the number of actors.
//
// The paper runs one update (of batch 512) per 10 env steps, after a warm-up. With many actors the
// learner could fall behind (fewer updates per transition than the paper) or, with few, run ahead.
// Like Reverb's SampleToInsertRatio limiter, this keeps
//     updates_allowed(inserted) = floor((inserted - warmup) / env_steps_per_update)   (0 before warm-up)
// and lets actors insert only while the learner is at most `slack_updates` updates behind:
//     insert_limit = warmup + (updates_done + slack_updates) * env_steps_per_update.
// The learner publishes `insert_credit() = insert_limit - inserted` (in env steps) on the control topic;
// actors stop stepping when the credit is spent. In asynchronous mode the actors are never throttled and
// the learner updates whenever at least the warm-up has been inserted, as fast as it can.
//
// Thread safety: all methods may be called concurrently.
#pragma once

#include <condition_variable>
#include <chrono>
#include <cstdint>
#include <limits>
#include <mutex>

namespace rqf {

struct RateLimiterOptions {
  int64_t env_steps_per_update = 10;  // the paper's
  int64_t warmup_env_steps = 0;       // no update before this many inserts
  int64_t slack_updates = 10;         // how far (in updates) the learner may fall behind the actors
  bool asynchronous = false;          // true: never throttle the actors
};

class RateLimiter {
 public:
  explicit RateLimiter(const RateLimiterOptions& options);

  const RateLimiterOptions& options() const { return options_; }

  // Records n inserted env steps (joint transitions).
  void OnInserted(int64_t n);
  // Records one finished update.
  void OnUpdated();

  // How many more updates the learner may run now.
  int64_t PendingUpdates() const;
  // Waits up to `timeout` until PendingUpdates() > 0; returns whether it is.
  bool WaitForPendingUpdate(std::chrono::milliseconds timeout);

  // Env steps the actors may still send (INT64_MAX in asynchronous mode; may be 0, never negative).
  int64_t InsertCredit() const;

  int64_t inserted() const;
  int64_t updates() const;

  // Restores counters (after a checkpoint).
  void Restore(int64_t inserted, int64_t updates);

 private:
  int64_t AllowedLocked() const;

  const RateLimiterOptions options_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  int64_t inserted_ = 0;  // guarded by mu_
  int64_t updates_ = 0;   // guarded by mu_
};

}  // namespace rqf
