// The insert credit survives lost transitions (issue 22): env steps an actor sent that never reached the learner
// are counted as spent, from the gap before a later batch or from the actor's heartbeat, so that the credit the
// control state grants stays ahead of what the actor has sent and the run goes on.
#include <chrono>
#include <memory>

#include <gtest/gtest.h>

#include "learner/learner_engine.h"
#include "tests/learner/learner_test_util.h"

namespace rqf {
namespace {

using std::chrono::seconds;
using testing::MakeBatch;
using testing::SmallConfig;

std::unique_ptr<LearnerEngine> MakeEngine(const config::RunConfig& config) {
  LearnerEngineOptions options;
  options.run_id = testing::kRunId;
  options.lost_transitions_grace = std::chrono::milliseconds(5000);
  auto engine = LearnerEngine::Create(config, options);
  EXPECT_TRUE(engine.ok()) << engine.status().ToString();
  return std::move(engine).value();
}

const InsertCredit& CreditOf(const Control& control, uint32_t actor) {
  for (const InsertCredit& credit : control.insert_credit()) {
    if (credit.actor_id() == actor) return credit;
  }
  ADD_FAILURE() << "no credit for actor " << actor;
  return control.insert_credit().front();
}

TransitionBatch BatchAfter(const LearnerEngine& engine, uint32_t actor, uint64_t sequence, uint64_t env_steps_before,
                           int steps, Rng& rng) {
  TransitionBatch batch = MakeBatch(engine.config_hash(), actor, sequence, steps, rng);
  batch.env_steps_before(env_steps_before);
  return batch;
}

// Not lockstep, so that no update runs unless asked: the credit is then warm-up (100) + tolerance (100),
// 100 per actor of the two.
const char kNoLockstep[] = "learner { lockstep: false }";

TEST(LostTransitionsCreditTest, EnvStepsLostBeforeABatchAreCountedAndGrantedAgainstLikeReceivedOnes) {
  auto engine = MakeEngine(SmallConfig(kNoLockstep));
  Rng rng(1);
  ASSERT_EQ(engine->Ingest(BatchAfter(*engine, 0, 0, 0, 20, rng)), std::nullopt);
  // Batches 1 and 2 (40 env steps) were lost on the wire; batch 3 says 60 were sent before it.
  ASSERT_EQ(engine->Ingest(BatchAfter(*engine, 0, 3, 60, 20, rng)), std::nullopt);
  const Control control = engine->ControlState();
  const InsertCredit& credit = CreditOf(control, 0);
  EXPECT_EQ(credit.env_steps_received(), 40u);
  EXPECT_EQ(credit.env_steps_lost(), 40u);
  // The rate limiter's credit left: 200 - 40 inserted = 160, 80 per actor, beyond the 80 the actor has sent.
  EXPECT_EQ(credit.env_steps_allowed(), 80u + 80u);
  EXPECT_EQ(engine->Stats().env_steps_lost, 40);
  EXPECT_EQ(engine->Stats().env_steps_lost_by_actor.at(0), 40);
}

TEST(LostTransitionsCreditTest, AnActorOutOfCreditWhoseLastBatchesWereLostGetsCreditAgainAfterTheGrace) {
  auto engine = MakeEngine(SmallConfig(kNoLockstep));
  Rng rng(2);
  // Actor 0 sent its share of 100: 60 arrived, the last 40 were lost, and no later batch shows the gap.
  ASSERT_EQ(engine->Ingest(BatchAfter(*engine, 0, 0, 0, 60, rng)), std::nullopt);
  ASSERT_EQ(engine->Ingest(BatchAfter(*engine, 1, 0, 0, 100, rng)), std::nullopt);
  // Credit now: 200 - 160 = 40, 20 per actor: actor 0 may send up to 80, and it has sent 100: it waits.
  EXPECT_EQ(CreditOf(engine->ControlState(), 0).env_steps_allowed(), 80u);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(engine->OnActorSentCount(0, /*env_steps_sent=*/100, t0), 0);
  EXPECT_EQ(engine->OnActorSentCount(0, 100, t0 + seconds(3)), 0);  // may still be on its way
  EXPECT_EQ(CreditOf(engine->ControlState(), 0).env_steps_allowed(), 80u);
  EXPECT_EQ(engine->OnActorSentCount(0, 100, t0 + seconds(5)), 40);
  const InsertCredit credit = CreditOf(engine->ControlState(), 0);
  EXPECT_EQ(credit.env_steps_lost(), 40u);
  EXPECT_EQ(credit.env_steps_allowed(), 100u + 20u);  // ahead of the 100 sent again
}

TEST(LostTransitionsCreditTest, UpdatesRunOnlyOnReceivedEnvStepsWhateverWasLost) {
  auto engine = MakeEngine(SmallConfig(kNoLockstep));
  Rng rng(3);
  ASSERT_EQ(engine->Ingest(BatchAfter(*engine, 0, 0, 0, 100, rng)), std::nullopt);
  ASSERT_EQ(engine->Ingest(BatchAfter(*engine, 0, 5, 500, 100, rng)), std::nullopt);  // 400 lost
  // 200 received: warm-up 100, then 10 updates; the lost steps buy none.
  EXPECT_EQ(engine->RunPendingUpdates(1000), 10);
  EXPECT_EQ(engine->Stats().env_steps, 200);
  EXPECT_EQ(engine->Stats().env_steps_lost, 400);
}

}  // namespace
}  // namespace rqf
