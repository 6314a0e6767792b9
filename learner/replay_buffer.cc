#include "learner/replay_buffer.h"

#include <algorithm>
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
  successors_.assign(size_t(capacity), -1);
}

int64_t ReplayBuffer::Insert(const MatrixRef<float>& observations, const MatrixRef<float>& actions, float reward,
                             bool terminal, const MatrixRef<float>& next_observations, int64_t predecessor) {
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
  successors_[size_t(i)] = -1;
  const int64_t index = inserted_++;
  // The predecessor's slot may have just been overwritten by this very insert (capacity 1).
  if (StoredLocked(predecessor) && predecessor != index) successors_[size_t(predecessor % capacity_)] = index;
  return index;
}

bool ReplayBuffer::Continues(int64_t index, const MatrixRef<float>& observations) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (!StoredLocked(index)) return false;
  const int64_t i = index % capacity_;
  if (terminals_[i] != 0.0f) return false;
  for (int j = 0; j < shape_.num_agents; ++j) {
    if (next_observations_[j].col(i) != observations.col(j)) return false;
  }
  return true;
}

namespace {

// Asks for the cache lines of `count` floats from `values` on.
inline void PrefetchFloats(const float* values, int count) {
  const char* begin = reinterpret_cast<const char*>(values);
  const char* end = reinterpret_cast<const char*>(values + count);
  for (const char* p = begin; p < end; p += 64) __builtin_prefetch(p);
  __builtin_prefetch(end - 1);
}

// How many slots ahead of the one being copied the gather asks for its lines: enough to cover a miss's latency
// with the copies of the slots between, few enough that the lines are still there when used.
constexpr int kPrefetchAhead = 8;

}  // namespace

void ReplayBuffer::Sample(int batch_size, Rng& rng, JointBatch<float>* batch, const NStepReturns& returns,
                          std::span<const AppliedActionRule> applied) const {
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
  if (returns.n > 1) {
    batch->bootstrap_discounts.resize(batch_size);
  } else {
    batch->bootstrap_discounts.resize(0);
  }
  if (!applied.empty() && int(applied.size()) != shape_.num_agents) {
    spdlog::critical("ReplayBuffer::Sample: {} applied-action rules for {} agents", applied.size(),
                     shape_.num_agents);
    std::abort();
  }
  sample_first_.resize(size_t(batch_size));
  sample_last_.resize(size_t(batch_size));
  // The slots and their returns, in the rng's order.
  for (int b = 0; b < batch_size; ++b) {
    const int64_t i = static_cast<int64_t>(rng.UniformInt(static_cast<uint64_t>(n)));
    // The return from slot i along its episode: `last` is the slot of its m-th step.
    int64_t last = i;
    double reward = rewards_[i];
    double discount = returns.gamma;  // gamma^m
    for (int m = 1; m < returns.n && terminals_[last] == 0.0f; ++m) {
      const int64_t next = successors_[size_t(last)];
      if (!StoredLocked(next)) break;
      last = next % capacity_;
      reward += discount * rewards_[last];
      discount *= returns.gamma;
    }
    sample_first_[size_t(b)] = i;
    sample_last_[size_t(b)] = last;
    batch->rewards[b] = float(reward);
    batch->terminals[b] = terminals_[last];
    if (returns.n > 1) batch->bootstrap_discounts[b] = float(discount);
  }
  // Every agent's columns of those slots.
  for (int j = 0; j < shape_.num_agents; ++j) {
    const Matrix<float>& observations = observations_[size_t(j)];
    const Matrix<float>& actions = actions_[size_t(j)];
    const Matrix<float>& next_observations = next_observations_[size_t(j)];
    const int obs_dim = shape_.observation_dim, action_dim = shape_.action_dim;
    for (int b = 0; b < batch_size; ++b) {
      if (b + kPrefetchAhead < batch_size) {
        const int64_t first = sample_first_[size_t(b + kPrefetchAhead)];
        const int64_t last = sample_last_[size_t(b + kPrefetchAhead)];
        PrefetchFloats(observations.col(first).data(), obs_dim);
        PrefetchFloats(actions.col(first).data(), action_dim);
        PrefetchFloats(next_observations.col(last).data(), obs_dim);
      }
      batch->observations[size_t(j)].col(b) = observations.col(sample_first_[size_t(b)]);
      batch->actions[size_t(j)].col(b) = actions.col(sample_first_[size_t(b)]);
      batch->next_observations[size_t(j)].col(b) = next_observations.col(sample_last_[size_t(b)]);
    }
  }
  MarkAppliedActionsLocked(applied, batch);
}

void ReplayBuffer::MarkAppliedActionsLocked(std::span<const AppliedActionRule> applied,
                                            JointBatch<float>* batch) const {
  auto& marks = batch->applied_action_bootstrap;
  const bool any =
      std::any_of(applied.begin(), applied.end(), [](const AppliedActionRule& rule) { return rule.on; });
  if (!any) {
    marks.clear();
    return;
  }
  const int batch_size = batch->batch_size();
  marks.resize(size_t(shape_.num_agents));
  for (int j = 0; j < shape_.num_agents; ++j) {
    const AppliedActionRule& rule = applied[size_t(j)];
    if (!rule.on) {
      marks[size_t(j)].resize(0);
      continue;
    }
    marks[size_t(j)].resize(batch_size);
    for (int b = 0; b < batch_size; ++b) {
      const int64_t slot = sample_first_[size_t(b)];
      // The all-time index held by `slot`: the newest one that maps to it.
      const int64_t index = inserted_ - 1 - ((inserted_ - 1 - slot) % capacity_);
      bool marked = index >= rule.from_index;
      if (marked && rule.zero_recorded_action) marked = (actions_[size_t(j)].col(slot).array() == 0.0f).all();
      marks[size_t(j)][b] = marked ? 1.0f : 0.0f;
    }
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
