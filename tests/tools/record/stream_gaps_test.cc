// The recorder's account of what it did not receive (tools/record/stream_gaps.h), from the batches' sequence
// numbers and env step counts alone.
#include "tools/record/stream_gaps.h"

#include <gtest/gtest.h>

namespace rqf {
namespace {

TEST(StreamGapsTest, AWholeStreamMissesNothing) {
  StreamGaps gaps;
  for (uint64_t s = 0; s < 5; ++s) gaps.Observe(0, s, s * 20, 20);
  EXPECT_EQ(gaps.missed_batches(), 0);
  EXPECT_EQ(gaps.Describe(), "");
}

TEST(StreamGapsTest, ARecordingThatStartsLateCountsTheActorsFirstBatchesAndTheirEnvSteps) {
  // Actor 0's first recorded batch is its 58th: 57 batches and the 1,173 env steps before it never arrived.
  StreamGaps gaps;
  gaps.Observe(1, 0, 0, 20);
  gaps.Observe(0, 57, 1173, 20);
  gaps.Observe(0, 58, 1193, 20);
  EXPECT_EQ(gaps.missed_batches(), 57);
  EXPECT_EQ(gaps.missed_env_steps(), 1173);
  EXPECT_EQ(gaps.actors().at(0).missed_at_start, 57);
  EXPECT_EQ(gaps.Describe(), "actor 0: 57 batches missed before its first recorded one (1173 env steps)");
}

TEST(StreamGapsTest, AJumpInsideTheStreamIsAGapAndARepeatIsNot) {
  StreamGaps gaps;
  gaps.Observe(2, 0, 0, 10);
  gaps.Observe(2, 1, 10, 10);
  gaps.Observe(2, 4, 40, 10);  // 2 and 3 lost
  gaps.Observe(2, 4, 40, 10);  // seen again
  EXPECT_EQ(gaps.actors().at(2).missed_inside, 2);
  EXPECT_EQ(gaps.actors().at(2).missed_env_steps, 20);
  EXPECT_EQ(gaps.actors().at(2).repeated, 1);
  EXPECT_EQ(gaps.missed_batches(), 2);
}

TEST(StreamGapsTest, AnActorThatStartsAgainFromZeroIsARestartNotAGap) {
  StreamGaps gaps;
  for (uint64_t s = 0; s < 3; ++s) gaps.Observe(0, s, s * 10, 10);
  gaps.Observe(0, 0, 30, 10);  // a new process, its credit count rebased
  gaps.Observe(0, 1, 40, 10);
  EXPECT_EQ(gaps.actors().at(0).restarts, 1);
  EXPECT_EQ(gaps.missed_batches(), 0);
}

TEST(StreamGapsTest, UnknownEnvStepCountsLeaveTheEnvStepsUncountedButTheBatchesCounted) {
  StreamGaps gaps;
  gaps.Observe(0, 3, 0, 10);  // env_steps_before 0: not known
  EXPECT_EQ(gaps.missed_batches(), 3);
  EXPECT_EQ(gaps.missed_env_steps(), 0);
}

}  // namespace
}  // namespace rqf
