#include "learner/rate_limiter.h"

#include <algorithm>

namespace rqf {

RateLimiter::RateLimiter(const RateLimiterOptions& options) : options_(options) {}

int64_t RateLimiter::AllowedLocked() const {
  if (inserted_ < options_.warmup_env_steps) return 0;
  if (options_.asynchronous) return std::numeric_limits<int64_t>::max();
  return (inserted_ - options_.warmup_env_steps) / options_.env_steps_per_update;
}

void RateLimiter::OnInserted(int64_t n) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    inserted_ += n;
  }
  cv_.notify_all();
}

void RateLimiter::OnUpdated() {
  std::lock_guard<std::mutex> lock(mu_);
  ++updates_;
}

int64_t RateLimiter::PendingUpdates() const {
  std::lock_guard<std::mutex> lock(mu_);
  return std::max<int64_t>(0, AllowedLocked() - updates_);
}

bool RateLimiter::WaitForPendingUpdate(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mu_);
  return cv_.wait_for(lock, timeout, [&] { return AllowedLocked() > updates_; });
}

int64_t RateLimiter::InsertCredit() const {
  if (options_.asynchronous) return std::numeric_limits<int64_t>::max();
  std::lock_guard<std::mutex> lock(mu_);
  const int64_t limit =
      options_.warmup_env_steps + (updates_ + options_.slack_updates) * options_.env_steps_per_update;
  return std::max<int64_t>(0, limit - inserted_);
}

int64_t RateLimiter::inserted() const {
  std::lock_guard<std::mutex> lock(mu_);
  return inserted_;
}

int64_t RateLimiter::updates() const {
  std::lock_guard<std::mutex> lock(mu_);
  return updates_;
}

void RateLimiter::Restore(int64_t inserted, int64_t updates) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    inserted_ = inserted;
    updates_ = updates;
  }
  cv_.notify_all();
}

}  // namespace rqf
