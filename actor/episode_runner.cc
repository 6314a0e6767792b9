#include "actor/episode_runner.h"

namespace rqf {

EpisodeRunner::EpisodeRunner(AntEnv* env, ActingPolicy* policy, uint64_t seed, bool record_trajectory)
    : env_(env), policy_(policy), rng_(seed), record_trajectory_(record_trajectory),
      observations_(kObsDim, kNumAgents) {}

std::optional<EpisodeSummary> EpisodeRunner::Step(const ExplorationOptions& exploration, bool greedy,
                                                  std::vector<Transition>* transitions) {
  if (!in_episode_ || env_->episode_over()) BeginEpisode();
  const JointObservation& s = env_->observations();
  for (int j = 0; j < kNumAgents; ++j) {
    for (int k = 0; k < kObsDim; ++k) observations_(k, j) = s[j][k];
  }
  if (greedy) {
    policy_->Greedy(observations_, rng_, &actions_);
  } else {
    policy_->Act(observations_, exploration, rng_, &actions_);
  }
  JointAction action;
  for (int j = 0; j < kNumAgents; ++j) {
    for (int k = 0; k < kActionDim; ++k) action[j][k] = actions_(k, j);
  }
  Transition t;
  t.observations = s;  // copy before the step overwrites the env's observations
  const StepResult result = env_->Step(action);

  current_.length = result.step;
  current_.reward_sums.stable += result.reward.stable;
  if (!result.upside_down) {  // a flip step's reward is the flip penalty alone
    current_.reward_sums.forward += result.reward.forward;
    current_.reward_sums.ctrl_cost += result.reward.ctrl_cost;
  }
  current_.reward_sums.flip += result.reward.flip;
  current_.reward_sums.total += result.reward.total;
  current_.episode_return += result.reward.total;
  if (record_trajectory_) current_.trajectory_xy.push_back({float(result.torso_x), float(result.torso_y)});

  if (result.diverged) {
    current_.diverged = true;
  } else if (transitions) {
    t.actions = result.recorded_action;
    t.reward = float(result.reward.total);
    t.terminal = result.terminal;
    t.truncated = result.truncated;
    t.next_observations = result.observations;
    transitions->push_back(t);
  }
  if (!result.done()) return std::nullopt;
  current_.flipped = result.upside_down;
  in_episode_ = false;
  return std::move(current_);
}

const JointObservation& EpisodeRunner::BeginEpisode() {
  env_->Reset();
  current_ = EpisodeSummary{};
  in_episode_ = true;
  return env_->observations();
}

EpisodeSummary EpisodeRunner::RunEpisode(const ExplorationOptions& exploration, bool greedy,
                                         std::vector<Transition>* transitions) {
  in_episode_ = false;
  for (;;) {
    if (auto summary = Step(exploration, greedy, transitions)) return *summary;
  }
}

}  // namespace rqf
