// rqf-render's parts: a rendered frame shows the ant where the camera's projection puts it, the broken leg is
// red only when it is broken, the greedy episodes' returns are the env's own for that seed and those
// weights, and the video files decode (with the same FFmpeg libraries) to the frames and size written.
// The GL cases skip, with the reason, on a machine where no EGL context can be made.
#include <gtest/gtest.h>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

#include <array>
#include <cmath>
#include <filesystem>
#include <memory>
#include <set>
#include <span>
#include <string>
#include <unistd.h>

#include "actor/acting_policy.h"
#include "actor/actor_worker.h"
#include "actor/ant_env.h"
#include "actor/ant_model.h"
#include "actor/mujoco_handlers.h"
#include "common/config/config_hash.h"
#include "common/config/learning_specs.h"
#include "common/learning/q_functional.h"
#include "tests/learner/learner_test_util.h"
#include "tools/render/ant_renderer.h"
#include "tools/render/greedy_rollout.h"
#include "tools/render/offscreen_gl.h"
#include "tools/render/video_writer.h"

namespace rqf {
namespace {

std::filesystem::path TempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("rqf_render_" + std::to_string(::getpid()) + "_" + name);
}

// The mean RGB of a (2r+1)-pixel square around (column, row).
std::array<double, 3> MeanColour(const RgbFrame& frame, std::array<double, 2> at, int r) {
  std::array<double, 3> sum{};
  int n = 0;
  for (int y = int(at[1]) - r; y <= int(at[1]) + r; ++y) {
    for (int x = int(at[0]) - r; x <= int(at[0]) + r; ++x) {
      if (x < 0 || y < 0 || x >= frame.width || y >= frame.height) continue;
      const uint8_t* p = frame.row(y) + size_t(x) * 3;
      for (int c = 0; c < 3; ++c) sum[size_t(c)] += p[c];
      ++n;
    }
  }
  for (double& v : sum) v /= std::max(n, 1);
  return sum;
}

// Red as the tint draws it: red well above green and blue (the ant's own tan is 0.8 0.6 0.4).
int64_t RedPixels(const RgbFrame& frame) {
  int64_t count = 0;
  for (size_t i = 0; i + 2 < frame.rgb.size(); i += 3) {
    const int r = frame.rgb[i], g = frame.rgb[i + 1], b = frame.rgb[i + 2];
    if (r > 60 && r > 2 * g && r > 2 * b) ++count;
  }
  return count;
}

struct Decoded {
  int64_t frames = 0;
  int width = 0, height = 0;
  std::string codec;
};

// Decodes every frame of the file with libavformat / libavcodec.
Decoded Decode(const std::filesystem::path& path) {
  Decoded out;
  AVFormatContext* format = nullptr;
  if (avformat_open_input(&format, path.c_str(), nullptr, nullptr) < 0) return out;
  avformat_find_stream_info(format, nullptr);
  const int stream = av_find_best_stream(format, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (stream >= 0) {
    const AVCodecParameters* par = format->streams[stream]->codecpar;
    const AVCodec* decoder = avcodec_find_decoder(par->codec_id);
    AVCodecContext* c = avcodec_alloc_context3(decoder);
    avcodec_parameters_to_context(c, par);
    avcodec_open2(c, decoder, nullptr);
    out.codec = decoder->name;
    AVPacket* packet = av_packet_alloc();
    AVFrame* frame = av_frame_alloc();
    auto receive = [&] {
      while (avcodec_receive_frame(c, frame) == 0) {
        ++out.frames;
        out.width = frame->width;
        out.height = frame->height;
      }
    };
    while (av_read_frame(format, packet) >= 0) {
      if (packet->stream_index == stream) {
        avcodec_send_packet(c, packet);
        receive();
      }
      av_packet_unref(packet);
    }
    avcodec_send_packet(c, nullptr);
    receive();
    av_frame_free(&frame);
    av_packet_free(&packet);
    avcodec_free_context(&c);
  }
  avformat_close_input(&format);
  return out;
}

RgbFrame Gradient(int width, int height, int shift) {
  RgbFrame frame;
  frame.width = width;
  frame.height = height;
  frame.rgb.resize(size_t(width) * height * 3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      uint8_t* p = frame.row(y) + size_t(x) * 3;
      p[0] = uint8_t((x + shift) % 256);
      p[1] = uint8_t(y % 256);
      p[2] = uint8_t((x + y) % 256);
    }
  }
  return frame;
}

TEST(VideoWriterTest, EachContainerDecodesToTheFramesAndSizeThatWereWritten) {
  for (const std::string name : {"clip.mp4", "clip.webm", "clip.gif"}) {
    const std::filesystem::path path = TempPath(name);
    auto writer = VideoWriter::Open(path, {160, 120, 30});
    ASSERT_TRUE(writer.ok()) << name << ": " << writer.status().ToString();
    for (int k = 0; k < 45; ++k) ASSERT_TRUE((*writer)->Add(Gradient(160, 120, 4 * k)).ok());
    EXPECT_FALSE(std::filesystem::exists(path)) << "the file appears only once it is complete";
    ASSERT_TRUE((*writer)->Close().ok());
    const Decoded decoded = Decode(path);
    EXPECT_EQ(decoded.frames, 45) << name << " (" << (*writer)->codec_name() << ")";
    EXPECT_EQ(decoded.width, 160) << name;
    EXPECT_EQ(decoded.height, 120) << name;
    std::filesystem::remove(path);
  }
}

TEST(VideoWriterTest, ScalesLargerFramesDownToItsOwnSize) {
  const std::filesystem::path path = TempPath("small.gif");
  auto writer = VideoWriter::Open(path, {80, 60, 10});
  ASSERT_TRUE(writer.ok()) << writer.status().ToString();
  for (int k = 0; k < 5; ++k) ASSERT_TRUE((*writer)->Add(Gradient(320, 240, k)).ok());
  ASSERT_TRUE((*writer)->Close().ok());
  const Decoded decoded = Decode(path);
  EXPECT_EQ(decoded.frames, 5);
  EXPECT_EQ(decoded.width, 80);
  EXPECT_EQ(decoded.height, 60);
  std::filesystem::remove(path);
}

TEST(VideoWriterTest, RefusesAnUnknownExtensionAndOddSizesForYuv420) {
  EXPECT_EQ(VideoWriter::Open(TempPath("clip.notavideo"), {160, 120, 30}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(VideoWriter::Open(TempPath("clip.mp4"), {161, 120, 30}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(VideoWriter::Open(TempPath("clip.mp4"), {160, 120, 0}).status().code(), StatusCode::kInvalidArgument);
}

TEST(GreedyRolloutTest, AnEpisodeOfTStepsHasFloorOfTDtFpsPlusOneFrames) {
  EXPECT_EQ(FramesOfEpisode(100, 0.05, 30), 151);  // 5 s at 30 fps, the initial state included
  EXPECT_EQ(FramesOfEpisode(1, 0.05, 30), 2);
  EXPECT_EQ(FramesOfEpisode(7, 0.05, 20), 8);  // one frame per env step at 20 fps
}

TEST(GreedyRolloutTest, ThePhaseAfterHasTheScheduledMalfunctionsAndTheOneBeforeNone) {
  const config::RunConfig config = testing::SmallConfig(R"pb(
    schedule {
      event { at_episode: 5 malfunction { agent: 2 mode: NOISY sigma: 0.4 } }
      event { at_episode: 8 malfunction { agent: 0 mode: ZERO_ACTION } }
    }
  )pb");
  const auto before = MalfunctionsOfPhase(config, false);
  const auto after = MalfunctionsOfPhase(config, true);
  for (const MalfunctionSpec& m : before) EXPECT_FALSE(m.active());
  EXPECT_EQ(after[0], MalfunctionSpec::ZeroAction());
  EXPECT_FALSE(after[1].active());
  EXPECT_EQ(after[2], MalfunctionSpec::Noisy(0.4));
  EXPECT_FALSE(after[3].active());
}

class RenderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    InstallMujocoHandlers();
    auto gl = OffscreenGl::Create();
    if (!gl.ok()) GTEST_SKIP() << "no offscreen OpenGL here: " << gl.status().ToString();
    gl_ = std::move(gl).value();
    ckpt_ = RandomCheckpoint();
    model_ = AntModel::Load(ckpt_.config().env().asset_dir());
  }

  // The small test config's networks, randomly initialised, as a checkpoint.
  static checkpoint::Checkpoint RandomCheckpoint() {
    checkpoint::Checkpoint ckpt;
    *ckpt.mutable_config() = testing::SmallConfig();
    ckpt.set_config_hash(ConfigHash(ckpt.config()));
    const QFunctionalSpec spec = QFunctionalSpecFromConfig(ckpt.config(), kObsDim, kActionDim);
    Rng rng(5);
    for (int j = 0; j < kNumAgents; ++j) {
      QFunctional<float> q(spec);
      q.network().Initialize(rng);
      const Vector<float>& p = q.network().parameters();
      ckpt.add_agents()->mutable_prediction()->Add(p.data(), p.data() + p.size());
    }
    return ckpt;
  }

  // The env at rest with the torso at (x, y, 0.75) and every joint at its reference angle.
  void PlaceTorso(AntEnv& env, double x, double y) {
    const mjModel* m = model_->model();
    std::vector<mjtNum> qpos(m->qpos0, m->qpos0 + m->nq), qvel(size_t(m->nv), 0.0);
    qpos[0] = x;
    qpos[1] = y;
    env.ResetToState(qpos, qvel);
  }

  std::unique_ptr<OffscreenGl> gl_;
  checkpoint::Checkpoint ckpt_;
  std::shared_ptr<const AntModel> model_;
};

TEST_F(RenderTest, AFrameShowsTheTorsoWhereTheCamerasProjectionPutsItAndFloorElsewhere) {
  RenderOptions options;
  options.width = 320;
  options.height = 240;
  options.camera.track_torso = false;
  options.camera.lookat = {1.0, 0.0, 0.5};
  options.camera.distance = 6.0;
  options.floor_grid = false;
  auto renderer = AntRenderer::Create(*model_, options);
  ASSERT_TRUE(renderer.ok()) << renderer.status().ToString();
  AntEnv env(model_, AntEnvConfig{});
  RgbFrame at_origin, moved;
  PlaceTorso(env, 0.0, 0.0);
  (*renderer)->Render(*env.data(), "", &at_origin);
  const auto torso_at_origin = (*renderer)->ProjectToPixel({0.0, 0.0, 0.75});
  PlaceTorso(env, 2.0, 0.0);
  (*renderer)->Render(*env.data(), "", &moved);
  const auto torso_moved = (*renderer)->ProjectToPixel({2.0, 0.0, 0.75});

  // Not blank: the frame has more than a handful of distinct colours.
  std::set<int> colours;
  for (size_t i = 0; i + 2 < at_origin.rgb.size(); i += 3)
    colours.insert(at_origin.rgb[i] << 16 | at_origin.rgb[i + 1] << 8 | at_origin.rgb[i + 2]);
  EXPECT_GT(colours.size(), 50u);
  // The fixed camera looks along +y: the torso moved 2 m to the right on screen.
  EXPECT_GT(torso_moved[0] - torso_at_origin[0], 40.0);
  EXPECT_NEAR(torso_moved[1], torso_at_origin[1], 2.0);
  // Where the torso is, the colour is the ant's tan (red > green > blue); where it was, the grey floor or sky.
  auto tan = [](const std::array<double, 3>& c) { return c[0] > c[1] + 15 && c[1] > c[2] + 15; };
  const auto here = MeanColour(at_origin, torso_at_origin, 4);
  const auto there = MeanColour(moved, torso_moved, 4);
  const auto vacated = MeanColour(moved, torso_at_origin, 4);
  EXPECT_TRUE(tan(here)) << here[0] << " " << here[1] << " " << here[2];
  EXPECT_TRUE(tan(there)) << there[0] << " " << there[1] << " " << there[2];
  EXPECT_FALSE(tan(vacated)) << vacated[0] << " " << vacated[1] << " " << vacated[2];
}

TEST_F(RenderTest, TheBrokenLegIsRedInAMalfunctionFrameAndNowhereInAHealthyOne) {
  RenderOptions options;
  options.width = 320;
  options.height = 240;
  auto renderer = AntRenderer::Create(*model_, options);
  ASSERT_TRUE(renderer.ok()) << renderer.status().ToString();
  AntEnv env(model_, AntEnvConfig{});
  PlaceTorso(env, 0.0, 0.0);
  RgbFrame healthy, broken;
  (*renderer)->Render(*env.data(), "", &healthy);
  (*renderer)->SetBroken({true, false, false, false});
  (*renderer)->Render(*env.data(), "", &broken);
  EXPECT_EQ(RedPixels(healthy), 0);
  EXPECT_GT(RedPixels(broken), 100);
}

TEST_F(RenderTest, TheRenderedEpisodesReturnsAreTheEnvsForTheSameSeedAndWeights) {
  RenderOptions options;
  options.width = 160;
  options.height = 120;
  auto renderer = AntRenderer::Create(*model_, options);
  ASSERT_TRUE(renderer.ok()) << renderer.status().ToString();
  RolloutSegment segment;
  segment.policy = &ckpt_;
  segment.malfunctions[1] = MalfunctionSpec::LockedJoint();
  segment.title = "test";
  segment.episodes = 2;
  segment.seed = 9;
  int64_t frames = 0;
  int64_t red_frames = 0;
  constexpr int kFps = 10;
  auto played = PlayGreedyEpisodes(segment, model_, renderer->get(), kFps, [&](const RgbFrame& frame) {
    ++frames;
    red_frames += RedPixels(frame) > 0;
    return Status::Ok();
  });
  ASSERT_TRUE(played.ok()) << played.status().ToString();
  ASSERT_EQ(played->size(), 2u);

  // The same two episodes without the renderer: the env and the policy as an evaluation round builds them.
  const config::RunConfig& config = ckpt_.config();
  ActingPolicy policy(kNumAgents, QFunctionalSpecFromConfig(config, kObsDim, kActionDim),
                      MaximizerSpecFromConfig(config));
  for (int j = 0; j < kNumAgents; ++j) {
    const auto& p = ckpt_.agents(j).prediction();
    ASSERT_TRUE(policy.SetWeights(j, std::span<const float>(p.data(), size_t(p.size()))));
  }
  AntEnv env(model_, AntEnvConfigFromRunConfig(config, 9));
  env.SetMalfunction(1, MalfunctionSpec::LockedJoint());
  EpisodeRunner runner(&env, &policy, 9);
  int64_t expected_frames = 0;
  for (size_t e = 0; e < 2; ++e) {
    const EpisodeSummary plain = runner.RunEpisode(ExplorationOptions{}, /*greedy=*/true, nullptr);
    EXPECT_EQ((*played)[e].summary.episode_return, plain.episode_return) << "episode " << e;
    EXPECT_EQ((*played)[e].summary.length, plain.length) << "episode " << e;
    EXPECT_EQ((*played)[e].frames, FramesOfEpisode(plain.length, env.dt(), kFps));
    expected_frames += FramesOfEpisode(plain.length, env.dt(), kFps);
  }
  EXPECT_EQ(frames, expected_frames);
  // The locked leg is drawn red; it can be hidden behind the torso when the ant rolls, so not in every frame.
  EXPECT_GT(red_frames, frames * 3 / 4);
}

}  // namespace
}  // namespace rqf
