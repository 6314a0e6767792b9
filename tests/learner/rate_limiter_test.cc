#include "learner/rate_limiter.h"

#include <limits>
#include <thread>

#include <gtest/gtest.h>

namespace rqf {
namespace {

TEST(RateLimiterTest, AllowsNoUpdateBeforeTheWarmUp) {
  RateLimiter limiter({/*env_steps_per_update=*/10, /*warmup_env_steps=*/100, /*slack_updates=*/5});
  limiter.OnInserted(99);
  EXPECT_EQ(limiter.PendingUpdates(), 0);
  limiter.OnInserted(1);
  EXPECT_EQ(limiter.PendingUpdates(), 0);
  limiter.OnInserted(10);
  EXPECT_EQ(limiter.PendingUpdates(), 1);
}

TEST(RateLimiterTest, AllowsOneUpdatePerTenEnvSteps) {
  RateLimiter limiter({10, 0, 1000});
  limiter.OnInserted(95);
  EXPECT_EQ(limiter.PendingUpdates(), 9);
  for (int i = 0; i < 9; ++i) limiter.OnUpdated();
  EXPECT_EQ(limiter.PendingUpdates(), 0);
  limiter.OnInserted(5);
  EXPECT_EQ(limiter.PendingUpdates(), 1);
}

TEST(RateLimiterTest, ThrottlesActorsWhenTheLearnerFallsBehind) {
  RateLimiter limiter({/*env_steps_per_update=*/10, /*warmup_env_steps=*/50, /*slack_updates=*/3});
  EXPECT_EQ(limiter.InsertCredit(), 50 + 30);
  limiter.OnInserted(80);
  EXPECT_EQ(limiter.InsertCredit(), 0);  // 3 updates owed: the actors must wait
  limiter.OnUpdated();
  EXPECT_EQ(limiter.InsertCredit(), 10);  // each update buys 10 more env steps
}

TEST(RateLimiterTest, TheRatioHoldsWhateverTheNumberOfActors) {
  // Actors insert as fast as their credit lets them; the learner updates whenever allowed.
  for (int actors : {1, 4, 16}) {
    RateLimiter limiter({10, 100, 5});
    for (int round = 0; round < 500; ++round) {
      for (int a = 0; a < actors; ++a) {
        const int64_t chunk = std::min<int64_t>(limiter.InsertCredit(), 7);
        if (chunk > 0) limiter.OnInserted(chunk);
      }
      if (limiter.PendingUpdates() > 0) limiter.OnUpdated();
    }
    const double ratio = double(limiter.inserted() - 100) / double(limiter.updates());
    EXPECT_NEAR(ratio, 10.0, 0.5) << actors << " actors";
  }
}

TEST(RateLimiterTest, AsynchronousModeNeverThrottles) {
  RateLimiter limiter({10, 20, 1, /*asynchronous=*/true});
  EXPECT_EQ(limiter.InsertCredit(), std::numeric_limits<int64_t>::max());
  EXPECT_EQ(limiter.PendingUpdates(), 0);  // still waits for the warm-up
  limiter.OnInserted(20);
  EXPECT_GT(limiter.PendingUpdates(), 1000);
}

TEST(RateLimiterTest, WaitForPendingUpdateWakesOnInsert) {
  RateLimiter limiter({10, 0, 5});
  std::thread actor([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    limiter.OnInserted(10);
  });
  EXPECT_TRUE(limiter.WaitForPendingUpdate(std::chrono::milliseconds(5000)));
  actor.join();
  EXPECT_FALSE(RateLimiter({10, 0, 5}).WaitForPendingUpdate(std::chrono::milliseconds(10)));
}

}  // namespace
}  // namespace rqf
