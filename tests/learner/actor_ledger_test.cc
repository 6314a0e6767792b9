// The ledger behind each actor's insert credit: lost samples are counted as spent credit, from the gap before a
// batch's env_steps_before and from a heartbeat's count of env steps sent that stays ahead past the grace.
#include "learner/actor_ledger.h"

#include <chrono>

#include <gtest/gtest.h>

namespace rqf {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = ActorLedger::Clock;

constexpr auto kGrace = seconds(5);

TEST(ActorLedgerTest, BatchesInOrderAreReceivedAndNothingIsLost) {
  ActorLedger ledger;
  EXPECT_EQ(ledger.OnBatch(/*env_steps_before=*/0, /*steps=*/50), 0);
  EXPECT_EQ(ledger.OnBatch(/*env_steps_before=*/50, /*steps=*/50), 0);
  EXPECT_EQ(ledger.env_steps_received, 100);
  EXPECT_EQ(ledger.env_steps_lost, 0);
  EXPECT_EQ(ledger.env_steps_accounted(), 100);
  EXPECT_EQ(ledger.batches_accepted, 2);
}

TEST(ActorLedgerTest, AGapBeforeABatchCountsItsEnvStepsExactlyAsLost) {
  ActorLedger ledger;
  ledger.OnBatch(0, 50);
  // Batches of 50, 20 and 30 steps were lost: the next says 150 were sent before it.
  EXPECT_EQ(ledger.OnBatch(/*env_steps_before=*/150, /*steps=*/50), 100);
  EXPECT_EQ(ledger.env_steps_received, 100);
  EXPECT_EQ(ledger.env_steps_lost, 100);
  EXPECT_EQ(ledger.env_steps_accounted(), 200);  // what the actor has sent: its credit is granted from here
}

TEST(ActorLedgerTest, ABatchThatDoesNotSayWhatWasSentBeforeCountsOnlyAsReceived) {
  ActorLedger ledger;  // an old recording: env_steps_before is 0 throughout
  ledger.OnBatch(0, 50);
  EXPECT_EQ(ledger.OnBatch(0, 50), 0);
  EXPECT_EQ(ledger.env_steps_received, 100);
  EXPECT_EQ(ledger.env_steps_lost, 0);
}

TEST(ActorLedgerTest, AHeartbeatAheadOfTheReceivedStepsCountsThemLostOnlyAfterTheGrace) {
  ActorLedger ledger;
  ledger.OnBatch(0, 100);
  const Clock::time_point t0 = Clock::now();
  // The actor says 250 sent; 150 are on their way or lost at the tail of the stream.
  EXPECT_EQ(ledger.OnSentCount(250, t0, kGrace), 0);
  EXPECT_EQ(ledger.OnSentCount(250, t0 + seconds(4), kGrace), 0);
  EXPECT_EQ(ledger.env_steps_lost, 0);
  EXPECT_EQ(ledger.OnSentCount(250, t0 + seconds(5), kGrace), 150);
  EXPECT_EQ(ledger.env_steps_lost, 150);
  EXPECT_EQ(ledger.env_steps_accounted(), 250);
  // Said again, they are not counted twice.
  EXPECT_EQ(ledger.OnSentCount(250, t0 + seconds(20), kGrace), 0);
  EXPECT_EQ(ledger.env_steps_lost, 150);
}

TEST(ActorLedgerTest, StepsInFlightThatArriveWithinTheGraceAreNotLost) {
  ActorLedger ledger;
  const Clock::time_point t0 = Clock::now();
  EXPECT_EQ(ledger.OnSentCount(100, t0, kGrace), 0);
  ledger.OnBatch(0, 100);
  // The actor keeps sending; each heartbeat is ahead by what is in flight, and each arrives in time.
  EXPECT_EQ(ledger.OnSentCount(200, t0 + seconds(3), kGrace), 0);
  ledger.OnBatch(100, 100);
  EXPECT_EQ(ledger.OnSentCount(300, t0 + seconds(6), kGrace), 0);
  ledger.OnBatch(200, 100);
  EXPECT_EQ(ledger.OnSentCount(300, t0 + seconds(12), kGrace), 0);
  EXPECT_EQ(ledger.env_steps_lost, 0);
}

TEST(ActorLedgerTest, OnlyTheStepsSentBeforeTheGraceBeganAreCountedLost) {
  ActorLedger ledger;
  const Clock::time_point t0 = Clock::now();
  ledger.OnSentCount(100, t0, kGrace);
  // 100 more sent 4 s later may still be on their way when the first 100 are given up.
  EXPECT_EQ(ledger.OnSentCount(200, t0 + seconds(4), kGrace), 0);
  EXPECT_EQ(ledger.OnSentCount(200, t0 + seconds(5), kGrace), 100);
  EXPECT_EQ(ledger.OnSentCount(200, t0 + seconds(9), kGrace), 0);
  EXPECT_EQ(ledger.OnSentCount(200, t0 + seconds(10), kGrace), 100);
  EXPECT_EQ(ledger.env_steps_lost, 200);
}

TEST(ActorLedgerTest, ABatchCountedLostThatArrivesLateIsReceivedAndTheLostCountGoesDown) {
  ActorLedger ledger;
  ledger.OnBatch(0, 100);
  const Clock::time_point t0 = Clock::now();
  ledger.OnSentCount(200, t0, kGrace);
  ASSERT_EQ(ledger.OnSentCount(200, t0 + kGrace, kGrace), 100);
  // A slow learner takes it after all.
  EXPECT_EQ(ledger.OnBatch(/*env_steps_before=*/100, /*steps=*/100), 0);
  EXPECT_EQ(ledger.env_steps_received, 200);
  EXPECT_EQ(ledger.env_steps_lost, 0);
  EXPECT_EQ(ledger.env_steps_accounted(), 200);  // the credit never goes back
}

TEST(ActorLedgerTest, ACountThatGoesDownStartsTheWatchAgain) {
  ActorLedger ledger;
  ledger.OnBatch(0, 100);
  const Clock::time_point t0 = Clock::now();
  ledger.OnSentCount(5000, t0, kGrace);  // counted for an earlier learner
  // The actor rebased its count to this learner's (100) and sent 50 more.
  EXPECT_EQ(ledger.OnSentCount(150, t0 + seconds(1), kGrace), 0);
  EXPECT_EQ(ledger.OnSentCount(150, t0 + seconds(5), kGrace), 0);  // 4 s after the new count: within the grace
  EXPECT_EQ(ledger.OnSentCount(150, t0 + seconds(6), kGrace), 50);
  EXPECT_EQ(ledger.env_steps_lost, 50);
}

TEST(ActorLedgerTest, ARestartedActorProcessStartsAFreshCount) {
  ActorLedger ledger;
  ledger.OnBatch(0, 50);
  ledger.OnBatch(150, 50);
  ASSERT_EQ(ledger.env_steps_lost, 100);
  ledger.OnRestart();
  EXPECT_EQ(ledger.restarts, 1);
  EXPECT_EQ(ledger.env_steps_received, 0);
  EXPECT_EQ(ledger.env_steps_lost, 0);
  EXPECT_EQ(ledger.OnBatch(0, 50), 0);
  EXPECT_EQ(ledger.env_steps_accounted(), 50);
}

}  // namespace
}  // namespace rqf
