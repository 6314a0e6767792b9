// The malfunction detector on constructed streams: four legs whose joints respond to their actions
// (v' = 0.8 v + 0.5 u + noise, u the control the motor gets), a team return that follows a learning curve, and,
// at one episode, a malfunction of one leg in one of the four modes. Each mode must be detected on the right
// agent soon after it starts; a healthy stream with a learning curve and an epsilon decay must give no detection.
#include "learner/malfunction_detector.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

namespace rqf {
namespace {

enum class Mode { kHealthy, kZeroAction, kLockedJoint, kInverted, kNoisy };

const char* ModeName(Mode mode) {
  switch (mode) {
    case Mode::kHealthy: return "healthy";
    case Mode::kZeroAction: return "zero_action";
    case Mode::kLockedJoint: return "locked_joint";
    case Mode::kInverted: return "inverted";
    case Mode::kNoisy: return "noisy(0.3)";
  }
  return "?";
}

struct Stream {
  int64_t episodes = 2400;
  int64_t malfunction_episode = 2000;  // from this episode on, `broken` is in `mode`
  Mode mode = Mode::kHealthy;
  int broken = 0;
  double epsilon_decay_episodes = 5000;  // epsilon 1 -> 0.05 linearly
  double return_drop = 60;               // the team return's fall at malfunction_episode (whatever the mode)
  uint64_t seed = 1;
};

// Feeds `stream` to `detector`; returns its first detection, if any.
std::optional<Detection> Feed(const Stream& stream, MalfunctionDetector& detector) {
  std::mt19937_64 rng(stream.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<std::array<double, 2>> velocity(4, {0.0, 0.0});
  std::vector<JointTransition> joints(4);
  std::optional<Detection> first;
  for (int64_t e = 0; e < stream.episodes; ++e) {
    const double epsilon = std::max(0.05, 1.0 - 0.95 * double(e) / stream.epsilon_decay_episodes);
    const bool broken_now = stream.mode != Mode::kHealthy && e >= stream.malfunction_episode;
    for (int t = 0; t < 100; ++t) {
      for (int j = 0; j < 4; ++j) {
        for (int k = 0; k < 2; ++k) {
          // The agent's action: uniform with probability epsilon, else a gait with exploration noise.
          double a = uniform(rng) < 2 * epsilon - 1 ? uniform(rng)
                                                    : 0.8 * std::sin(0.3 * t + 1.7 * j + 0.9 * k) + 0.1 * normal(rng);
          a = std::clamp(a, -1.0, 1.0);
          double control = a, recorded = a;
          const bool mine = broken_now && j == stream.broken;
          if (mine && stream.mode == Mode::kZeroAction) control = recorded = 0.0;  // replay stores the zeros
          if (mine && stream.mode == Mode::kInverted) control = -a;
          if (mine && stream.mode == Mode::kNoisy) control = std::clamp(a + 0.3 * normal(rng), -1.0, 1.0);
          const double v = velocity[j][k];
          double next = 0.8 * v + 0.5 * control + 0.05 * normal(rng);
          if (mine && stream.mode == Mode::kLockedJoint) next = 0.0;  // held: the joint does not move
          joints[j].velocity[k] = v;
          joints[j].next_velocity[k] = next;
          joints[j].action[k] = recorded;
          velocity[j][k] = next;
        }
      }
      detector.OnTransition(joints);
    }
    // The team return: a learning curve, noise, and the fall at the malfunction.
    double team_return = -150 + 250 * (1 - std::exp(-double(e) / 1500)) + 15 * normal(rng);
    if (e >= stream.malfunction_episode) team_return -= stream.return_drop;
    if (auto d = detector.OnEpisode(e, team_return); d && !first) first = d;
  }
  return first;
}

TEST(MalfunctionDetectorTest, EachModeIsDetectedOnTheRightLegWithinFiftyEpisodes) {
  for (Mode mode : {Mode::kZeroAction, Mode::kLockedJoint, Mode::kInverted, Mode::kNoisy}) {
    for (int broken = 0; broken < 4; ++broken) {
      Stream stream;
      stream.mode = mode;
      stream.broken = broken;
      stream.seed = 10 + broken;
      MalfunctionDetector detector{MalfunctionDetectorOptions{}};
      const std::optional<Detection> d = Feed(stream, detector);
      const std::string what = std::string(ModeName(mode)) + " of agent " + std::to_string(broken);
      ASSERT_TRUE(d.has_value()) << what << ": not detected";
      EXPECT_EQ(d->agent, broken) << what;
      EXPECT_GE(d->episode, stream.malfunction_episode) << what << ": a detection before the malfunction";
      EXPECT_LE(d->episode - stream.malfunction_episode, 50) << what;
      EXPECT_GE(d->evidence, detector.options().min_evidence) << what;
    }
  }
}

TEST(MalfunctionDetectorTest, AHealthyStreamWithALearningCurveAndEpsilonDecayGivesNoAlarm) {
  for (uint64_t seed : {1, 2, 3}) {
    Stream stream;
    stream.episodes = 10000;  // the whole epsilon decay and the learning curve's rise and plateau
    stream.mode = Mode::kHealthy;
    stream.return_drop = 0;
    stream.seed = seed;
    MalfunctionDetector detector{MalfunctionDetectorOptions{}};
    EXPECT_EQ(Feed(stream, detector), std::nullopt) << "seed " << seed;
    EXPECT_TRUE(detector.detections().empty());
  }
}

TEST(MalfunctionDetectorTest, NoAlarmBeforeTheWarmUpAndNoneAboveTheThreshold) {
  Stream stream;
  stream.mode = Mode::kInverted;
  stream.broken = 2;
  stream.malfunction_episode = 100;  // inside the warm-up of 300 episodes
  stream.episodes = 200;
  MalfunctionDetector early{MalfunctionDetectorOptions{}};
  EXPECT_EQ(Feed(stream, early), std::nullopt);

  stream.malfunction_episode = 2000;
  stream.episodes = 2400;
  MalfunctionDetectorOptions deaf;
  deaf.threshold = 1e9;
  deaf.strong_evidence = 1e9;
  MalfunctionDetector never{deaf};
  EXPECT_EQ(Feed(stream, never), std::nullopt);
  EXPECT_FALSE(never.alarmed());
}

TEST(MalfunctionDetectorTest, AFallOfTheReturnWithNoLegBehavingDifferentlyNamesNoAgent) {
  // The return falls as at a malfunction, but every leg responds as before: the alarm sounds, no agent stands
  // out, and after identify_within_episodes the detector gives the alarm up.
  Stream stream;
  stream.mode = Mode::kHealthy;  // the fall of 60 at episode 2000 stays
  MalfunctionDetector detector{MalfunctionDetectorOptions{}};
  EXPECT_EQ(Feed(stream, detector), std::nullopt);
  EXPECT_TRUE(detector.detections().empty());
  EXPECT_GE(detector.alarms_given_up(), 1);  // the fall was seen
}

TEST(MalfunctionDetectorTest, ALegThatBreaksWithoutTheReturnFallingIsFoundByItsEvidence) {
  for (Mode mode : {Mode::kLockedJoint, Mode::kInverted}) {
    Stream stream;
    stream.mode = mode;
    stream.broken = 3;
    stream.return_drop = 0;  // the team does not notice
    MalfunctionDetector detector{MalfunctionDetectorOptions{}};
    const std::optional<Detection> d = Feed(stream, detector);
    ASSERT_TRUE(d.has_value()) << ModeName(mode);
    EXPECT_EQ(d->agent, 3) << ModeName(mode);
    EXPECT_TRUE(d->by_evidence) << ModeName(mode);
    EXPECT_LE(d->episode - stream.malfunction_episode, 50) << ModeName(mode);
  }
}

TEST(MalfunctionDetectorTest, ALastingMalfunctionIsNamedOnceThoughTheDetectorReArms) {
  for (Mode mode : {Mode::kZeroAction, Mode::kInverted}) {
    Stream stream;
    stream.mode = mode;
    stream.broken = 3;
    stream.episodes = 5000;  // the detector re-arms 1,000 episodes after its detection at ~2,000, twice over
    MalfunctionDetector detector{MalfunctionDetectorOptions{}};
    Feed(stream, detector);
    ASSERT_EQ(detector.detections().size(), 1u) << ModeName(mode);
    EXPECT_EQ(detector.detections()[0].agent, 3) << ModeName(mode);
  }
}

TEST(MalfunctionDetectorTest, ARepairedLegMayBeNamedAgain) {
  Stream first;
  first.mode = Mode::kZeroAction;
  first.broken = 3;
  first.episodes = 3000;
  MalfunctionDetector detector{MalfunctionDetectorOptions{}};
  Feed(first, detector);
  ASSERT_EQ(detector.detections().size(), 1u);
  EXPECT_TRUE(detector.named(3));

  detector.Readmit(3);  // repaired: the same leg breaks again later (episodes counted on from 0 again)
  EXPECT_FALSE(detector.named(3));
  Stream second = first;
  second.malfunction_episode = 3500;  // the detector re-armed at ~3,000
  second.episodes = 4000;
  second.mode = Mode::kInverted;
  second.seed = 7;
  Feed(second, detector);
  ASSERT_EQ(detector.detections().size(), 2u);
  EXPECT_EQ(detector.detections()[1].agent, 3);
  EXPECT_GE(detector.detections()[1].episode, 3500);
}

TEST(MalfunctionDetectorTest, TheMinimumEvidenceIsRespected) {
  Stream stream;
  stream.mode = Mode::kNoisy;
  stream.broken = 1;
  MalfunctionDetectorOptions strict;
  strict.min_evidence = 1e6;
  strict.strong_evidence = 1e6;
  MalfunctionDetector detector{strict};
  EXPECT_EQ(Feed(stream, detector), std::nullopt);
}

}  // namespace
}  // namespace rqf
