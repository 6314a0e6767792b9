// MalfunctionDetector: finds, from the data the learner already has, that a leg broke and which one, without
// being told by the schedule (issue: "Detect the malfunction and the broken leg from the data").
//
// When — a one-sided CUSUM (Page's test) on the training episodes' team return against its own recent level:
//   z_t   = (x_t - m_{t-1}) / s_{t-1}      x_t the return of episode t; m, s an exponentially weighted mean and
//                                          standard deviation of the returns (span `baseline_episodes`)
//   g_t   = max(0, g_{t-1} - z_t - drift)  grows only while returns fall below their level by more than `drift`
//                                          standard deviations; a rising learning curve (z > 0) keeps it at 0
//   alarm when g_t > threshold, once `warmup_episodes` have been seen. The level m adapts, so a slow change
//   (the ε decay, learning) is absorbed; a drop of several standard deviations that lasts is not.
//
// Who — per agent j and joint k (hip, ankle), a model of how the joint responds to its action, fitted online
// on the replayed transitions: Δv = v'_k - v_k ≈ θ · x, x = [a_k, a_o, v_k, v_o, q_k, q_o, 1] with o the leg's
// other joint and q the joint angles (the leg's coupling and its joint-limit and gravity terms: the better the
// healthy response is explained, the more a change of it stands out) (recursive least squares, no forgetting: the
// response is physics, which only a malfunction changes, so the model keeps the healthy response and its error
// stays high after one; with forgetting the covariance blew up once a gait made a and v nearly collinear).
// Two exponentially weighted averages of each quantity, fast (span `fast_samples`) and slow (`slow_samples`):
//   response error   e = Δv - θ · x before the update; its mean square rises when the motion no
//                    longer follows the action (inverted: the opposite sign; noisy: added variance)
//   joint activity   |v_k|; it falls when the leg stops being driven (zero_action: whatever the recorded
//                    action says) or is held (locked_joint)
//   response gain    r = 1 + E_fast[e a] / (θ_a E_fast[a²]): the joint's recent gain from action to motion as a
//                    fraction of its fitted one (the residual of a least-squares fit is uncorrelated with the
//                    action, so r ≈ 1 while healthy; held: 0; inverted: −1). Its evidence is 1 / max(r, 0.1),
//                    counted only while the recent actions vary (E_fast[a²] ≥ 10% of E_slow[a²]) and the fitted
//                    gain explains a share of the motion (|θ_a| √E_slow[a²] ≥ 10% of the error's √E_slow[e²])
//   added noise      R = the mean over the leg's two joints of the fast/slow error ratio. Noise on the actions
//                    (noisy) adds variance to both joints' motion at once, by as little as 20-80% where the
//                    healthy response is already hard to predict (Ant's contacts); the mean of two joints halves
//                    the healthy scatter of the ratio. Its evidence rises linearly from 1 at R = 1 + noise_rise/2
//                    to 4 (the default strong_evidence) at R = 1 + noise_rise, and on; a healthy leg's R
//                    stayed below 1.12 in rqf-detect-eval's healthy episodes
// The agent's evidence is the largest of fast/slow error ratio, slow/fast activity ratio and gain evidence over its
// joints, and its noise evidence. At an
// alarm the agent with the largest evidence is named if it is at least `min_evidence` and `min_margin` times the
// second largest; otherwise the detector waits (up to `identify_within_episodes`) for the evidence to separate.
// Strong evidence raises the alarm by itself: one agent's evidence at or above `strong_evidence` (and
// `min_margin` times the runner-up's) for `strong_episodes` episodes in a row, whatever the return does — a leg
// can break without the team's return falling much (a weak policy, a leg that mattered little).
// Nothing here relies on the recorded action being zero.
//
// Pure: no DDS, no files; feed it episodes and transitions in the learner's order. Not thread-safe.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace rqf {

struct MalfunctionDetectorOptions {
  int num_agents = 4;
  // When.
  double baseline_episodes = 200;   // span of the return's mean and standard deviation (episodes)
  double drift = 0.5;               // standard deviations per episode a fall must exceed to count
  double threshold = 12;            // the CUSUM statistic at which the alarm sounds (standard deviations)
  int64_t warmup_episodes = 300;    // no alarm before this many episodes (the level must exist first)
  // Who.
  double fast_samples = 2000;       // span of the fast averages (transitions)
  double slow_samples = 50000;      // span of the slow averages (transitions)
  double min_evidence = 2.0;        // the named agent's evidence must reach this
  double min_margin = 1.5;          // ... and be this many times the runner-up's
  int64_t identify_within_episodes = 200;  // after an alarm, how long to wait for the evidence
  double strong_evidence = 4.0;     // evidence that raises the alarm without the return ...
  int64_t strong_episodes = 5;      // ... when it lasts this many episodes in a row
  double noise_rise = 0.2;          // the leg's error-variance rise that is strong evidence of added noise
  // After a detection the detector re-arms (a malfunction of another leg is a second detection) after this many
  // episodes. A named leg is not named again until Readmit(): its response is learnt anew from the detection on,
  // and while its team learns to walk without it (the leg dragged along differently) its evidence is not asked.
  int64_t rearm_episodes = 1000;
};

