// rqf-render: videos of greedy episodes of a trained team, before and after its leg broke.
//
//   rqf-render --run-dir runs/X [--phase before|after|both] [--episodes N] [--seed S] --out video.mp4
//   rqf-render --checkpoint FILE --phase after --gif ant.gif --frames frames/
//
// --phase picks the malfunction state from the run's config schedule: `before` none, `after` what is in force
// once every event has happened; `both` plays before, then after, one after the other. The policy: with
// --run-dir, before = checkpoints/phase-0-final.binpb (the weights of the pre-malfunction final test; else the
// newest checkpoint still in phase 0) and after = the newest checkpoint; with --checkpoint, that file for
// both. The broken leg is drawn red; the caption gives the algorithm, phase, episode, return so far and the
// broken leg. The camera tracks the torso; the video runs in real time at --fps (tools/render/greedy_rollout.h).
//
// Each episode's return is printed and checked: the same episodes are played again without rendering, and
// a difference is a failure (exit 1). Outputs: --out (container by extension: .mp4/.mkv H.264, .webm VP9,
// .gif), --gif (an extra small GIF: --gif-width pixels wide, --gif-fps), --frames (one PNG per frame).
//
// Exit codes: 0 written; 2 usage, or a run or checkpoint that cannot be read; 1 a runtime failure (no EGL,
// an encoder, writing a file, a return that differs).
#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "actor/ant_model.h"
#include "actor/mujoco_handlers.h"
#include "common/process/command_line.h"
#include "common/process/log_level_flag.h"
#include "common/process/logging.h"
#include "learner/learner_checkpoint.h"
#include "tools/render/ant_renderer.h"
#include "tools/render/greedy_rollout.h"
#include "tools/render/offscreen_gl.h"
#include "tools/render/video_writer.h"

