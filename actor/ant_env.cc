#include "actor/ant_env.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "actor/mujoco_handlers.h"

namespace rqf {
namespace {

void Require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument("AntEnvConfig: " + message);
}

// Seeds of the two streams derive from one number (EnvPool style: seed + env id is done by VectorEnv).
constexpr std::uint64_t kNoiseStreamSalt = 0x9E3779B97F4A7C15ULL;

// MuJoCo's warnings for a diverging simulation; mj_step resets mjData to qpos0 when it raises one.
constexpr int kBadStateWarnings[] = {mjWARN_BADQPOS, mjWARN_BADQVEL, mjWARN_BADQACC, mjWARN_BADCTRL};

}  // namespace

void AntEnvConfig::Validate() const {
  Require(std::isfinite(ctrl_cost_weight) && ctrl_cost_weight >= 0,
          "ctrl_cost_weight must be finite and >= 0");
  Require(std::isfinite(stable_reward), "stable_reward must be finite");
  Require(std::isfinite(flip_penalty), "flip_penalty must be finite");
  Require(max_episode_steps >= 1, "max_episode_steps must be >= 1");
  Require(frame_skip >= 1, "frame_skip must be >= 1");
  Require(std::isfinite(reset_noise_scale) && reset_noise_scale >= 0,
          "reset_noise_scale must be finite and >= 0");
  Require(std::isfinite(contact_force_clip) && contact_force_clip > 0,
          "contact_force_clip must be finite and > 0");
  Require(std::isfinite(lock_stiffness) && lock_stiffness > 0, "lock_stiffness must be finite and > 0");
  Require(std::isfinite(lock_damping) && lock_damping >= 0, "lock_damping must be finite and >= 0");
}

RewardTerms ComputeReward(const AntEnvConfig& config, double x_before, double x_after, double dt,
                          bool upside_down, const JointAction& applied_control) {
  RewardTerms r;
  r.forward = (x_after - x_before) / dt;
  double sum_sq = 0.0;
  for (const AgentAction& a : applied_control) {
    for (float v : a) sum_sq += static_cast<double>(v) * v;
  }
  r.ctrl_cost = config.ctrl_cost_weight * sum_sq;
  if (upside_down) {
    r.flip = config.flip_penalty;
    r.total = r.flip;
  } else {
    r.stable = config.stable_reward;
    r.total = r.stable + r.forward - r.ctrl_cost;
  }
  return r;
}

bool TorsoUpsideDown(const mjtNum* q) {
  // R[2][2] of the rotation of quaternion (w, x, y, z), valid for non-unit quaternions too.
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double norm_sq = w * w + x * x + y * y + z * z;
  const double zz = (w * w - x * x - y * y + z * z) / norm_sq;
  return zz < 0.0;
}

SanitizeCounts SanitizeAction(JointAction& action) {
  SanitizeCounts counts;
  for (AgentAction& a : action) {
    for (float& v : a) {
      if (std::isnan(v)) {
        v = 0.0f;
        ++counts.non_finite;
      } else if (std::isinf(v)) {
        v = v > 0 ? 1.0f : -1.0f;
        ++counts.non_finite;
      } else if (v > 1.0f || v < -1.0f) {
        v = std::clamp(v, -1.0f, 1.0f);
        ++counts.clipped;
      }
    }
  }
  return counts;
}

AntEnv::AntEnv(std::shared_ptr<const AntModel> model, AntEnvConfig config)
    : model_(std::move(model)), config_(config) {
  if (model_ == nullptr) throw std::invalid_argument("AntEnv: model is null");
  config_.Validate();
  m_ = model_->model();
  dt_ = model_->env_dt(config_.frame_skip);
  data_ = mj_makeData(m_);
  if (data_ == nullptr) throw std::runtime_error("AntEnv: mj_makeData failed");
  reset_rng_.seed(config_.seed);
  noise_rng_.seed(config_.seed ^ kNoiseStreamSalt);
}

AntEnv::~AntEnv() { mj_deleteData(data_); }

