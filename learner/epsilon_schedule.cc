#include "learner/epsilon_schedule.h"

#include <algorithm>

namespace rqf {

EpsilonSchedule::EpsilonSchedule(double start, double end, int64_t decay_episodes)
    : start_(start), end_(end), decay_episodes_(std::max<int64_t>(0, decay_episodes)) {}

double EpsilonSchedule::At(int64_t global_episodes) const {
  if (decay_episodes_ == 0 || global_episodes >= decay_episodes_) return end_;
  const double progress = double(std::max<int64_t>(0, global_episodes)) / double(decay_episodes_);
  return start_ + (end_ - start_) * progress;
}

}  // namespace rqf
