#include "learner/malfunction_detector.h"

#include <algorithm>
#include <cmath>

namespace rqf {

void MalfunctionDetector::Average::Add(double value, double span) {
  const double alpha = 1.0 / std::max(1.0, span);
  sum = (1 - alpha) * sum + alpha * value;
  weight = (1 - alpha) * weight + alpha;
}

MalfunctionDetector::JointModel::JointModel() {
  for (int i = 0; i < kRegressors; ++i) covariance[i][i] = 100.0;
}

MalfunctionDetector::MalfunctionDetector(MalfunctionDetectorOptions options)
    : options_(options), agents_(std::max(0, options.num_agents)), named_(agents_.size(), false) {}

void MalfunctionDetector::Readmit(int agent) {
  if (agent < 0 || agent >= int(agents_.size())) return;
  named_[size_t(agent)] = false;
  agents_[size_t(agent)] = {JointModel(), JointModel()};
}

void MalfunctionDetector::OnTransition(const std::vector<JointTransition>& joints) {
  const int n = std::min<int>(int(joints.size()), int(agents_.size()));
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < 2; ++k) {
      JointModel& m = agents_[j][k];
      const int o = 1 - k;  // the leg's other joint
      const JointTransition& t = joints[j];
      const std::array<double, kRegressors> x = {t.action[k], t.action[o], t.velocity[k], t.velocity[o],
                                                 t.angle[k],  t.angle[o],  1.0};
      const double y = t.next_velocity[k] - t.velocity[k];  // Δv
      double prediction = 0;
      for (int i = 0; i < kRegressors; ++i) prediction += m.theta[i] * x[i];
      const double error = y - prediction;  // a priori: before the model sees this sample
      if (m.samples > 0) {  // the first sample's error only measures the zero initial model
        m.fast_error.Add(error * error, options_.fast_samples);
        m.slow_error.Add(error * error, options_.slow_samples);
        m.fast_error_action.Add(error * x[0], options_.fast_samples);
      }
      m.fast_action_square.Add(x[0] * x[0], options_.fast_samples);
      m.slow_action_square.Add(x[0] * x[0], options_.slow_samples);
      const double activity = std::abs(joints[j].velocity[k]);
      m.fast_activity.Add(activity, options_.fast_samples);
      m.slow_activity.Add(activity, options_.slow_samples);
      // RLS: k = P x / (1 + x' P x); theta += k e; P = P - k x' P.
      std::array<double, kRegressors> px{};
      for (int r = 0; r < kRegressors; ++r) {
        for (int c = 0; c < kRegressors; ++c) px[r] += m.covariance[r][c] * x[c];
      }
      double denominator = 1.0;
      for (int i = 0; i < kRegressors; ++i) denominator += x[i] * px[i];
      std::array<double, kRegressors> gain{};
      for (int i = 0; i < kRegressors; ++i) gain[i] = px[i] / denominator;
      for (int i = 0; i < kRegressors; ++i) m.theta[i] += gain[i] * error;
      for (int r = 0; r < kRegressors; ++r) {
        for (int c = 0; c < kRegressors; ++c) m.covariance[r][c] -= gain[r] * px[c];
      }

      ++m.samples;
    }
  }
}

double MalfunctionDetector::GainEvidence(const JointModel& m) {
  constexpr double kMinShare = 0.1;  // of the actions' slow mean square, and of the error's slow RMS
  const double fast_a2 = m.fast_action_square.value(), slow_a2 = m.slow_action_square.value();
  const double gain = m.theta[0];
  if (fast_a2 < kMinShare * slow_a2 || slow_a2 <= 0) return 1.0;  // the recorded actions stopped varying
  if (std::abs(gain) * std::sqrt(slow_a2) < kMinShare * std::sqrt(m.slow_error.value())) return 1.0;
  const double ratio = 1.0 + m.fast_error_action.value() / (gain * fast_a2);
  return 1.0 / std::max(ratio, 0.1);
}

namespace {
constexpr double kFloor = 1e-9;  // keeps ratios finite for a joint that never moved or never erred
}  // namespace