namespace rqf {
namespace {

struct Flags {
  std::string run_dir, checkpoint, phase = "both", out, gif, frames_dir;
  int episodes = 1, width = 640, height = 480, fps = 30, gif_width = 480, gif_fps = 10;
  uint64_t seed = 1;
};

int ExitCode(const Status& status) {
  return status.code() == StatusCode::kInvalidArgument || status.code() == StatusCode::kNotFound ? 2 : 1;
}

StatusOr<checkpoint::Checkpoint> ReadCheckpoint(const std::filesystem::path& path) {
  checkpoint::Checkpoint ckpt;
  if (Status s = ReadProtoFile(path, &ckpt); !s.ok()) return InvalidArgumentError(path.string() + ": " + s.ToString());
  return ckpt;
}

// The weights of the pre-malfunction final test, else the newest checkpoint still in phase 0.
StatusOr<std::filesystem::path> BeforePolicy(const std::filesystem::path& checkpoints) {
  const std::filesystem::path tested = PhasePolicyPath(checkpoints, 0);
  if (std::filesystem::exists(tested)) return tested;
  std::optional<std::pair<int64_t, std::filesystem::path>> best;
  int kept = 0;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(checkpoints, ec)) {
    if (CheckpointUpdates(entry.path()) < 0) continue;
    ++kept;
    checkpoint::Checkpoint ckpt;
    if (!ReadProtoFile(entry.path(), &ckpt).ok() || ckpt.schedule().phase() != 0) continue;
    if (!best || ckpt.counters().updates() > best->first) best.emplace(ckpt.counters().updates(), entry.path());
  }
  if (!best) {
    const std::string why = kept == 0 ? "and no checkpoints" : "and the kept checkpoints are all later";
    return NotFoundError(checkpoints.string() + " holds no policy from before the malfunction (no " +
                         tested.filename().string() + ", " + why + "); give --checkpoint FILE");
  }
  return best->second;
}

struct Segment {
  std::string phase;  // "before" or "after"
  checkpoint::Checkpoint policy;
  std::filesystem::path source;
};

StatusOr<std::vector<Segment>> PlanSegments(const Flags& flags) {
  if (!flags.run_dir.empty()) {
    std::error_code ec;
    if (!std::filesystem::is_directory(flags.run_dir, ec)) {
      return NotFoundError("--run-dir " + flags.run_dir + ": no such directory");
    }
    if (!std::filesystem::is_directory(std::filesystem::path(flags.run_dir) / "checkpoints", ec)) {
      return NotFoundError("--run-dir " + flags.run_dir +
                           " has no checkpoints/ (is it a run directory? rqf-launch --run-dir DIR leaves one)");
    }
  }
  std::vector<std::string> phases;
  if (flags.phase == "before" || flags.phase == "both") phases.push_back("before");
  if (flags.phase == "after" || flags.phase == "both") phases.push_back("after");
  std::vector<Segment> segments;
  for (const std::string& phase : phases) {
    std::filesystem::path path = flags.checkpoint;
    if (path.empty()) {
      const std::filesystem::path checkpoints = std::filesystem::path(flags.run_dir) / "checkpoints";
      if (phase == "before") {
        RQF_ASSIGN_OR_RETURN(path, BeforePolicy(checkpoints));
      } else {
        auto latest = LatestCheckpoint(checkpoints);
        if (!latest.ok()) return NotFoundError("--run-dir " + flags.run_dir + ": " + latest.status().ToString());
        path = latest.value();
      }
    }
    RQF_ASSIGN_OR_RETURN(checkpoint::Checkpoint ckpt, ReadCheckpoint(path));
    segments.push_back({phase, std::move(ckpt), path});
  }
  return segments;
}

std::string Title(const Segment& segment) {
  const auto& config = segment.policy.config();
  return fmt::format("{}, {} the malfunction\npolicy of training episode {}, update {}",
                     config::LearnerConfig::Algorithm_Name(config.learner().algorithm()), segment.phase,
                     segment.policy.counters().global_episodes(), segment.policy.counters().updates());
}

Status Main(const Flags& flags) {
  InstallMujocoHandlers();
  RQF_ASSIGN_OR_RETURN(std::vector<Segment> segments, PlanSegments(flags));
  std::shared_ptr<const AntModel> model;
  try {
    model = AntModel::Load(segments.front().policy.config().env().asset_dir());
  } catch (const std::exception& e) {
    return InvalidArgumentError(std::string("the Ant model: ") + e.what());
  }
  RQF_ASSIGN_OR_RETURN(std::unique_ptr<OffscreenGl> gl, OffscreenGl::Create());
  spdlog::info("rqf-render: OpenGL renderer {}", gl->renderer());
  RenderOptions render;
  render.width = flags.width;
  render.height = flags.height;
  RQF_ASSIGN_OR_RETURN(std::unique_ptr<AntRenderer> renderer, AntRenderer::Create(*model, render));

  std::unique_ptr<VideoWriter> video, gif;
  if (!flags.out.empty()) {
    RQF_ASSIGN_OR_RETURN(video, VideoWriter::Open(flags.out, {flags.width, flags.height, flags.fps}));
  }
  if (!flags.gif.empty()) {
    // Even sizes keep every codec happy; the GIF keeps the aspect ratio.
    const int gif_height = std::max(16, (flags.gif_width * flags.height / flags.width) / 2 * 2);
    RQF_ASSIGN_OR_RETURN(gif, VideoWriter::Open(flags.gif, {flags.gif_width, gif_height, flags.gif_fps}));
  }
  if (!flags.frames_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(flags.frames_dir, ec);
    if (ec) return IoError("cannot create " + flags.frames_dir + ": " + ec.message());
  }
  int64_t frame_index = 0;
  const FrameSink sink = [&](const RgbFrame& frame) -> Status {
    if (video) RQF_RETURN_IF_ERROR(video->Add(frame));
    // The GIF takes the frames nearest to its own, slower clock.
    if (gif && frame_index * flags.gif_fps / flags.fps != (frame_index - 1) * flags.gif_fps / flags.fps) {
      RQF_RETURN_IF_ERROR(gif->Add(frame));
    }
    if (!flags.frames_dir.empty()) {
      RQF_RETURN_IF_ERROR(
          WritePng(frame, std::filesystem::path(flags.frames_dir) / fmt::format("frame-{:06d}.png", frame_index)));
    }
    ++frame_index;
    return Status::Ok();
  };

  bool returns_agree = true;
  for (const Segment& segment : segments) {
    RolloutSegment rollout;
    rollout.policy = &segment.policy;
    rollout.malfunctions = MalfunctionsOfPhase(segment.policy.config(), segment.phase == "after");
    rollout.title = Title(segment);
    rollout.episodes = flags.episodes;
    rollout.seed = flags.seed;
    std::string one_line = rollout.title;
    std::replace(one_line.begin(), one_line.end(), '\n', ';');
    spdlog::info("rqf-render: {} ({}), {} episode(s), seed {}", one_line, segment.source.string(), flags.episodes,
                 flags.seed);
    RQF_ASSIGN_OR_RETURN(auto rendered, PlayGreedyEpisodes(rollout, model, renderer.get(), flags.fps, sink));
    RQF_ASSIGN_OR_RETURN(auto replayed, PlayGreedyEpisodes(rollout, model, nullptr, flags.fps, nullptr));
    for (size_t e = 0; e < rendered.size(); ++e) {
      const EpisodeSummary& r = rendered[e].summary;
      const bool same = r.episode_return == replayed[e].summary.episode_return && r.length == replayed[e].summary.length;
      returns_agree = returns_agree && same;
      fmt::print("rqf-render: {} episode {}: return {:.4f} over {} steps{} ({} frames); without rendering {:.4f}{}\n",
                 segment.phase, e + 1, r.episode_return, r.length, r.flipped ? ", flipped" : "", rendered[e].frames,
                 replayed[e].summary.episode_return, same ? ", the same" : ", DIFFERENT");
    }
  }
  if (video) {
    RQF_RETURN_IF_ERROR(video->Close());
    fmt::print("rqf-render: wrote {} ({} frames, {}x{}, {} fps, {})\n", flags.out, video->frames_written(),
               flags.width, flags.height, flags.fps, video->codec_name());
  }
  if (gif) {
    RQF_RETURN_IF_ERROR(gif->Close());
    fmt::print("rqf-render: wrote {} ({} frames, {} fps)\n", flags.gif, gif->frames_written(), flags.gif_fps);
  }
  if (!flags.frames_dir.empty()) fmt::print("rqf-render: wrote {} PNG frames into {}\n", frame_index, flags.frames_dir);
  if (!returns_agree) return InternalError("an episode's return differs between rendering and playing it again");
  return Status::Ok();
}

}  // namespace
}  // namespace rqf

