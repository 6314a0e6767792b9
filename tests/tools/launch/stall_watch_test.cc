// The launcher's watch for a run that makes no progress while not paused (issue 22: learner and actors waiting
// for each other, no process dead).
#include "tools/launch/stall_watch.h"

#include <chrono>

#include <gtest/gtest.h>

namespace rqf {
namespace {

using std::chrono::seconds;
using Verdict = StallWatch::Verdict;

constexpr RunCounters kAt{/*env_steps=*/1000, /*episodes=*/10, /*episode_reports=*/12};

TEST(StallWatchTest, WarnsOnceWhenTheCountersStandStillThenRecovers) {
  StallWatch watch(seconds(60), seconds(300));
  const auto t0 = StallWatch::Clock::now();
  EXPECT_EQ(watch.Observe(kAt, /*paused=*/false, t0), Verdict::kFine);
  EXPECT_EQ(watch.Observe(kAt, false, t0 + seconds(59)), Verdict::kFine);
  EXPECT_EQ(watch.Observe(kAt, false, t0 + seconds(60)), Verdict::kWarn);
  EXPECT_EQ(watch.Observe(kAt, false, t0 + seconds(61)), Verdict::kFine);  // once per stall
  EXPECT_EQ(watch.stalled_for(t0 + seconds(100)), seconds(100));
  EXPECT_EQ(watch.Observe(kAt, false, t0 + seconds(300)), Verdict::kRecover);
  // The watch starts over after a recovery.
  EXPECT_EQ(watch.Observe(kAt, false, t0 + seconds(359)), Verdict::kFine);
  EXPECT_EQ(watch.Observe(kAt, false, t0 + seconds(360)), Verdict::kWarn);
}

TEST(StallWatchTest, AnyCounterThatMovesIsProgress) {
  StallWatch watch(seconds(60), seconds(0));
  const auto t0 = StallWatch::Clock::now();
  watch.Observe(kAt, false, t0);
  RunCounters eval_only = kAt;
  ++eval_only.episode_reports;  // a final test: only eval episodes arrive
  EXPECT_EQ(watch.Observe(eval_only, false, t0 + seconds(50)), Verdict::kFine);
  RunCounters warm_up = eval_only;
  warm_up.env_steps += 100;
  EXPECT_EQ(watch.Observe(warm_up, false, t0 + seconds(100)), Verdict::kFine);
  EXPECT_EQ(watch.Observe(warm_up, false, t0 + seconds(159)), Verdict::kFine);
  EXPECT_EQ(watch.Observe(warm_up, false, t0 + seconds(160)), Verdict::kWarn);
}

TEST(StallWatchTest, APausedRunIsNotStalled) {
  StallWatch watch(seconds(60), seconds(300));
  const auto t0 = StallWatch::Clock::now();
  watch.Observe(kAt, false, t0);
  for (int s = 10; s <= 1000; s += 10) EXPECT_EQ(watch.Observe(kAt, /*paused=*/true, t0 + seconds(s)), Verdict::kFine);
  // Resumed, it gets the whole bound again.
  EXPECT_EQ(watch.Observe(kAt, false, t0 + seconds(1059)), Verdict::kFine);
  EXPECT_EQ(watch.Observe(kAt, false, t0 + seconds(1060)), Verdict::kWarn);
}

TEST(StallWatchTest, NeverRecoversWhenRecoveryIsOff) {
  StallWatch watch(seconds(60), seconds(0));
  const auto t0 = StallWatch::Clock::now();
  watch.Observe(kAt, false, t0);
  EXPECT_EQ(watch.Observe(kAt, false, t0 + seconds(60)), Verdict::kWarn);
  EXPECT_EQ(watch.Observe(kAt, false, t0 + seconds(100000)), Verdict::kFine);
}

}  // namespace
}  // namespace rqf