double MalfunctionDetector::NoiseEvidence(const std::array<JointModel, 2>& leg) const {
  double rise = 0;  // the mean over the joints of fast/slow error ratio, minus 1
  for (const JointModel& m : leg) {
    if (m.samples < 2) return 1.0;
    rise += 0.5 * ((m.fast_error.value() + kFloor) / (m.slow_error.value() + kFloor) - 1.0);
  }
  constexpr double kAtNoiseRise = 4.0;  // the evidence at a rise of noise_rise (the default strong_evidence)
  const double half = 0.5 * options_.noise_rise;
  return 1.0 + (kAtNoiseRise - 1.0) * std::max(0.0, rise - half) / half;
}

double MalfunctionDetector::AgentEvidence(int agent) const {
  double evidence = NoiseEvidence(agents_[agent]);
  for (const JointModel& m : agents_[agent]) {
    if (m.samples < 2) continue;
    const double error_ratio = (m.fast_error.value() + kFloor) / (m.slow_error.value() + kFloor);
    const double activity_ratio = (m.slow_activity.value() + kFloor) / (m.fast_activity.value() + kFloor);
    evidence = std::max({evidence, error_ratio, activity_ratio, GainEvidence(m)});
  }
  return evidence;
}

std::vector<double> MalfunctionDetector::evidence() const {
  std::vector<double> values(agents_.size());
  for (int j = 0; j < int(agents_.size()); ++j) values[j] = AgentEvidence(j);
  return values;
}

std::optional<Detection> MalfunctionDetector::OnEpisode(int64_t episode, double team_return) {
  ++episodes_;
  // The CUSUM against the level before this episode, then the level moves.
  const double mean = return_mean_.value();
  const double variance = std::max(0.0, return_square_.value() - mean * mean);
  const double sd = std::sqrt(variance) + 1e-6;
  if (episodes_ > 1) {
    const double z = (team_return - mean) / sd;
    cusum_ = std::max(0.0, cusum_ - z - options_.drift);
  }
  return_mean_.Add(team_return, options_.baseline_episodes);
  return_square_.Add(team_return * team_return, options_.baseline_episodes);

  // The agents' evidence now: the largest, whose it is, and the runner-up (among the legs not named yet).
  const std::vector<double> values = evidence();
  int best = -1;
  double best_value = 0, second = 0;
  for (int j = 0; j < int(values.size()); ++j) {
    if (named_[size_t(j)]) continue;
    if (values[j] > best_value) {
      second = best_value;
      best_value = values[j];
      best = j;
    } else {
      second = std::max(second, values[j]);
    }
  }
  const bool stands_out = best >= 0 && best_value >= options_.min_margin * std::max(second, 1.0);
  if (stands_out && best_value >= options_.strong_evidence) {
    strong_streak_ = best == strong_agent_ ? strong_streak_ + 1 : 1;
    strong_agent_ = best;
  } else {
    strong_streak_ = 0;
    strong_agent_ = -1;
  }

  const bool armed = episodes_ >= options_.warmup_episodes && episode >= armed_from_episode_;
  if (!alarm_episode_ && armed && cusum_ > options_.threshold) {
    alarm_episode_ = episode;
    alarm_statistic_ = cusum_;
    alarm_by_evidence_ = false;
  }
  if (!alarm_episode_ && armed && strong_streak_ >= options_.strong_episodes) {
    alarm_episode_ = episode;
    alarm_statistic_ = cusum_;
    alarm_by_evidence_ = true;
  }
  if (!alarm_episode_) return std::nullopt;

  // An alarm: name the agent whose evidence stands out, or wait for it to.
  if (stands_out && best_value >= options_.min_evidence) {
    Detection detection{episode, *alarm_episode_, best, alarm_statistic_, best_value, second, alarm_by_evidence_};
    detections_.push_back(detection);
    // The named leg's broken response becomes its new normal: its models and averages start again, and it is
    // not named again until it is readmitted (repaired).
    agents_[best] = {JointModel(), JointModel()};
    named_[size_t(best)] = true;
    alarm_episode_.reset();
    cusum_ = 0;
    strong_streak_ = 0;
    strong_agent_ = -1;
    armed_from_episode_ = episode + options_.rearm_episodes;
    return detection;
  }
  if (episode - *alarm_episode_ >= options_.identify_within_episodes) {
    // The return fell but no leg's behaviour changed: not a malfunction of a leg (or not one this can see).
    alarm_episode_.reset();
    cusum_ = 0;
    ++alarms_given_up_;
  }
  return std::nullopt;
}

}  // namespace rqf
