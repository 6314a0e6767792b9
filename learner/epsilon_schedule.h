// EpsilonSchedule: the exploration rate of train actors as a function of the learner's global training
// episode count.
//   LINEAR (paper's shape, "decreased linearly"): epsilon_start at episode 0 falling linearly to epsilon_end
//     at epsilon_decay_episodes, constant afterwards.
//   INVERSE_POWER (the authors' code): 1 / (episode + 1)^(1/p), held inside [epsilon_end, epsilon_start].
#pragma once

#include <cstdint>

#include "idl/config.pb.h"

namespace rqf {

class EpsilonSchedule {
 public:
  // The linear schedule.
  EpsilonSchedule(double start, double end, int64_t decay_episodes);
  explicit EpsilonSchedule(const config::ExplorationConfig& exploration);

  // The inverse-power schedule with exponent 1/p, p > 0.
  static EpsilonSchedule InversePower(double start, double end, double p);

  // epsilon after `global_episodes` finished training episodes. Linear with decay_episodes = 0:
  // epsilon_end always.
  double At(int64_t global_episodes) const;

 private:
  double start_;
  double end_;
  int64_t decay_episodes_;
  double inverse_power_ = 0;  // > 0: the inverse-power schedule
};

}  // namespace rqf
