// ReplayBuffer: a fixed-capacity ring of JOINT transitions with uniform sampling.
//
// All agents' data of one time step live at one index, so a sampled batch holds, for every agent, the
// observations of the same time steps — which the team loss needs (it sums the agents' Q values of one
// step). Storage is allocated once, proportional to the capacity: per agent an (obs_dim x capacity)
// matrix of observations, one of next observations and an (action_dim x capacity) one of actions,
// plus rewards and terminal flags; no per-transition heap objects. Once full, the oldest transition is
// overwritten.
//
// Thread safety: Insert and Sample may be called concurrently (one mutex).
#pragma once

#include <cstdint>
#include <mutex>
#include <vector>

#include "common/eigen_types.h"
#include "common/rng.h"
#include "common/learning/td_update.h"

namespace rqf {

struct ReplayShape {
  int num_agents = 4;
  int observation_dim = 42;
  int action_dim = 2;
};

class ReplayBuffer {
 public:
  // REQUIRES: capacity >= 1 and every dimension >= 1 (dies otherwise).
  ReplayBuffer(int64_t capacity, const ReplayShape& shape);

  // One joint transition. observations and next_observations: (obs_dim x num_agents), one column per
  // agent; actions: (action_dim x num_agents). terminal: the step ended in a terminal state (a flip),
  // not at the time limit. The caller has validated shapes and values (the learner rejects and counts
  // bad samples before they get here).
  void Insert(const MatrixRef<float>& observations, const MatrixRef<float>& actions, float reward, bool terminal,
              const MatrixRef<float>& next_observations);

  // Fills `batch` with batch_size transitions drawn uniformly, with replacement, from those stored.
  // REQUIRES: size() > 0.
  void Sample(int batch_size, Rng& rng, JointBatch<float>* batch) const;

  int64_t capacity() const { return capacity_; }
  int64_t size() const;
  int64_t inserted() const;  // all-time count, including overwritten ones
  const ReplayShape& shape() const { return shape_; }
  // Bytes held by the storage.
  int64_t memory_bytes() const;

 private:
  friend class ReplaySnapshot;  // learner/replay_snapshot.h: reads and restores the storage for checkpoints

  const int64_t capacity_;
  const ReplayShape shape_;
  mutable std::mutex mu_;
  std::vector<Matrix<float>> observations_;       // per agent (obs_dim x capacity)     guarded by mu_
  std::vector<Matrix<float>> actions_;            // per agent (action_dim x capacity)  guarded by mu_
  std::vector<Matrix<float>> next_observations_;  // per agent (obs_dim x capacity)     guarded by mu_
  Vector<float> rewards_;                         // (capacity)                          guarded by mu_
  Vector<float> terminals_;                       // (capacity), 1 or 0                  guarded by mu_
  int64_t inserted_ = 0;                          // guarded by mu_
};

}  // namespace rqf
