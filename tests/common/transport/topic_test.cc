#include "common/transport/topic.h"

#include <memory>

#include <gtest/gtest.h>

#include "common/transport/dds_type_support.h"
#include "common/transport/participant.h"
#include "common/transport/writer.h"
#include "tests/common/transport/transport_test_support.h"

namespace rqf::transport {
namespace {

TEST(TopicTest, EachWireTypeHasItsOwnTopic) {
  EXPECT_EQ(TopicSuffix(TopicOf<TransitionBatch>::kTopic), "transitions");
  EXPECT_EQ(TopicSuffix(TopicOf<EpisodeReport>::kTopic), "episodes");
  EXPECT_EQ(TopicSuffix(TopicOf<Params>::kTopic), "params");
  EXPECT_EQ(TopicSuffix(TopicOf<Control>::kTopic), "control");
  EXPECT_EQ(TopicSuffix(TopicOf<ProcessHeartbeat>::kTopic), "status");
  EXPECT_EQ(TopicSuffix(TopicOf<OperatorCommand>::kTopic), "command");
  EXPECT_EQ(TopicOf<CommandReply>::kSuffix, "command_reply");
}

// The wire table's DDS type names are the ones the generated type support registers: what a recording's
// header and another DDS implementation see.
TEST(TopicTest, TheWireTablesDdsTypeNamesAreTheTypeSupportsNames) {
  int rows = 0;
#define RQF_EXPECT_DDS_TYPE_NAME(type, topic, suffix, dds_name)          \
  EXPECT_EQ(MakeTypeSupport<type>().get_type_name(), dds_name) << #type; \
  ++rows;
  RQF_WIRE_TYPES(RQF_EXPECT_DDS_TYPE_NAME)
#undef RQF_EXPECT_DDS_TYPE_NAME
  EXPECT_EQ(rows, 7);
}

TEST(TopicTest, DefaultQosIsTheDesignedContract) {
  const TopicQos transitions = DefaultQos<TransitionBatch>();
  EXPECT_EQ(transitions.reliability, Reliability::kReliable);
  EXPECT_EQ(transitions.history, History::kKeepAll);
  EXPECT_EQ(transitions.durability, Durability::kVolatile);
  EXPECT_GT(transitions.writer_max_samples, 0);

  const TopicQos params = DefaultQos<Params>();
  EXPECT_EQ(params.reliability, Reliability::kReliable);
  EXPECT_EQ(params.durability, Durability::kTransientLocal);
  EXPECT_EQ(params.history, History::kKeepLast);
  EXPECT_EQ(params.depth, 1);

  const TopicQos control = DefaultQos<Control>();
  EXPECT_EQ(control.durability, Durability::kTransientLocal);
  EXPECT_EQ(control.depth, 1);

  EXPECT_EQ(DefaultQos<EpisodeReport>().history, History::kKeepAll);
  EXPECT_EQ(DefaultQos<ProcessHeartbeat>().reliability, Reliability::kBestEffort);
  // A learner that starts after an operator's command was sent must not act on it.
  EXPECT_EQ(DefaultQos<OperatorCommand>().durability, Durability::kVolatile);
  EXPECT_EQ(DefaultQos<OperatorCommand>().reliability, Reliability::kReliable);
  EXPECT_EQ(DefaultQos<CommandReply>().durability, Durability::kVolatile);
  for (Topic topic : {Topic::kTransitions, Topic::kEpisodes, Topic::kParams, Topic::kControl, Topic::kStatus,
                      Topic::kCommand, Topic::kCommandReply}) {
    EXPECT_TRUE(DefaultQos(topic).Validate().ok()) << TopicSuffix(topic);
  }
}

TEST(TopicTest, KeepAllWithoutReliabilityIsRejected) {
  TopicQos qos = DefaultQos<TransitionBatch>();
  qos.reliability = Reliability::kBestEffort;
  EXPECT_EQ(qos.Validate().code(), TransportCode::kInvalidArgument);
}

TEST(TopicTest, ZeroDepthAndZeroLimitsAreRejected) {
  TopicQos keep_last = DefaultQos<Params>();
  keep_last.depth = 0;
  EXPECT_EQ(keep_last.Validate().code(), TransportCode::kInvalidArgument);
  TopicQos keep_all = DefaultQos<TransitionBatch>();
  keep_all.reader_max_samples = 0;
  EXPECT_EQ(keep_all.Validate().code(), TransportCode::kInvalidArgument);
}

TEST(TopicTest, WriterWithInvalidQosIsNotCreated) {
  std::unique_ptr<Participant> participant;
  ASSERT_TRUE(Participant::Create(testing::TestParticipantOptions("qos"), &participant).ok());
  TopicQos qos = DefaultQos<TransitionBatch>();
  qos.writer_max_samples = -1;
  std::unique_ptr<Writer<TransitionBatch>> writer;
  TransportStatus status = Writer<TransitionBatch>::Create(*participant, qos, &writer);
  EXPECT_EQ(status.code(), TransportCode::kInvalidArgument);
  EXPECT_NE(status.message().find("transitions"), std::string::npos) << status.ToString();
  EXPECT_EQ(writer, nullptr);
}

}  // namespace
}  // namespace rqf::transport
