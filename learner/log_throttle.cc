#include "learner/log_throttle.h"

namespace rqf {

bool LogThrottle::ShouldLog(const std::string& key, Clock::time_point now, int64_t* suppressed) {
  std::lock_guard<std::mutex> lock(mu_);
  Window& window = windows_[key];
  if (window.ever && now - window.last_line < interval_) {
    ++window.suppressed;
    return false;
  }
  if (suppressed != nullptr) *suppressed = window.suppressed;
  window.suppressed = 0;
  window.last_line = now;
  window.ever = true;
  return true;
}

}  // namespace rqf