const JointObservation& AntEnv::Reset(std::optional<std::uint64_t> seed) {
  if (seed.has_value()) {
    reset_rng_.seed(*seed);
    noise_rng_.seed(*seed ^ kNoiseStreamSalt);
  }
  mj_resetData(m_, data_);
  const double s = config_.reset_noise_scale;
  std::uniform_real_distribution<double> uniform(-s, s);
  std::normal_distribution<double> gaussian(0.0, 1.0);
  for (int i = 0; i < m_->nq; ++i) data_->qpos[i] = m_->qpos0[i] + uniform(reset_rng_);
  for (int i = 0; i < m_->nv; ++i) data_->qvel[i] = s * gaussian(reset_rng_);
  // A leg that is locked across the reset starts at rest at its (in-range) hold angles.
  for (int agent = 0; agent < kNumAgents; ++agent) {
    if (malfunctions_[agent].kind != MalfunctionKind::kLockedJoint) continue;
    const LegIndices& leg = model_->leg(agent);
    for (int j : {0, 1}) {
      const int qadr = j == 0 ? leg.hip_qpos : leg.ankle_qpos;
      const int jnt = j == 0 ? m_->dof_jntid[leg.hip_dof] : m_->dof_jntid[leg.ankle_dof];
      data_->qpos[qadr] = std::clamp(data_->qpos[qadr], m_->jnt_range[2 * jnt], m_->jnt_range[2 * jnt + 1]);
      data_->qvel[j == 0 ? leg.hip_dof : leg.ankle_dof] = 0.0;
    }
  }
  return BeginEpisode();
}

const JointObservation& AntEnv::BeginEpisode() {
  mj_forward(m_, data_);
  mj_rnePostConstraint(m_, data_);
  for (int agent = 0; agent < kNumAgents; ++agent) {
    if (malfunctions_[agent].kind == MalfunctionKind::kLockedJoint) CaptureLockTarget(agent);
  }
  BuildObservations();
  episode_over_ = false;
  episode_step_ = 0;
  ++stats_.episodes;
  return observations_;
}

const JointObservation& AntEnv::ResetToState(std::span<const mjtNum> qpos, std::span<const mjtNum> qvel) {
  if (static_cast<int>(qpos.size()) != m_->nq || static_cast<int>(qvel.size()) != m_->nv) {
    throw std::invalid_argument("AntEnv::ResetToState: need qpos of " + std::to_string(m_->nq) +
                                " and qvel of " + std::to_string(m_->nv) + " values");
  }
  for (mjtNum v : qpos) {
    if (!std::isfinite(v)) throw std::invalid_argument("AntEnv::ResetToState: non-finite qpos");
  }
  for (mjtNum v : qvel) {
    if (!std::isfinite(v)) throw std::invalid_argument("AntEnv::ResetToState: non-finite qvel");
  }
  mj_resetData(m_, data_);
  std::copy(qpos.begin(), qpos.end(), data_->qpos);
  std::copy(qvel.begin(), qvel.end(), data_->qvel);
  return BeginEpisode();
}

void AntEnv::SetMalfunction(int agent, const MalfunctionSpec& spec) {
  if (agent < 0 || agent >= kNumAgents) {
    throw std::out_of_range("AntEnv::SetMalfunction: agent " + std::to_string(agent) + " not in [0, 4)");
  }
  spec.Validate();
  const bool was_locked = malfunctions_[agent].kind == MalfunctionKind::kLockedJoint;
  malfunctions_[agent] = spec;
  if (spec.kind == MalfunctionKind::kLockedJoint) {
    if (!was_locked) {
      CaptureLockTarget(agent);
      if (!episode_over_) StopLockedJoints(agent);
    }
  } else if (was_locked) {
    ReleaseLock(agent);
  }
  spdlog::debug("AntEnv: agent {} malfunction -> {}", agent, spec.ToString());
}

void AntEnv::ClearMalfunctions() {
  for (int agent = 0; agent < kNumAgents; ++agent) SetMalfunction(agent, MalfunctionSpec::None());
}

std::optional<std::array<double, 2>> AntEnv::lock_target(int agent) const { return lock_targets_.at(agent); }

void AntEnv::CaptureLockTarget(int agent) {
  const LegIndices& leg = model_->leg(agent);
  std::array<double, 2> target{};
  const int qadr[2] = {leg.hip_qpos, leg.ankle_qpos};
  const int dof[2] = {leg.hip_dof, leg.ankle_dof};
  for (int j = 0; j < 2; ++j) {
    const int jnt = m_->dof_jntid[dof[j]];
    target[j] = std::clamp(data_->qpos[qadr[j]], m_->jnt_range[2 * jnt], m_->jnt_range[2 * jnt + 1]);
  }
  lock_targets_[agent] = target;
}

