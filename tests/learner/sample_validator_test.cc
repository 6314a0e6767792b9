#include "learner/sample_validator.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "learner/log_throttle.h"
#include "tests/learner/learner_test_util.h"

namespace rqf {
namespace {

using testing::kRunId;
using testing::MakeBatch;

constexpr uint64_t kHash = 0x1234abcdULL;

SampleValidator MakeValidator() {
  SampleExpectations expectations;
  expectations.run_id = kRunId;
  expectations.config_hash = kHash;
  return SampleValidator(expectations);
}

TEST(SampleValidatorTest, AcceptsAWellFormedBatchOfThisRun) {
  SampleValidator validator = MakeValidator();
  Rng rng(1);
  EXPECT_EQ(validator.Check(MakeBatch(kHash, 0, 0, 5, rng)), std::nullopt);
  EXPECT_EQ(validator.rejected_total(), 0);
  EXPECT_EQ(validator.actors().at(0).env_steps_received, 5);
}

TEST(SampleValidatorTest, RejectsAndCountsEachBadKindByReason) {
  SampleValidator validator = MakeValidator();
  Rng rng(2);
  struct Case {
    const char* what;
    RejectReason expected;
    std::function<void(TransitionBatch&)> spoil;
  };
  const std::vector<Case> cases = {
      {"another run id", RejectReason::kForeignRun, [](TransitionBatch& b) { b.run_id("other-run"); }},
      {"another config hash", RejectReason::kConfigHash,
       [](TransitionBatch& b) { b.config_hash(kHash + 1); }},
      {"three agents", RejectReason::kShape, [](TransitionBatch& b) { b.num_agents(3); }},
      {"41 observations", RejectReason::kShape, [](TransitionBatch& b) { b.obs_dim(41); }},
      {"3 actions", RejectReason::kShape, [](TransitionBatch& b) { b.action_dim(3); }},
      {"zero steps", RejectReason::kShape, [](TransitionBatch& b) { b.num_steps(0); }},
      {"a short obs sequence", RejectReason::kShape, [](TransitionBatch& b) { b.obs().pop_back(); }},
      {"a long reward sequence", RejectReason::kShape,
       [](TransitionBatch& b) { b.team_reward().push_back(0); }},
      {"a short terminal sequence", RejectReason::kShape,
       [](TransitionBatch& b) { b.terminal().pop_back(); }},
      {"more steps than data", RejectReason::kShape,
       [](TransitionBatch& b) { b.num_steps(b.num_steps() + 1); }},
      {"a NaN observation", RejectReason::kNonFinite,
       [](TransitionBatch& b) { b.obs()[7] = std::numeric_limits<float>::quiet_NaN(); }},
      {"an infinite next observation", RejectReason::kNonFinite,
       [](TransitionBatch& b) { b.next_obs()[0] = std::numeric_limits<float>::infinity(); }},
      {"a NaN reward", RejectReason::kNonFinite,
       [](TransitionBatch& b) { b.team_reward()[1] = std::numeric_limits<float>::quiet_NaN(); }},
      {"a NaN action", RejectReason::kNonFinite,
       [](TransitionBatch& b) { b.actions()[3] = std::numeric_limits<float>::quiet_NaN(); }},
      {"an action of 1.01", RejectReason::kActionRange, [](TransitionBatch& b) { b.actions()[2] = 1.01f; }},
      {"an action of -3", RejectReason::kActionRange, [](TransitionBatch& b) { b.actions()[0] = -3.0f; }},
  };
  std::map<RejectReason, int64_t> expected_counts;
  for (const Case& c : cases) {
    TransitionBatch batch = MakeBatch(kHash, 7, 0, 4, rng);
    c.spoil(batch);
    EXPECT_EQ(validator.Check(batch), c.expected) << c.what;
    ++expected_counts[c.expected];
  }
  for (const auto& [reason, count] : expected_counts) EXPECT_EQ(validator.rejected(reason), count);
  EXPECT_EQ(validator.rejected_total(), int64_t(cases.size()));
  EXPECT_EQ(validator.RejectedByReason().at("shape"), expected_counts[RejectReason::kShape]);
  // Nothing rejected counts as received: the actor is still unknown.
  EXPECT_TRUE(validator.actors().empty());
}

TEST(SampleValidatorTest, RemembersEachOtherRunOnTheSameDomainOnceAndBounded) {
  SampleValidator validator = MakeValidator();
  Rng rng(3);
  for (int i = 0; i < 3; ++i) {
    TransitionBatch batch = MakeBatch(kHash, 0, uint64_t(i), 5, rng);
    batch.run_id("other-run");
    EXPECT_EQ(validator.Check(batch), RejectReason::kForeignRun);
  }
  EXPECT_EQ(validator.ForeignRuns(), std::vector<std::string>{"other-run"});  // warned of once
  EXPECT_EQ(validator.rejected(RejectReason::kForeignRun), 3);
  for (int r = 0; r < 40; ++r) {
    TransitionBatch batch = MakeBatch(kHash, 1, 0, 5, rng);
    batch.run_id("run-" + std::to_string(r));
    validator.Check(batch);
  }
  EXPECT_EQ(validator.ForeignRuns().size(), 16u);
  EXPECT_EQ(validator.rejected(RejectReason::kForeignRun), 43);  // every one still counted
}

TEST(SampleValidatorTest, AcceptsAnActionJustAboveOneWithinTheTolerance) {
  SampleValidator validator = MakeValidator();
  Rng rng(3);
  TransitionBatch batch = MakeBatch(kHash, 0, 0, 2, rng);
  batch.actions()[0] = 1.0f + 1e-6f;
  batch.actions()[1] = -1.0f;
  EXPECT_EQ(validator.Check(batch), std::nullopt);
}

TEST(SampleValidatorTest, RejectsDuplicateAndOutOfOrderSequenceNumbers) {
  SampleValidator validator = MakeValidator();
  Rng rng(4);
  EXPECT_EQ(validator.Check(MakeBatch(kHash, 1, 0, 2, rng)), std::nullopt);
  EXPECT_EQ(validator.Check(MakeBatch(kHash, 1, 1, 2, rng)), std::nullopt);
  EXPECT_EQ(validator.Check(MakeBatch(kHash, 1, 2, 2, rng)), std::nullopt);
  EXPECT_EQ(validator.Check(MakeBatch(kHash, 1, 2, 2, rng)), RejectReason::kDuplicateSequence);
  EXPECT_EQ(validator.Check(MakeBatch(kHash, 1, 1, 2, rng)), RejectReason::kDuplicateSequence);
  EXPECT_EQ(validator.rejected(RejectReason::kDuplicateSequence), 2);
  // Another actor has its own sequence.
  EXPECT_EQ(validator.Check(MakeBatch(kHash, 2, 1, 2, rng)), std::nullopt);
  EXPECT_EQ(validator.actors().at(1).env_steps_received, 6);
}

TEST(SampleValidatorTest, CountsLostBatchesButAcceptsTheNextOne) {
  SampleValidator validator = MakeValidator();
  Rng rng(5);
  EXPECT_EQ(validator.Check(MakeBatch(kHash, 1, 0, 2, rng)), std::nullopt);
  EXPECT_EQ(validator.Check(MakeBatch(kHash, 1, 4, 2, rng)), std::nullopt);
  EXPECT_EQ(validator.actors().at(1).batches_lost, 3);
  EXPECT_EQ(validator.actors().at(1).next_sequence, 5u);
}

TEST(SampleValidatorTest, AFirstBatchAfterSequenceZeroCountsTheEarlierBatchesOfThatActorAsLost) {
  SampleValidator validator = MakeValidator();
  Rng rng(7);
  TransitionBatch batch = MakeBatch(kHash, 3, 4, 2, rng);
  batch.env_steps_before(8);  // batches 0..3 of 2 env steps each were sent before this learner heard the actor
  EXPECT_EQ(validator.Check(batch), std::nullopt);
  const ActorLedger ledger = validator.actors().at(3);  // actors() returns a copy
  EXPECT_EQ(ledger.batches_lost, 4);
  EXPECT_EQ(ledger.env_steps_lost, 8);
  EXPECT_EQ(ledger.env_steps_received, 2);
}

TEST(SampleValidatorTest, TreatsSequenceZeroFromAKnownActorAsARestart) {
  SampleValidator validator = MakeValidator();
  Rng rng(6);
  EXPECT_EQ(validator.Check(MakeBatch(kHash, 1, 0, 3, rng)), std::nullopt);
  EXPECT_EQ(validator.Check(MakeBatch(kHash, 1, 1, 3, rng)), std::nullopt);
  EXPECT_EQ(validator.Check(MakeBatch(kHash, 1, 0, 2, rng)), std::nullopt);
  const ActorLedger ledger = validator.actors().at(1);
  EXPECT_EQ(ledger.restarts, 1);
  EXPECT_EQ(ledger.env_steps_received, 2);  // counted afresh for the new actor process
}

TEST(SampleValidatorTest, ARejectedBatchDoesNotAdvanceTheSequence) {
  SampleValidator validator = MakeValidator();
  Rng rng(7);
  EXPECT_EQ(validator.Check(MakeBatch(kHash, 1, 0, 2, rng)), std::nullopt);
  TransitionBatch bad = MakeBatch(kHash, 1, 1, 2, rng);
  bad.obs()[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(validator.Check(bad), RejectReason::kNonFinite);
  EXPECT_EQ(validator.actors().at(1).next_sequence, 1u);
}

TEST(SampleValidatorTest, ChecksEpisodeReports) {
  EXPECT_EQ(CheckEpisodeReport(testing::MakeTrainReport(0, 5.0f), kRunId), "");
  EXPECT_EQ(CheckEpisodeReport(testing::MakeTrainReport(0, 5.0f, "elsewhere"), kRunId), "foreign_run");
  EpisodeReport report = testing::MakeTrainReport(0, 5.0f);
  report.role(9);
  EXPECT_EQ(CheckEpisodeReport(report, kRunId), "role");
  report = testing::MakeTrainReport(0, std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(CheckEpisodeReport(report, kRunId), "non_finite");
  report = testing::MakeEvalReport(1, 1, 2.0f, false, /*trajectory_steps=*/10);
  EXPECT_EQ(CheckEpisodeReport(report, kRunId), "");
  report.trajectory_xy().pop_back();
  EXPECT_EQ(CheckEpisodeReport(report, kRunId), "trajectory_shape");
}

TEST(LogThrottleTest, WritesOneLinePerKeyPerIntervalAndCountsTheRest) {
  LogThrottle throttle(std::chrono::seconds(1));
  const auto t0 = LogThrottle::Clock::time_point{} + std::chrono::hours(1);
  int64_t suppressed = -1;
  EXPECT_TRUE(throttle.ShouldLog("a", t0, &suppressed));
  EXPECT_EQ(suppressed, 0);
  for (int i = 0; i < 5; ++i)
    EXPECT_FALSE(throttle.ShouldLog("a", t0 + std::chrono::milliseconds(100 * i), nullptr));
  EXPECT_TRUE(throttle.ShouldLog("b", t0, nullptr));  // keys are independent
  EXPECT_TRUE(throttle.ShouldLog("a", t0 + std::chrono::milliseconds(1001), &suppressed));
  EXPECT_EQ(suppressed, 5);
}

}  // namespace
}  // namespace rqf