int main(int argc, char** argv) {
  CLI::App app{"rqf-render: offscreen videos of greedy episodes of a trained team, before and after the "
               "malfunction, with the broken leg in red (EGL, no display needed)"};
  rqf::Flags flags;
  std::string log_level = "info";
  auto* run_dir = app.add_option("--run-dir", flags.run_dir, "A run directory (its checkpoints/)");
  auto* checkpoint = app.add_option("--checkpoint", flags.checkpoint, "One checkpoint (ckpt-*.binpb) for every phase");
  checkpoint->excludes(run_dir);
  app.add_option("--phase", flags.phase, "before, after, or both (one after the other)")
      ->check(CLI::IsMember({"before", "after", "both"}))
      ->capture_default_str();
  app.add_option("--episodes", flags.episodes, "Greedy episodes per phase")->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_option("--seed", flags.seed, "Seed of the episodes' resets and of the maximiser")->capture_default_str();
  app.add_option("--out", flags.out, "Video file; the extension picks the container (.mp4, .mkv, .webm, .gif)");
  app.add_option("--gif", flags.gif, "Also a small GIF (--gif-width, --gif-fps), e.g. for a README");
  app.add_option("--frames", flags.frames_dir, "Also every frame as PNG into this directory");
  app.add_option("--width", flags.width, "Frame width, pixels (even)")->check(CLI::Range(16, 4096))->capture_default_str();
  app.add_option("--height", flags.height, "Frame height, pixels (even)")->check(CLI::Range(16, 4096))->capture_default_str();
  app.add_option("--fps", flags.fps, "Frames per second of --out and --frames (real time)")
      ->check(CLI::Range(1, 240))
      ->capture_default_str();
  app.add_option("--gif-width", flags.gif_width, "Width of --gif, pixels")->check(CLI::Range(16, 4096))->capture_default_str();
  app.add_option("--gif-fps", flags.gif_fps, "Frames per second of --gif (at most --fps)")
      ->check(CLI::Range(1, 240))
      ->capture_default_str();
  rqf::AddLogLevelFlag(app, &log_level);
  if (const std::optional<int> exit_code = rqf::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (flags.run_dir.empty() && flags.checkpoint.empty()) {
    fmt::print(stderr, "rqf-render: give --run-dir DIR or --checkpoint FILE\n");
    return 2;
  }
  if (flags.out.empty() && flags.gif.empty() && flags.frames_dir.empty()) {
    fmt::print(stderr, "rqf-render: nothing to write: give --out, --gif and/or --frames\n");
    return 2;
  }
  if (flags.gif_fps > flags.fps) {
    fmt::print(stderr, "rqf-render: --gif-fps {} exceeds --fps {}\n", flags.gif_fps, flags.fps);
    return 2;
  }
  rqf::SetUpProcessLogging("rqf-render", spdlog::level::from_str(log_level));
  const rqf::Status status = rqf::Main(flags);
  if (!status.ok()) {
    fmt::print(stderr, "rqf-render: {}\n", status.ToString());
    return rqf::ExitCode(status);
  }
  return 0;
}
