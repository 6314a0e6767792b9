#include "learner/replay_buffer.h"

#include <cstdlib>

#include <spdlog/spdlog.h>

namespace rqf {

ReplayBuffer::ReplayBuffer(int64_t capacity, const ReplayShape& shape) : capacity_(capacity), shape_(shape) {
  if (capacity < 1 || shape.num_agents < 1 || shape.observation_dim < 1 || shape.action_dim < 1) {
    spdlog::critical("ReplayBuffer: capacity {} and shape {}x{}x{} must all be >= 1", capacity, shape.num_agents,
                     shape.observation_dim, shape.action_dim);
    std::abort();
  }
  for (int j = 0; j < shape.num_agents; ++j) {
    observations_.emplace_back(shape.observation_dim, capacity);
    actions_.emplace_back(shape.action_dim, capacity);
    next_observations_.emplace_back(shape.observation_dim, capacity);
  }
  rewards_.resize(capacity);
  terminals_.resize(capacity);
}

void ReplayBuffer::Insert(const MatrixRef<float>& observations, const MatrixRef<float>& actions, float reward,
                          bool terminal, const MatrixRef<float>& next_observations) {
  if (observations.rows() != shape_.observation_dim || observations.cols() != shape_.num_agents ||
      next_observations.rows() != shape_.observation_dim || next_observations.cols() != shape_.num_agents ||
      actions.rows() != shape_.action_dim || actions.cols() != shape_.num_agents) {
    spdlog::critical("ReplayBuffer::Insert: wrong shapes (the caller must validate)");
    std::abort();
  }
  std::lock_guard<std::mutex> lock(mu_);
  const int64_t i = inserted_ % capacity_;
  for (int j = 0; j < shape_.num_agents; ++j) {
    observations_[j].col(i) = observations.col(j);
    actions_[j].col(i) = actions.col(j);
    next_observations_[j].col(i) = next_observations.col(j);
  }
  rewards_[i] = reward;
  terminals_[i] = terminal ? 1.0f : 0.0f;
  ++inserted_;
}

void ReplayBuffer::Sample(int batch_size, Rng& rng, JointBatch<float>* batch) const {
  std::lock_guard<std::mutex> lock(mu_);
  const int64_t n = std::min(inserted_, capacity_);
  if (n == 0) {
    spdlog::critical("ReplayBuffer::Sample on an empty buffer");
    std::abort();
  }
  if (batch->num_agents() != shape_.num_agents || batch->batch_size() != batch_size ||
      batch->observations[0].rows() != shape_.observation_dim) {
    batch->Resize(shape_.num_agents, shape_.observation_dim, shape_.action_dim, batch_size);
  }
  for (int b = 0; b < batch_size; ++b) {
    const int64_t i = static_cast<int64_t>(rng.UniformInt(static_cast<uint64_t>(n)));
    for (int j = 0; j < shape_.num_agents; ++j) {
      batch->observations[j].col(b) = observations_[j].col(i);
      batch->actions[j].col(b) = actions_[j].col(i);
      batch->next_observations[j].col(b) = next_observations_[j].col(i);
    }
    batch->rewards[b] = rewards_[i];
    batch->terminals[b] = terminals_[i];
  }
}

int64_t ReplayBuffer::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return std::min(inserted_, capacity_);
}

int64_t ReplayBuffer::inserted() const {
  std::lock_guard<std::mutex> lock(mu_);
  return inserted_;
}

int64_t ReplayBuffer::memory_bytes() const {
  const int64_t per_transition =
      shape_.num_agents * (2 * shape_.observation_dim + shape_.action_dim) + 2;  // floats
  return per_transition * capacity_ * int64_t(sizeof(float));
}

}  // namespace rqf
