// AntRenderer: pictures of an AntEnv's state with MuJoCo's own renderer, offscreen.
//
// Per frame: mjv_updateScene (the env's mjData, read only) -> the broken legs' geoms tinted -> floor grid
// lines added as decor geoms (the shipped floor is one flat colour, so without them a tracked ant would seem
// to stand still) -> mjr_render into the offscreen framebuffer -> caption (mjr_overlay) -> mjr_readPixels,
// rows flipped to top-first. The camera tracks the torso (mjCAMERA_TRACKING), or is fixed for tests.
//
// REQUIRES: an OpenGL context current on the calling thread (tools/render/offscreen_gl.h) for the whole
// lifetime of the renderer. Thread safety: none.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "actor/ant_layout.h"
#include "actor/ant_model.h"
#include "tools/render/video_writer.h"

namespace rqf {

struct CameraOptions {
  bool track_torso = true;                // false: a fixed camera looking at `lookat`
  std::array<double, 3> lookat = {0, 0, 0.5};  // m, world; fixed camera only
  double distance = 4.5;                  // m from the look-at point
  double azimuth = 90.0;                  // degrees; 90 looks along +y, so forward (+x) runs left to right
  double elevation = -35.0;               // degrees; negative looks down (steep enough to see the far legs)
};

struct RenderOptions {
  int width = 640;   // pixels
  int height = 480;
  CameraOptions camera;
  // RGBA of a broken leg's geoms (the shipped ant is tan, 0.8 0.6 0.4).
  std::array<float, 4> broken_tint = {0.9f, 0.1f, 0.1f, 1.0f};
  bool floor_grid = true;  // 1 m grid lines around the torso
};

class AntRenderer {
 public:
  // kFailedPrecondition when MuJoCo cannot make its GL context (no current context, no framebuffer object).
  static StatusOr<std::unique_ptr<AntRenderer>> Create(const AntModel& ant, const RenderOptions& options);
  ~AntRenderer();
  AntRenderer(const AntRenderer&) = delete;
  AntRenderer& operator=(const AntRenderer&) = delete;

  // Agents whose leg is drawn in broken_tint from the next frame on.
  void SetBroken(const std::array<bool, kNumAgents>& broken) { broken_ = broken; }
  // Draws `data` (of the renderer's model) with `caption` in the top-left corner (lines separated by '\n';
  // empty: none) into *frame, resized to width x height.
  void Render(const mjData& data, const std::string& caption, RgbFrame* frame);

  // Where the world point lands in the last rendered frame: (column, row) from the top-left, in pixels, by
  // the scene's own camera and frustum (the mean of its two eyes). Off-screen points give values outside
  // [0, width) x [0, height).
  std::array<double, 2> ProjectToPixel(const std::array<double, 3>& world) const;

  const RenderOptions& options() const { return options_; }

 private:
  AntRenderer(const AntModel& ant, const RenderOptions& options);
  void TintBrokenLegs();
  void AddFloorGrid(const mjData& data);

  const AntModel& ant_;
  RenderOptions options_;
  mjModel* model_ = nullptr;  // a copy of the ant's model with the offscreen buffer sized to the options
  mjvScene scene_;
  mjvOption option_;
  mjvCamera camera_;
  mjvPerturb perturb_;
  mjrContext context_;
  std::array<bool, kNumAgents> broken_{};
  std::vector<int> leg_of_body_;
  std::vector<unsigned char> bottom_up_;  // mjr_readPixels' rows, bottom row first; reused frame to frame  // body id -> the agent whose leg it is part of, or -1
};

}  // namespace rqf
