#include "common/learning/observation_normalizer.h"

#include <cmath>
#include <cstdlib>
#include <utility>

#include <spdlog/spdlog.h>

namespace rqf {

ObservationNormalizer::ObservationNormalizer(int num_agents, int observation_dim)
    : observation_dim_(observation_dim), statistics_(size_t(num_agents)) {
  Clear();
}

void ObservationNormalizer::Clear() {
  for (Statistics& s : statistics_) {
    s.count = 0;
    s.mean.assign(size_t(observation_dim_), 0.0);
    s.m2.assign(size_t(observation_dim_), 0.0);
  }
}

void ObservationNormalizer::Observe(const MatrixRef<float>& joint_observation) {
  if (joint_observation.rows() != observation_dim_ || joint_observation.cols() != num_agents()) {
    spdlog::critical("ObservationNormalizer::Observe: ({} x {}), expected ({} x {})", joint_observation.rows(),
                     joint_observation.cols(), observation_dim_, num_agents());
    std::abort();
  }
  for (int j = 0; j < num_agents(); ++j) {
    Statistics& s = statistics_[size_t(j)];
    ++s.count;
    const double n = double(s.count);
    for (int i = 0; i < observation_dim_; ++i) {
      const double x = joint_observation(i, j);
      const double delta = x - s.mean[size_t(i)];
      s.mean[size_t(i)] += delta / n;
      s.m2[size_t(i)] += delta * (x - s.mean[size_t(i)]);
    }
  }
}

void ObservationNormalizer::Merge(const ObservationNormalizer& other) {
  for (int j = 0; j < num_agents(); ++j) {
    Statistics& a = statistics_[size_t(j)];
    const Statistics& b = other.statistics_[size_t(j)];
    if (b.count == 0) continue;
    const double na = double(a.count), nb = double(b.count), n = na + nb;
    for (int i = 0; i < observation_dim_; ++i) {
      const double delta = b.mean[size_t(i)] - a.mean[size_t(i)];
      a.mean[size_t(i)] += delta * nb / n;
      a.m2[size_t(i)] += b.m2[size_t(i)] + delta * delta * na * nb / n;
    }
    a.count += b.count;
  }
}

Vector<float> ObservationNormalizer::Mean(int agent) const {
  const Statistics& s = statistics_[size_t(agent)];
  Vector<float> mean = Vector<float>::Zero(observation_dim_);
  if (s.count < 2) return mean;
  for (int i = 0; i < observation_dim_; ++i) mean[i] = float(s.mean[size_t(i)]);
  return mean;
}

Vector<float> ObservationNormalizer::InverseScale(int agent) const {
  const Statistics& s = statistics_[size_t(agent)];
  Vector<float> inverse_scale = Vector<float>::Ones(observation_dim_);
  if (s.count < 2) return inverse_scale;
  for (int i = 0; i < observation_dim_; ++i) {
    const double variance = s.m2[size_t(i)] / double(s.count);
    inverse_scale[i] = float(1.0 / std::sqrt(variance + kVarianceFloor));
  }
  return inverse_scale;
}

void ObservationNormalizer::Normalize(int agent, Matrix<float>* observations) const {
  const Vector<float> mean = Mean(agent), inverse_scale = InverseScale(agent);
  observations->colwise() -= mean;
  observations->array().colwise() *= inverse_scale.array();
}

std::vector<float> ObservationNormalizer::FoldIntoFirstLayer(int agent, const MlpSpec& spec,
                                                              std::span<const float> trained) const {
  if (spec.input_dim != observation_dim_ || int64_t(trained.size()) != spec.num_parameters()) {
    spdlog::critical("ObservationNormalizer::FoldIntoFirstLayer: input_dim {} (expected {}), {} parameters "
                     "(expected {})",
                     spec.input_dim, observation_dim_, trained.size(), spec.num_parameters());
    std::abort();
  }
  std::vector<float> policy(trained.begin(), trained.end());
  const int out = spec.layer_output(0), in = spec.input_dim;
  // Layout: W_0 (out x in, column-major) at 0, then b_0 (out).
  Eigen::Map<Matrix<float>> w(policy.data(), out, in);
  Eigen::Map<Vector<float>> b(policy.data() + int64_t(out) * in, out);
  const Vector<float> mean = Mean(agent), inverse_scale = InverseScale(agent);
  w = w * inverse_scale.asDiagonal();
  b -= w * mean;
  return policy;
}

std::string ObservationNormalizer::SetStatistics(int agent, Statistics statistics) {
  if (agent < 0 || agent >= num_agents()) return "agent " + std::to_string(agent) + " out of range";
  if (statistics.count < 0) return "negative count " + std::to_string(statistics.count);
  if (int(statistics.mean.size()) != observation_dim_ || int(statistics.m2.size()) != observation_dim_) {
    return "mean and m2 of " + std::to_string(statistics.mean.size()) + " and " +
           std::to_string(statistics.m2.size()) + " inputs, expected " + std::to_string(observation_dim_);
  }
  for (int i = 0; i < observation_dim_; ++i) {
    if (!std::isfinite(statistics.mean[size_t(i)]) || !std::isfinite(statistics.m2[size_t(i)]) ||
        statistics.m2[size_t(i)] < 0) {
      return "input " + std::to_string(i) + ": mean " + std::to_string(statistics.mean[size_t(i)]) + ", m2 " +
             std::to_string(statistics.m2[size_t(i)]);
    }
  }
  statistics_[size_t(agent)] = std::move(statistics);
  return "";
}

}  // namespace rqf
