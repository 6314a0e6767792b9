// ReplayBuffer: a fixed-capacity ring of JOINT transitions with uniform sampling.
//
// All agents' data of one time step live at one index, so a sampled batch holds, for every agent, the
// observations of the same time steps — which the team loss needs (it sums the agents' Q values of one
// step). Storage is allocated once, proportional to the capacity: per agent an (obs_dim x capacity)
// matrix of observations, one of next observations and an (action_dim x capacity) one of actions,
// plus rewards and terminal flags; no per-transition heap objects. Once full, the oldest transition is
// overwritten.
//
// n-step returns are composed at sampling time from one-step transitions: each stored transition may name
// its successor in the same episode (the next step of the same environment), and Sample follows up to n - 1
// successors, so that the replay keeps one-step data whatever n is. A chain stops at a terminal step, at a
// step without a successor (an episode's time-limit end, a step whose successor has not arrived yet) and at a
// successor already overwritten.
//
// Thread safety: Insert and Sample may be called concurrently (one mutex).
#pragma once

#include <cstdint>
#include <mutex>
#include <span>
#include <vector>

#include "common/eigen_types.h"
#include "common/rng.h"
#include "common/learning/td_update.h"

namespace rqf {

// How Sample composes returns. n = 1: one-step transitions, the batch's bootstrap_discounts stay empty.
struct NStepReturns {
  int n = 1;           // >= 1
  double gamma = 0.99;  // the discount inside the return and of its bootstrap value (gamma^m)
};

// Which replayed transitions of one agent take the value of the applied action at s' instead of the max
// (JointBatch::applied_action_bootstrap; learner.malfunctioned_agent_target APPLIED). A transition is marked
// when the rule is on, its all-time index is at least from_index and, with zero_recorded_action, its recorded
// action for the agent is the zero action (what the actor records under ZERO_ACTION). For an m-step return
// the transition's first step decides: a malfunction changes only between episodes, so its bootstrap state
// s_{t+m} is in the same mode.
struct AppliedActionRule {
  bool on = false;
  bool zero_recorded_action = false;
  int64_t from_index = 0;
};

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
  // bad samples before they get here). `predecessor`: the all-time index of the previous step of the same
  // episode, or -1 (its successor becomes this transition while it is still stored).
  // Returns the all-time index of this transition.
  int64_t Insert(const MatrixRef<float>& observations, const MatrixRef<float>& actions, float reward, bool terminal,
                 const MatrixRef<float>& next_observations, int64_t predecessor = -1);

  // True iff the transition of all-time index `index` is still stored, is not terminal, and its next
  // observations equal `observations` (obs_dim x num_agents) bit for bit: a step that starts there continues
  // its episode.
  bool Continues(int64_t index, const MatrixRef<float>& observations) const;

  // Fills `batch` with batch_size transitions drawn uniformly, with replacement, from those stored; with
  // returns.n > 1, each as the m-step return (m <= n) that starts there: reward sum_{k<m} gamma^k r_{t+k},
  // terminal and next observations of step t+m-1, bootstrap discount gamma^m.
  // First the batch's slots are drawn and their returns composed, then every agent's observations, actions and
  // next observations are gathered from them. The gather is where a large replay costs (each transition ~31
  // random cache lines, a miss each once the storage is far larger than the caches), so it asks for the lines a
  // few slots ahead (docs/BENCHMARKS.md, rqf-bench-replay: half the time of a gather without).
  // `applied`: empty, or one rule per agent; the agents whose rule is on get their marks in
  // batch->applied_action_bootstrap (the others an empty vector; all empty when no rule is on).
  // REQUIRES: size() > 0; applied.size() is 0 or num_agents (dies otherwise).
  void Sample(int batch_size, Rng& rng, JointBatch<float>* batch, const NStepReturns& returns = {},
              std::span<const AppliedActionRule> applied = {}) const;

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
  std::vector<int64_t> successors_;               // (capacity) all-time index of the next step, or -1
                                                  //                                     guarded by mu_
  int64_t inserted_ = 0;                          // guarded by mu_
  // Sample's scratch: the batch's first and last slot of each return (batch_size each).  guarded by mu_
  mutable std::vector<int64_t> sample_first_, sample_last_;

  // batch->applied_action_bootstrap from the rules, for the slots in sample_first_. REQUIRES: mu_ held.
  void MarkAppliedActionsLocked(std::span<const AppliedActionRule> applied, JointBatch<float>* batch) const;
  // Whether all-time index `index` is still stored. REQUIRES: mu_ held.
  bool StoredLocked(int64_t index) const { return index >= 0 && index < inserted_ && index >= inserted_ - capacity_; }
};

}  // namespace rqf
