#include "tools/render/ant_renderer.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>

namespace rqf {
namespace {

constexpr int kMaxSceneGeoms = 1000;
constexpr int kGridHalfExtent = 8;  // grid lines every metre, +-8 m around the torso
constexpr float kGridRgba[4] = {0.45f, 0.45f, 0.5f, 1.0f};

}  // namespace

AntRenderer::AntRenderer(const AntModel& ant, const RenderOptions& options) : ant_(ant), options_(options) {}

StatusOr<std::unique_ptr<AntRenderer>> AntRenderer::Create(const AntModel& ant, const RenderOptions& options) {
  if (options.width < 16 || options.height < 16 || options.width > 4096 || options.height > 4096) {
    return InvalidArgumentError(fmt::format("render size {}x{}: 16..4096 pixels each way", options.width,
                                            options.height));
  }
  std::unique_ptr<AntRenderer> r(new AntRenderer(ant, options));
  r->model_ = mj_copyModel(nullptr, ant.model());
  if (!r->model_) return InternalError("mj_copyModel failed");
  // The offscreen framebuffer's size is read from the model when the context is made.
  r->model_->vis.global.offwidth = options.width;
  r->model_->vis.global.offheight = options.height;
  mjv_defaultScene(&r->scene_);
  mjv_makeScene(r->model_, &r->scene_, kMaxSceneGeoms);
  mjv_defaultOption(&r->option_);
  mjv_defaultPerturb(&r->perturb_);
  mjv_defaultCamera(&r->camera_);
  const CameraOptions& cam = options.camera;
  if (cam.track_torso) {
    r->camera_.type = mjCAMERA_TRACKING;
    r->camera_.trackbodyid = ant.torso_body();
  } else {
    r->camera_.type = mjCAMERA_FREE;
    for (int i = 0; i < 3; ++i) r->camera_.lookat[i] = cam.lookat[i];
  }
  r->camera_.distance = cam.distance;
  r->camera_.azimuth = cam.azimuth;
  r->camera_.elevation = cam.elevation;
  mjr_defaultContext(&r->context_);
  // The caption's font: MuJoCo's 150% font fills a 640-pixel-wide frame's top third; smaller frames get 100%.
  mjr_makeContext(r->model_, &r->context_, options.width >= 800 ? mjFONTSCALE_150 : mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &r->context_);
  if (r->context_.currentBuffer != mjFB_OFFSCREEN) {
    return FailedPreconditionError("MuJoCo could not use its offscreen framebuffer (no framebuffer objects?)");
  }
  if (r->context_.offWidth != options.width || r->context_.offHeight != options.height) {
    return FailedPreconditionError(fmt::format("the offscreen framebuffer is {}x{}, not {}x{}", r->context_.offWidth,
                                               r->context_.offHeight, options.width, options.height));
  }
  r->leg_of_body_.assign(size_t(r->model_->nbody), -1);
  for (int agent = 0; agent < kNumAgents; ++agent) {
    for (int body : ant.leg(agent).bodies) r->leg_of_body_.at(size_t(body)) = agent;
  }
  return r;
}

AntRenderer::~AntRenderer() {
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
  if (model_) mj_deleteModel(model_);
}

void AntRenderer::TintBrokenLegs() {
  for (int i = 0; i < scene_.ngeom; ++i) {
    mjvGeom& geom = scene_.geoms[i];
    if (geom.objtype != mjOBJ_GEOM || geom.objid < 0) continue;
    const int agent = leg_of_body_[size_t(model_->geom_bodyid[geom.objid])];
    if (agent < 0 || !broken_[size_t(agent)]) continue;
    std::copy(options_.broken_tint.begin(), options_.broken_tint.end(), geom.rgba);
  }
}

void AntRenderer::AddFloorGrid(const mjData& data) {
  const mjtNum* torso = data.xpos + 3 * ant_.torso_body();
  const double cx = std::round(torso[0]), cy = std::round(torso[1]);
  const mjtNum identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (int axis = 0; axis < 2; ++axis) {
    for (int k = -kGridHalfExtent; k <= kGridHalfExtent; ++k) {
      if (scene_.ngeom >= scene_.maxgeom) return;
      // A thin box just above the floor: along y at x = cx + k (axis 0), along x at y = cy + k (axis 1).
      const mjtNum half_length = kGridHalfExtent;
      const mjtNum size[3] = {axis == 0 ? 0.01 : half_length, axis == 0 ? half_length : 0.01, 0.001};
      const mjtNum pos[3] = {axis == 0 ? cx + k : cx, axis == 0 ? cy : cy + k, 0.001};
      mjvGeom* geom = scene_.geoms + scene_.ngeom++;
      mjv_initGeom(geom, mjGEOM_BOX, size, pos, identity, kGridRgba);
      geom->category = mjCAT_DECOR;
    }
  }
}

void AntRenderer::Render(const mjData& data, const std::string& caption, RgbFrame* frame) {
  mjv_updateScene(model_, const_cast<mjData*>(&data), &option_, &perturb_, &camera_, mjCAT_ALL, &scene_);
  TintBrokenLegs();
  if (options_.floor_grid) AddFloorGrid(data);
  const mjrRect viewport = {0, 0, options_.width, options_.height};
  mjr_render(viewport, &scene_, &context_);
  if (!caption.empty()) mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, caption.c_str(), nullptr, &context_);
  frame->width = options_.width;
  frame->height = options_.height;
  frame->rgb.resize(size_t(options_.width) * options_.height * 3);
  bottom_up_.resize(frame->rgb.size());
  mjr_readPixels(bottom_up_.data(), nullptr, viewport, &context_);
  const size_t row_bytes = size_t(options_.width) * 3;
  for (int y = 0; y < options_.height; ++y) {
    std::copy_n(bottom_up_.data() + size_t(options_.height - 1 - y) * row_bytes, row_bytes, frame->row(y));
  }
}

std::array<double, 2> AntRenderer::ProjectToPixel(const std::array<double, 3>& world) const {
  const mjvGLCamera eye = mjv_averageCamera(scene_.camera, scene_.camera + 1);
  const double forward[3] = {eye.forward[0], eye.forward[1], eye.forward[2]};
  const double up[3] = {eye.up[0], eye.up[1], eye.up[2]};
  const double right[3] = {forward[1] * up[2] - forward[2] * up[1], forward[2] * up[0] - forward[0] * up[2],
                           forward[0] * up[1] - forward[1] * up[0]};
  double v[3];
  for (int i = 0; i < 3; ++i) v[i] = world[i] - eye.pos[i];
  auto dot = [&](const double* a) { return a[0] * v[0] + a[1] * v[1] + a[2] * v[2]; };
  const double depth = dot(forward);
  // The point on the near plane, in the camera frame; the frustum's left/right edges follow the aspect
  // ratio around frustum_center, as mjr_render sets them up.
  const double x_near = eye.frustum_near * dot(right) / depth;
  const double y_near = eye.frustum_near * dot(up) / depth;
  const double aspect = double(options_.width) / options_.height;
  const double half_width = 0.5 * (eye.frustum_top - eye.frustum_bottom) * aspect;
  const double left = eye.frustum_center - half_width;
  const double column = (x_near - left) / (2 * half_width) * options_.width;
  const double from_bottom = (y_near - eye.frustum_bottom) / (eye.frustum_top - eye.frustum_bottom) * options_.height;
  return {column, options_.height - from_bottom};
}

}  // namespace rqf