void AntEnv::StopLockedJoints(int agent) {
  // The impulse p = J^T lambda that brings the two joint velocities to zero, J selecting the two dofs:
  // qvel' = qvel + M^-1 J^T lambda with J qvel' = 0, i.e. lambda = -(J M^-1 J^T)^-1 J qvel. The rest of the
  // body (torso, other legs) takes the reaction, as it would from a seizing joint.
  const LegIndices& leg = model_->leg(agent);
  const int dof[2] = {leg.hip_dof, leg.ankle_dof};
  const int nv = m_->nv;
  mj_forward(m_, data_);  // M (factorised) at the current state; RK4 leaves it at an intermediate stage
  std::vector<mjtNum> unit(nv, 0.0), minv(2 * nv);  // minv: columns M^-1 e_dof0 and M^-1 e_dof1
  for (int j = 0; j < 2; ++j) {
    std::fill(unit.begin(), unit.end(), 0.0);
    unit[dof[j]] = 1.0;
    mj_solveM(m_, data_, minv.data() + j * nv, unit.data(), 1);
  }
  const double a00 = minv[dof[0]], a01 = minv[nv + dof[0]], a10 = minv[dof[1]], a11 = minv[nv + dof[1]];
  const double det = a00 * a11 - a01 * a10;  // > 0: a principal block of the SPD M^-1
  if (!(det > 0.0) || !std::isfinite(det)) return;
  const double v0 = data_->qvel[dof[0]], v1 = data_->qvel[dof[1]];
  const double lambda0 = -(a11 * v0 - a01 * v1) / det;
  const double lambda1 = -(-a10 * v0 + a00 * v1) / det;
  for (int i = 0; i < nv; ++i) data_->qvel[i] += minv[i] * lambda0 + minv[nv + i] * lambda1;
  data_->qvel[dof[0]] = 0.0;  // exact, not merely to rounding
  data_->qvel[dof[1]] = 0.0;
  mj_forward(m_, data_);
  mj_rnePostConstraint(m_, data_);
  BuildObservations();
}

void AntEnv::ReleaseLock(int agent) {
  const LegIndices& leg = model_->leg(agent);
  data_->qfrc_applied[leg.hip_dof] = 0.0;
  data_->qfrc_applied[leg.ankle_dof] = 0.0;
  lock_targets_[agent].reset();
}

void AntEnv::ApplyJointLocks() {
  for (int agent = 0; agent < kNumAgents; ++agent) {
    if (!lock_targets_[agent].has_value()) continue;
    const LegIndices& leg = model_->leg(agent);
    const std::array<double, 2>& target = *lock_targets_[agent];
    const int qadr[2] = {leg.hip_qpos, leg.ankle_qpos};
    const int dof[2] = {leg.hip_dof, leg.ankle_dof};
    for (int j = 0; j < 2; ++j) {
      data_->qfrc_applied[dof[j]] = -config_.lock_stiffness * (data_->qpos[qadr[j]] - target[j]) -
                                    config_.lock_damping * data_->qvel[dof[j]];
    }
  }
}

void AntEnv::ClearBadStateWarnings() {
  for (int w : kBadStateWarnings) data_->warning[w].number = 0;
}

const char* AntEnv::BadState() const {
  if (data_->warning[mjWARN_BADQPOS].number > 0) return "bad qpos";
  if (data_->warning[mjWARN_BADQVEL].number > 0) return "bad qvel";
  if (data_->warning[mjWARN_BADQACC].number > 0) return "bad qacc";
  if (data_->warning[mjWARN_BADCTRL].number > 0) return "bad ctrl";
  return nullptr;
}

