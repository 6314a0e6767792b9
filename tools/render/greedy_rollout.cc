#include "tools/render/greedy_rollout.h"

#include <fmt/core.h>

#include <cmath>
#include <span>

#include "actor/acting_policy.h"
#include "actor/actor_worker.h"
#include "actor/ant_env.h"
#include "actor/checkpoint_policy.h"
#include "common/config/learning_specs.h"
#include "learner/experiment_schedule.h"

namespace rqf {
namespace {

MalfunctionSpec EnvMalfunction(const config::MalfunctionConfig& m) {
  switch (m.mode()) {
    case config::MalfunctionConfig::ZERO_ACTION:
      return MalfunctionSpec::ZeroAction();
    case config::MalfunctionConfig::LOCKED_JOINT:
      return MalfunctionSpec::LockedJoint();
    case config::MalfunctionConfig::NOISY:
      return MalfunctionSpec::Noisy(m.sigma());
    case config::MalfunctionConfig::INVERTED:
      return MalfunctionSpec::Inverted();
  }
  return MalfunctionSpec::None();
}

std::string BrokenLine(const std::array<MalfunctionSpec, kNumAgents>& malfunctions) {
  std::string line;
  for (int j = 0; j < kNumAgents; ++j) {
    if (!malfunctions[j].active()) continue;
    line += fmt::format("{}leg {} (agent {}) broken: {}", line.empty() ? "" : "; ", j + 1, j,
                        malfunctions[j].ToString());
  }
  return line.empty() ? "all legs healthy" : line;
}

}  // namespace

int64_t FramesOfEpisode(int steps, double dt, int fps) {
  // 1e-9: T dt fps is an integer in exact arithmetic for the shipped settings (100 x 0.05 x 30 = 150).
  return int64_t(std::floor(steps * dt * fps + 1e-9)) + 1;
}

std::array<MalfunctionSpec, kNumAgents> MalfunctionsOfPhase(const config::RunConfig& config, bool after) {
  std::array<MalfunctionSpec, kNumAgents> in_force{};
  if (!after) return in_force;
  auto schedule = ExperimentSchedule::Create(config, kNumAgents);
  if (!schedule.ok()) return in_force;
  while (schedule->next_event() < schedule->num_events()) schedule->ApplyNextEvent();
  for (const auto& [agent, m] : schedule->malfunctions()) {
    if (agent >= 0 && agent < kNumAgents && m.active()) in_force[size_t(agent)] = EnvMalfunction(m);
  }
  return in_force;
}

StatusOr<std::vector<RenderedEpisode>> PlayGreedyEpisodes(const RolloutSegment& segment,
                                                          std::shared_ptr<const AntModel> model,
                                                          AntRenderer* renderer, int fps, const FrameSink& sink) {
  const checkpoint::Checkpoint& ckpt = *segment.policy;
  const config::RunConfig& config = ckpt.config();
  RQF_ASSIGN_OR_RETURN(std::unique_ptr<ActingPolicy> acting, LoadActingPolicy(ckpt));
  ActingPolicy& policy = *acting;
  AntEnv env(std::move(model), AntEnvConfigFromRunConfig(config, segment.seed));
  for (int j = 0; j < kNumAgents; ++j) env.SetMalfunction(j, segment.malfunctions[size_t(j)]);
  std::array<bool, kNumAgents> broken{};
  for (int j = 0; j < kNumAgents; ++j) broken[size_t(j)] = segment.malfunctions[size_t(j)].active();
  if (renderer) renderer->SetBroken(broken);
  const std::string broken_line = BrokenLine(segment.malfunctions);

  EpisodeRunner runner(&env, &policy, segment.seed);
  std::vector<RenderedEpisode> episodes;
  RgbFrame frame;
  for (int e = 0; e < segment.episodes; ++e) {
    RenderedEpisode episode;
    int step = 0;
    double shown_return = 0.0;  // the return of the steps taken so far, in the caption
    // Draws every frame whose time k / fps is before `until` (s of sim time in this episode), or at it.
    auto draw_until = [&](double until, bool inclusive) -> Status {
      if (!renderer) return Status::Ok();
      for (;;) {
        const double t = double(episode.frames) / fps;
        if (inclusive ? t > until + 1e-9 : t >= until - 1e-9) return Status::Ok();
        const std::string caption = fmt::format("{}\nepisode {} of {}, step {}, return so far {:.1f}\n{}",
                                                segment.title, e + 1, segment.episodes, step, shown_return,
                                                broken_line);
        renderer->Render(*env.data(), caption, &frame);
        RQF_RETURN_IF_ERROR(sink(frame));
        ++episode.frames;
      }
    };
    runner.BeginEpisode();
    for (;;) {
      // The state after `step` env steps is on screen from step dt until the next step.
      shown_return = runner.current().episode_return;
      RQF_RETURN_IF_ERROR(draw_until((step + 1) * env.dt(), /*inclusive=*/false));
      std::optional<EpisodeSummary> done = runner.Step(ExplorationOptions{}, /*greedy=*/true, nullptr);
      ++step;
      if (done) {
        episode.summary = std::move(*done);
        shown_return = episode.summary.episode_return;
        RQF_RETURN_IF_ERROR(draw_until(step * env.dt(), /*inclusive=*/true));
        break;
      }
    }
    episodes.push_back(std::move(episode));
  }
  return episodes;
}

}  // namespace rqf
