// ObservationNormalizer: the running mean and variance of each agent's observation, input by input, for
// network.observation_normalization (not in the paper).
//
// The learner trains each agent's network on x' = (x - mean) / s, s = sqrt(var + kVarianceFloor), with the
// statistics of every observation it has accepted so far. Actors and exported policies never see the
// statistics: the normalisation is affine, so it folds into the first layer,
//   W_0 x' + b_0 = (W_0 diag(1/s)) x + (b_0 - W_0 diag(1/s) mean),
// and the folded parameters act on raw observations exactly as the trained ones act on normalised ones.
//
// The floor keeps an input that has been (almost) constant — a fixed joint, a held contact — from being
// multiplied by 1 / sqrt(var) ~ 1e3 when it starts to move; 0.01 is a variance of (0.1)^2, small beside the
// Ant's joint angles (rad) and velocities (rad/s). Before two observations of an agent exist, its
// normalisation is the identity.
//
// Statistics are Welford's sums in double; two normalisers combine exactly (Chan et al.'s parallel update),
// which lets the learner gather observations on its ingest thread and fold them in at an update.
// Not thread-safe: one owner, or the owner's lock.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/eigen_types.h"
#include "common/learning/mlp.h"

namespace rqf {

class ObservationNormalizer {
 public:
  static constexpr double kVarianceFloor = 0.01;

  // Welford's sums of one agent's observations.
  struct Statistics {
    int64_t count = 0;
    std::vector<double> mean;  // (obs_dim)
    std::vector<double> m2;    // (obs_dim) sum of squared deviations from the mean
  };

  ObservationNormalizer(int num_agents, int observation_dim);

  int num_agents() const { return static_cast<int>(statistics_.size()); }
  int observation_dim() const { return observation_dim_; }

  // One joint observation: (observation_dim x num_agents), agent j's in column j.
  void Observe(const MatrixRef<float>& joint_observation);
  // Adds `other`'s observations (same shape), as if they had been observed here. Clears nothing.
  void Merge(const ObservationNormalizer& other);
  void Clear();

  // (observation_dim x batch) of agent `agent`, normalised in place.
  void Normalize(int agent, Matrix<float>* observations) const;

  // The parameters (spec's layout, common/learning/mlp.h) of a network trained on agent `agent`'s normalised
  // inputs, with the normalisation folded into its first layer: they act on raw observations.
  // REQUIRES: spec.input_dim == observation_dim(), trained.size() == spec.num_parameters().
  std::vector<float> FoldIntoFirstLayer(int agent, const MlpSpec& spec, std::span<const float> trained) const;

  const Statistics& statistics(int agent) const { return statistics_[agent]; }
  // Empty if set, else why not (a wrong length, a negative count or sum, a non-finite value).
  std::string SetStatistics(int agent, Statistics statistics);

  // x' = (x - mean) * inverse_scale, per input (float, as applied).
  Vector<float> Mean(int agent) const;
  Vector<float> InverseScale(int agent) const;

 private:
  int observation_dim_;
  std::vector<Statistics> statistics_;
};

}  // namespace rqf