struct Detection {
  int64_t episode = 0;        // the training episode at which the agent was named
  int64_t alarm_episode = 0;  // the episode at which the alarm sounded (by the return or by strong evidence)
  int agent = -1;             // the agent named
  double statistic = 0;       // the CUSUM statistic at the alarm (standard deviations)
  double evidence = 0;        // the named agent's evidence
  double runner_up = 0;       // the next agent's
  bool by_evidence = false;   // the alarm was raised by the agent's evidence, not by the return
};

// One agent's two joints at one transition: the joints' angular velocities before and after, and the actions.
struct JointTransition {
  std::array<double, 2> angle{};          // q_k (rad), hip then ankle (obs_index::kHipAngle, kAnkleAngle), before
  std::array<double, 2> velocity{};       // v_k (rad/s), hip then ankle (obs_index::kHipVelocity, kAnkleVelocity)
  std::array<double, 2> next_velocity{};  // v'_k
  std::array<double, 2> action{};         // a_k, as recorded in replay
};

class MalfunctionDetector {
 public:
  explicit MalfunctionDetector(MalfunctionDetectorOptions options);

  const MalfunctionDetectorOptions& options() const { return options_; }

  // One transition of every agent (joints[j] is agent j's), in replay order.
  void OnTransition(const std::vector<JointTransition>& joints);
  // One finished training episode's team return. Returns the detection when an agent is named at this episode.
  std::optional<Detection> OnEpisode(int64_t episode, double team_return);

  double statistic() const { return cusum_; }                // the CUSUM statistic now
  std::vector<double> evidence() const;                      // per agent, now
  bool alarmed() const { return alarm_episode_.has_value(); }  // an alarm waits for an agent
  const std::vector<Detection>& detections() const { return detections_; }
  // Whether `agent` has been named (and not readmitted since).
  bool named(int agent) const { return named_[size_t(agent)]; }
  // The leg was repaired (an operator's repair): it may be named again, from a response model learnt anew.
  void Readmit(int agent);
  // Alarms after which no agent stood out within identify_within_episodes.
  int64_t alarms_given_up() const { return alarms_given_up_; }

 private:
  // Exponentially weighted mean with a bias correction for the first samples.
  struct Average {
    double weight = 0, sum = 0;
    void Add(double value, double span);
    double value() const { return weight > 0 ? sum / weight : 0; }
  };
  // Recursive least squares of Δv on x = [a_k, a_o, v_k, v_o, q_k, q_o, 1] for one joint.
  static constexpr int kRegressors = 7;
  struct JointModel {
    std::array<double, kRegressors> theta{};  // theta[0]: the gain from the joint's own action
    std::array<std::array<double, kRegressors>, kRegressors> covariance{};  // P, starts at 100 I
    Average fast_error, slow_error, fast_activity, slow_activity;
    Average fast_error_action, fast_action_square, slow_action_square;  // E[e a], E[a²] (the response gain)
    int64_t samples = 0;
    JointModel();
  };

  double AgentEvidence(int agent) const;
  static double GainEvidence(const JointModel& m);  // 1 / max(r, 0.1), or 1 where the gain says nothing
  double NoiseEvidence(const std::array<JointModel, 2>& leg) const;  // 1, rising to 4 at noise_rise and on

  MalfunctionDetectorOptions options_;
  std::vector<std::array<JointModel, 2>> agents_;
  std::vector<bool> named_;  // per agent: named by a detection, not readmitted since
  Average return_mean_, return_square_;
  int64_t episodes_ = 0;
  double cusum_ = 0;
  std::optional<int64_t> alarm_episode_;
  double alarm_statistic_ = 0;
  bool alarm_by_evidence_ = false;
  int strong_agent_ = -1;       // the agent whose evidence has been strong ...
  int64_t strong_streak_ = 0;   // ... for this many episodes in a row
  int64_t armed_from_episode_ = 0;
  std::vector<Detection> detections_;
  int64_t alarms_given_up_ = 0;
};

}  // namespace rqf
