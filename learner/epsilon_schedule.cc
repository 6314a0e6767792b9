#include "learner/epsilon_schedule.h"

#include <algorithm>
#include <cmath>

namespace rqf {

EpsilonSchedule::EpsilonSchedule(double start, double end, int64_t decay_episodes)
    : start_(start), end_(end), decay_episodes_(std::max<int64_t>(0, decay_episodes)) {}

EpsilonSchedule::EpsilonSchedule(const config::ExplorationConfig& exploration)
    : EpsilonSchedule(exploration.epsilon_start(), exploration.epsilon_end(), exploration.epsilon_decay_episodes()) {
  if (exploration.epsilon_schedule() == config::ExplorationConfig::INVERSE_POWER) {
    inverse_power_ = exploration.inverse_power();
  }
}

EpsilonSchedule EpsilonSchedule::InversePower(double start, double end, double p) {
  EpsilonSchedule schedule(start, end, 0);
  schedule.inverse_power_ = p;
  return schedule;
}

double EpsilonSchedule::At(int64_t global_episodes) const {
  const int64_t episodes = std::max<int64_t>(0, global_episodes);
  if (inverse_power_ > 0) {
    // The authors count episodes from 1: the first episode explores with epsilon 1 (then the clamp).
    const double epsilon = std::pow(double(episodes + 1), -1.0 / inverse_power_);
    return std::clamp(epsilon, end_, start_);
  }
  if (decay_episodes_ == 0 || episodes >= decay_episodes_) return end_;
  const double progress = double(episodes) / double(decay_episodes_);
  return start_ + (end_ - start_) * progress;
}

}  // namespace rqf