StepResult AntEnv::Step(const JointAction& action) {
  if (episode_over_)
    throw std::logic_error("AntEnv::Step: the episode is over (or never started): call Reset()");
  StepResult result;
  result.step = ++episode_step_;
  ++stats_.steps;

  JointAction clean = action;
  result.sanitized = SanitizeAction(clean);
  if (result.sanitized.non_finite > 0 && stats_.non_finite_action_values == 0) {
    spdlog::warn("AntEnv: non-finite action values replaced (NaN -> 0, +-Inf -> +-1); counted in stats");
  }
  stats_.non_finite_action_values += result.sanitized.non_finite;
  stats_.clipped_action_values += result.sanitized.clipped;

  for (int agent = 0; agent < kNumAgents; ++agent) {
    const MalfunctionSpec& spec = malfunctions_[agent];
    result.recorded_action[agent] = RecordedAction(spec, clean[agent]);
    result.applied_control[agent] = ApplyMalfunction(spec, clean[agent], noise_rng_);
    const LegIndices& leg = model_->leg(agent);
    data_->ctrl[leg.hip_actuator] = result.applied_control[agent][0];
    data_->ctrl[leg.ankle_actuator] = result.applied_control[agent][1];
  }

  const double x_before = data_->qpos[0];
  ClearBadStateWarnings();
  try {
    for (int substep = 0; substep < config_.frame_skip; ++substep) {
      ApplyJointLocks();
      mj_step(m_, data_);
      if (const char* bad = BadState()) {
        return EndDiverged(std::move(result), std::string(bad) + " in mj_step " + std::to_string(substep));
      }
    }
    // cfrc_ext is filled only by this call (RK4 leaves kinematics at its last stage, as Gymnasium reads
    // them).
    mj_rnePostConstraint(m_, data_);
  } catch (const MujocoError& e) {
    return EndDiverged(std::move(result), e.what());
  }
  const JointObservation last_good = observations_;
  BuildObservations();
  if (!ObservationsFinite()) {
    observations_ = last_good;
    return EndDiverged(std::move(result), "non-finite observation");
  }

  result.observations = observations_;
  result.torso_x = data_->qpos[0];
  result.torso_y = data_->qpos[1];
  result.upside_down = TorsoUpsideDown(data_->qpos + 3);
  result.reward =
      ComputeReward(config_, x_before, result.torso_x, dt_, result.upside_down, result.applied_control);
  result.terminal = result.upside_down;
  result.truncated = !result.terminal && episode_step_ >= config_.max_episode_steps;
  if (result.terminal) ++stats_.flips;
  episode_over_ = result.done();
  return result;
}

StepResult AntEnv::EndDiverged(StepResult result, const std::string& reason) {
  spdlog::warn("AntEnv: simulation diverged at episode step {} ({}); episode ends as truncated",
               episode_step_, reason);
  // MuJoCo has already reset the state (or left it undefined after an error): put it back to a clean qpos0.
  mj_resetData(m_, data_);
  for (int agent = 0; agent < kNumAgents; ++agent) lock_targets_[agent].reset();
  result.observations = observations_;  // the last good observation, finite by construction
  result.reward = RewardTerms{};
  result.diverged = true;
  result.truncated = true;
  result.terminal = false;
  result.torso_x = 0.0;
  result.torso_y = 0.0;
  ++stats_.diverged_episodes;
  episode_over_ = true;
  return result;
}

bool AntEnv::ObservationsFinite() const {
  for (const AgentObservation& o : observations_) {
    for (float v : o) {
      if (!std::isfinite(v)) return false;
    }
  }
  return true;
}

void AntEnv::BuildObservations() {
  namespace ix = obs_index;
  const mjtNum* qpos = data_->qpos;
  const mjtNum* qvel = data_->qvel;
  const double clip = config_.contact_force_clip;
  auto put_wrench = [&](AgentObservation& o, int at, int body) {
    const mjtNum* f = data_->cfrc_ext + 6 * body;
    for (int k = 0; k < ix::kContactForceValues; ++k)
      o[at + k] = static_cast<float>(std::clamp(f[k], -clip, clip));
  };
  for (int agent = 0; agent < kNumAgents; ++agent) {
    const LegIndices& leg = model_->leg(agent);
    AgentObservation& o = observations_[agent];
    o[ix::kHipAngle] = static_cast<float>(qpos[leg.hip_qpos]);
    o[ix::kAnkleAngle] = static_cast<float>(qpos[leg.ankle_qpos]);
    o[ix::kHipVelocity] = static_cast<float>(qvel[leg.hip_dof]);
    o[ix::kAnkleVelocity] = static_cast<float>(qvel[leg.ankle_dof]);
    put_wrench(o, ix::kTorsoContactForce, model_->torso_body());
    for (int b = 0; b < 3; ++b)
      put_wrench(o, ix::kLegContactForce + b * ix::kContactForceValues, leg.bodies[b]);
    int other = 0;
    for (int a = 0; a < kNumAgents; ++a) {
      if (a == agent) continue;
      o[ix::kOtherHipAngles + other++] = static_cast<float>(qpos[model_->leg(a).hip_qpos]);
    }
    for (int k = 0; k < 5; ++k) o[ix::kTorsoHeight + k] = static_cast<float>(qpos[2 + k]);
    for (int k = 0; k < 6; ++k) o[ix::kTorsoVelocity + k] = static_cast<float>(qvel[k]);
  }
}

}  // namespace rqf
