// EpsilonSchedule: the exploration rate of train actors as a function of the learner's global training
// episode count — linear decay from epsilon_start at episode 0 to epsilon_end at epsilon_decay_episodes,
// constant afterwards (the paper: "decreased linearly"; the numbers are the config's).
#pragma once

#include <cstdint>

#include "idl/config.pb.h"

namespace rqf {

class EpsilonSchedule {
 public:
  EpsilonSchedule(double start, double end, int64_t decay_episodes);
  explicit EpsilonSchedule(const config::ExplorationConfig& exploration)
      : EpsilonSchedule(exploration.epsilon_start(), exploration.epsilon_end(),
                        exploration.epsilon_decay_episodes()) {}

  // epsilon after `global_episodes` finished training episodes. decay_episodes = 0: epsilon_end always.
  double At(int64_t global_episodes) const;

 private:
  double start_;
  double end_;
  int64_t decay_episodes_;
};

}  // namespace rqf
