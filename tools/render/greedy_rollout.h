// GreedyRollout: greedy episodes of a checkpoint's policy in the run's own environment, with a picture of
// every frame of a video.
//
// What plays is what an evaluation round plays: the checkpoint's config builds the AntEnv
// (AntEnvConfigFromRunConfig) and the ActingPolicy with the config's maximiser, and EpisodeRunner takes
// greedy steps (ActingPolicy::Greedy), the malfunctions of the phase set on the env. Rendering only reads
// the env's mjData, so the returns are the env's returns for that seed and those weights.
//
// Timing: the video runs in real time at `fps`. Frame k shows the env at time k / fps, that is, the state
// after the last env step at or before it (dt = timestep x frame_skip per env step). An episode of T steps
// gives FramesOfEpisode(T, dt, fps) = floor(T dt fps) + 1 frames, the initial state included.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "actor/episode_runner.h"
#include "actor/malfunction.h"
#include "common/status.h"
#include "idl/checkpoint.pb.h"
#include "idl/config.pb.h"
#include "tools/render/ant_renderer.h"

namespace rqf {

int64_t FramesOfEpisode(int steps, double dt, int fps);

// The malfunctions in force once all of the config's schedule events have happened (`after`), or before the
// first one (initial: none).
std::array<MalfunctionSpec, kNumAgents> MalfunctionsOfPhase(const config::RunConfig& config, bool after);

struct RolloutSegment {
  const checkpoint::Checkpoint* policy = nullptr;  // its config and its agents' prediction weights
  std::array<MalfunctionSpec, kNumAgents> malfunctions{};
  std::string title;   // first caption line(s), e.g. "RQF, after the malfunction"
  int episodes = 1;
  uint64_t seed = 1;   // of the env's resets and of the maximiser's random search
};

struct RenderedEpisode {
  EpisodeSummary summary;  // as EpisodeRunner reports it
  int64_t frames = 0;
};

// Called with each frame in order; a non-OK status stops the rollout.
using FrameSink = std::function<Status(const RgbFrame&)>;

// Plays the segment's episodes; with a renderer, draws each frame (`fps` per second of sim time, caption
// on) and hands it to `sink`. kInvalidArgument when the checkpoint does not fit its own config.
// REQUIRES: `model` is the Ant of the checkpoint's config, and the renderer (if any) was made for it.
StatusOr<std::vector<RenderedEpisode>> PlayGreedyEpisodes(const RolloutSegment& segment,
                                                          std::shared_ptr<const AntModel> model,
                                                          AntRenderer* renderer, int fps, const FrameSink& sink);

}  // namespace rqf
