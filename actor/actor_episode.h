// ActorEpisode: what an actor reports about one finished episode, in plain values, and its conversion to
// the wire's rqf::EpisodeReport. Kept apart from the worker so that the code that steps the Ant does not
// depend on the generated DDS headers.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "actor/actor_sink.h"

namespace rqf {

struct ActorEpisode {
  std::string run_id;
  uint32_t actor_id = 0;
  bool eval = false;            // role: eval (true) or train
  uint64_t policy_version = 0;  // the weights that acted (the pinned version for eval)
  uint64_t eval_round_id = 0;   // eval only, else 0
  double episode_return = 0;    // sum of team rewards
  int length = 0;               // env steps that produced a transition
  bool flipped = false;
  bool malfunction_in_force = false;
  // Reward terms summed over the episode; control cost and flip penalty as positive numbers.
  double stable = 0, forward = 0, control_cost = 0, flip_penalty = 0;
  std::vector<float> trajectory_xy;  // (length x 2) torso x, y in m; eval episodes only
};

// Builds the episode's EpisodeReport (global_episode -1: the learner counts) and offers it to `sink`;
// returns what Send returned.
bool SendEpisodeReport(const ActorEpisode& episode, ActorSink& sink);

}  // namespace rqf
