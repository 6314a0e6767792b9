// EpisodeRunner: plays Ant episodes with the acting policy and records what an actor sends.
//
// Data flow per Step: the env's current observations -> ActingPolicy (greedy, or epsilon-greedy plus
// Gaussian noise) -> AntEnv::Step -> one Transition (s, recorded a, r, terminal, truncated, s') -> on the
// episode's last step, an EpisodeSummary. The next Step resets the env first. A step on which MuJoCo
// diverged yields no transition (its s' is not a physical state) and ends the episode as truncated.
//
// Thread safety: one runner per thread; it owns neither the env nor the policy.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "actor/acting_policy.h"
#include "actor/ant_env.h"
#include "common/rng.h"

namespace rqf {

// One joint transition in the layout the replay and the wire use.
struct Transition {
  JointObservation observations{};       // s, per agent
  JointAction actions{};                 // the recorded action (zeros for a zero_action leg)
  float reward = 0.0f;                   // team reward
  bool terminal = false;                 // the ant ended upside down: no bootstrapping
  bool truncated = false;                // time limit: bootstrap from s'
  JointObservation next_observations{};  // s', per agent
};

struct EpisodeSummary {
  double episode_return = 0.0;  // sum of team rewards
  int length = 0;               // env steps
  bool flipped = false;         // ended upside down
  bool diverged = false;        // ended by a MuJoCo bad state
  RewardTerms reward_sums;      // each term summed over the episode (total = episode_return)
  std::vector<std::array<float, 2>> trajectory_xy;  // torso (x, y) after each step, if recorded
};

class EpisodeRunner {
 public:
  // REQUIRES: env and policy outlive the runner. `record_trajectory`: keep the torso's x-y path.
  EpisodeRunner(AntEnv* env, ActingPolicy* policy, uint64_t seed, bool record_trajectory = false);

  // One env step. Appends its transition to *transitions (unless the step diverged) and returns the
  // episode's summary when this step ended it.
  std::optional<EpisodeSummary> Step(const ExplorationOptions& exploration, bool greedy,
                                     std::vector<Transition>* transitions);

  // Starts an episode now and returns s_0; Step starts one by itself when none is running. For callers that
  // look at the initial state before the first step (a renderer).
  const JointObservation& BeginEpisode();

  // Plays one whole episode (resetting first) and returns its summary.
  EpisodeSummary RunEpisode(const ExplorationOptions& exploration, bool greedy, std::vector<Transition>* transitions);

  bool in_episode() const { return in_episode_; }
  // The running episode so far (its return, length and reward terms up to the last step).
  const EpisodeSummary& current() const { return current_; }
  Rng& rng() { return rng_; }

 private:
  AntEnv* env_;
  ActingPolicy* policy_;
  Rng rng_;
  bool record_trajectory_;
  bool in_episode_ = false;
  EpisodeSummary current_;
  Matrix<float> observations_;  // (obs_dim x num_agents)
  Matrix<float> actions_;       // (action_dim x num_agents)
};

}  // namespace rqf
