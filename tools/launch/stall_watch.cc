#include "tools/launch/stall_watch.h"

namespace rqf {

StallWatch::StallWatch(Clock::duration warn_after, Clock::duration recover_after)
    : warn_after_(warn_after), recover_after_(recover_after) {}

void StallWatch::Restart(Clock::time_point now) {
  last_.reset();
  since_ = now;
  warned_ = false;
}

StallWatch::Verdict StallWatch::Observe(const RunCounters& counters, bool paused, Clock::time_point now) {
  if (paused || !last_ || !(counters == *last_)) {
    last_ = counters;
    since_ = now;
    warned_ = false;
    return Verdict::kFine;
  }
  const Clock::duration stalled = now - since_;
  if (recover_after_ > Clock::duration::zero() && stalled >= recover_after_) {
    Restart(now);
    last_ = counters;
    return Verdict::kRecover;
  }
  if (!warned_ && stalled >= warn_after_) {
    warned_ = true;
    return Verdict::kWarn;
  }
  return Verdict::kFine;
}

StallWatch::Clock::duration StallWatch::stalled_for(Clock::time_point now) const {
  return last_ ? now - since_ : Clock::duration::zero();
}

}  // namespace rqf
