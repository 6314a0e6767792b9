// One episode runner of the multi-agent Ant 4x2 (MaMuJoCo partition, the paper's reward, malfunctions).
//
// Data flow per Step: joint action -> sanitise (rule below) -> malfunction per agent -> ctrl -> frame_skip x
// mj_step (RK4) -> mj_rnePostConstraint (fills cfrc_ext) -> per-agent observations, reward terms, episode
// end. It owns one mjData and shares the read-only AntModel, so K environments in one process cost K mjData.
//
// Thread safety: an AntEnv is used by one thread at a time; different AntEnvs may step concurrently.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <span>

#include "actor/ant_layout.h"
#include "actor/ant_model.h"
#include "actor/malfunction.h"

namespace rqf {

// Where each value sits in an agent's observation (kObsDim = 42 values). Every agent has the same layout,
// filled from its own leg (agent i = leg i + 1). Angles in rad, angular velocities in rad/s.
namespace obs_index {
inline constexpr int kHipAngle = 0;       // own hip qpos
inline constexpr int kAnkleAngle = 1;     // own ankle qpos
inline constexpr int kHipVelocity = 2;    // own hip qvel
inline constexpr int kAnkleVelocity = 3;  // own ankle qvel
// cfrc_ext of a body (com-based external wrench: torque xyz, then force xyz), each value clipped to +-1.
inline constexpr int kTorsoContactForce = 4;  // 6 values, the torso
inline constexpr int kLegContactForce = 10;  // 3 x 6 values: own leg's stub, thigh, foot bodies in that order
inline constexpr int kOtherHipAngles = 28;  // 3 values: the other agents' hip qpos, in increasing agent order
inline constexpr int kTorsoHeight = 31;     // torso z (qpos[2]), m
inline constexpr int kTorsoQuaternion = 32;  // 4 values: qpos[3:7], w x y z
inline constexpr int kTorsoVelocity = 36;  // 6 values: qvel[0:6], linear (world, m/s), angular (torso frame)
inline constexpr int kContactForceValues = 6;
static_assert(kTorsoVelocity + 6 == kObsDim, "observation layout must fill kObsDim exactly");
}  // namespace obs_index

struct AntEnvConfig {
  // Weight of the control cost r_ctrl = w * sum of squared applied controls over all 8 motors (Gymnasium:
  // 0.5).
  double ctrl_cost_weight = 0.5;
  // r_stable, paid on every step that does not end upside down.
  double stable_reward = 0.01;
  // The team reward of the step that ends upside down (that step is terminal).
  double flip_penalty = -100.0;
  // Episode length in env steps; reaching it is a truncation, not a terminal.
  int max_episode_steps = 100;
  // mj_steps per env step (dt = timestep x frame_skip = 0.05 s with the shipped model).
  int frame_skip = 5;
  // Reset: qpos = qpos0 + U(-s, s) on every entry, qvel = s * N(0, 1).
  double reset_noise_scale = 0.1;
  // cfrc_ext values in the observation are clipped to [-c, c].
  double contact_force_clip = 1.0;
  // locked_joint holds each locked joint with a joint torque -k (q - q_lock) - b qdot in qfrc_applied,
  // refreshed before every mj_step (the leg's motors are off meanwhile). Not an equality constraint: in
  // MuJoCo 2.2 eq_active lives in the shared, read-only mjModel, so it cannot differ between environments.
  // k in N m/rad, b in N m s/rad. Stiffer locks drift less (measured: < 0.005 rad over 100 random-action
  // steps with the defaults); sqrt(k / armature) x timestep (0.55 here) must stay well below 1 for the
  // explicit update to be stable.
  double lock_stiffness = 3000.0;
  double lock_damping = 100.0;
  // Seed of the first episode; Reset(seed) reseeds, Reset() continues the stream.
  std::uint64_t seed = 0;

  // Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

// The paper's reward, term by term (all for one env step).
struct RewardTerms {
  double stable = 0.0;     // r_stable: stable_reward unless upside down
  double forward = 0.0;    // r_forward = (torso x after - torso x before) / dt, m/s
  double ctrl_cost = 0.0;  // r_ctrl = ctrl_cost_weight * sum(applied control^2), >= 0
  double flip = 0.0;       // flip_penalty on the step that ends upside down, else 0
  // stable + forward - ctrl_cost normally; exactly `flip` on the flip step (the other terms are still
  // reported).
  double total = 0.0;
};

// The pure reward rule, for a step that moved the torso from x_before to x_after in dt seconds.
RewardTerms ComputeReward(const AntEnvConfig& config, double x_before, double x_after, double dt,
                          bool upside_down, const JointAction& applied_control);

// True iff the torso's z axis points below the horizon: its world-z component (R[2][2] of the free joint's
// quaternion, which equals xmat[9 * torso + 8] after mj_forward) is < 0. Independent of the torso's height.
bool TorsoUpsideDown(const mjtNum* torso_quaternion_wxyz);

// Action rule, per value: NaN -> 0; +-Inf -> +-1; finite values outside [-1, 1] are clipped. Returns the
// number of non-finite values and the number of finite values that were clipped.
struct SanitizeCounts {
  int non_finite = 0;
  int clipped = 0;
};
SanitizeCounts SanitizeAction(JointAction& action);

struct StepResult {
  JointObservation observations{};  // s' per agent (after a divergence: the last good observation, see below)
  JointAction recorded_action{};  // what the transition stores: sanitised action, zeros for zero_action legs
  JointAction applied_control{};  // what the motors received (after malfunctions), per agent [hip, ankle]
  RewardTerms reward;
  bool terminal = false;     // flipped upside down: no bootstrapping
  bool truncated = false;    // time limit or divergence: bootstrap from s' (or drop, if diverged)
  bool diverged = false;     // MuJoCo reported a bad state; rewards are 0, s' is the pre-step observation,
                             // and the transition should not be learned from
  bool upside_down = false;  // the torso is upside down after the step (implies terminal)
  double torso_x = 0.0;      // after the step, m (world)
  double torso_y = 0.0;
  int step = 0;              // 1-based index of this step in its episode
  SanitizeCounts sanitized;  // how many of this step's 8 action values the action rule changed
  bool done() const { return terminal || truncated; }
};

// Running totals since construction.
struct AntEnvStats {
  std::uint64_t steps = 0;
  std::uint64_t episodes = 0;  // resets
  std::uint64_t flips = 0;
  std::uint64_t diverged_episodes = 0;
  std::uint64_t non_finite_action_values = 0;
  std::uint64_t clipped_action_values = 0;
};

class AntEnv {
 public:
  // REQUIRES: model != nullptr. Throws std::invalid_argument on a bad config. Call Reset() before Step().
  AntEnv(std::shared_ptr<const AntModel> model, AntEnvConfig config);
  ~AntEnv();
  AntEnv(const AntEnv&) = delete;
  AntEnv& operator=(const AntEnv&) = delete;

  // Starts an episode from the noisy initial state; reseeds first if `seed` is given. Returns s_0.
  const JointObservation& Reset(std::optional<std::uint64_t> seed = std::nullopt);
  // Starts an episode from a given state (tests, constructed states): qpos (nq), qvel (nv). Throws
  // std::invalid_argument on wrong sizes or non-finite values.
  const JointObservation& ResetToState(std::span<const mjtNum> qpos, std::span<const mjtNum> qvel);

  // Advances one env step. Throws std::logic_error if the episode has ended (or never started).
  StepResult Step(const JointAction& action);

  // Switches agent's malfunction now (between episodes or mid-episode). A locked_joint lock takes the current
  // joint angles (clamped into the joints' ranges) as its hold targets; mid-episode, an inelastic impulse
  // stops the two joints at once (the rest of the ant takes the reaction) and observations() is refreshed,
  // so the next transition starts from the post-onset state. A Reset re-takes the targets from the new
  // initial state, whose locked joints it clamps into range and sets at rest.
  // Throws std::out_of_range / std::invalid_argument.
  void SetMalfunction(int agent, const MalfunctionSpec& spec);
  void ClearMalfunctions();
  const MalfunctionSpec& malfunction(int agent) const { return malfunctions_.at(agent); }
  // Hold targets (rad) of agent's [hip, ankle] while locked; nullopt otherwise.
  std::optional<std::array<double, 2>> lock_target(int agent) const;

  const JointObservation& observations() const { return observations_; }
  bool episode_over() const { return episode_over_; }
  int episode_step() const { return episode_step_; }
  double dt() const { return dt_; }
  const AntEnvConfig& config() const { return config_; }
  const AntEnvStats& stats() const { return stats_; }
  const AntModel& ant() const { return *model_; }
  const mjData* data() const { return data_; }
  // For tests and diagnostics that construct or corrupt states; the env re-reads everything from it.
  mjData* mutable_data() { return data_; }

 private:
  // Common tail of Reset and ResetToState once qpos/qvel are set: derived quantities, lock targets, s_0.
  const JointObservation& BeginEpisode();
  void BuildObservations();
  bool ObservationsFinite() const;
  void CaptureLockTarget(int agent);
  void ApplyJointLocks();
  void ReleaseLock(int agent);
  // Mid-episode onset of a lock: an inelastic impulse stops the leg's two joints (refreshes observations()).
  void StopLockedJoints(int agent);
  // Clears MuJoCo's bad-state counters; BadState() says which fired since.
  void ClearBadStateWarnings();
  const char* BadState() const;
  StepResult EndDiverged(StepResult result, const std::string& reason);

  std::shared_ptr<const AntModel> model_;
  const mjModel* m_;  // == model_->model(), read-only
  mjData* data_;
  AntEnvConfig config_;
  double dt_;
  std::mt19937_64 reset_rng_;  // reset noise
  std::mt19937_64
      noise_rng_;  // noisy-malfunction noise, a separate stream so malfunctions do not shift resets
  std::array<MalfunctionSpec, kNumAgents> malfunctions_{};
  std::array<std::optional<std::array<double, 2>>, kNumAgents> lock_targets_{};
  JointObservation observations_{};
  bool episode_over_ = true;
  int episode_step_ = 0;
  AntEnvStats stats_;
};

}  // namespace rqf
