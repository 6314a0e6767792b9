// The conversions between the DDS wire types and the recording messages are exact both ways, also through
// the messages' binary serialisation (what the file holds), and keep values the learner would reject.
#include "tools/record/recording_convert.h"

#include <cmath>
#include <set>
#include <string>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <gtest/gtest.h>

#include "tests/tools/record/recording_samples.h"

namespace rqf {
namespace {

// Every field path of a message type, e.g. "reward_terms.stable".
void AllFieldPaths(const google::protobuf::Descriptor* type, const std::string& prefix,
                   std::set<std::string>* out) {
  for (int f = 0; f < type->field_count(); ++f) {
    const google::protobuf::FieldDescriptor* field = type->field(f);
    out->insert(prefix + field->name());
    if (field->message_type() != nullptr)
      AllFieldPaths(field->message_type(), prefix + field->name() + ".", out);
  }
}

// The field paths set in `message` (a repeated message's subfield counts if set in any element).
void SetFieldPaths(const google::protobuf::Message& message, const std::string& prefix,
                   std::set<std::string>* out) {
  const google::protobuf::Reflection* reflection = message.GetReflection();
  const google::protobuf::Descriptor* type = message.GetDescriptor();
  for (int f = 0; f < type->field_count(); ++f) {
    const google::protobuf::FieldDescriptor* field = type->field(f);
    const std::string path = prefix + field->name();
    if (field->is_repeated()) {
      const int size = reflection->FieldSize(message, field);
      if (size > 0) out->insert(path);
      if (field->message_type() != nullptr) {
        for (int i = 0; i < size; ++i)
          SetFieldPaths(reflection->GetRepeatedMessage(message, field, i), path + ".", out);
      }
    } else if (reflection->HasField(message, field)) {
      out->insert(path);
      if (field->message_type() != nullptr)
        SetFieldPaths(reflection->GetMessage(message, field), path + ".", out);
    }
  }
}

// The fields of `message`'s type that `message` leaves at their default, joined by spaces.
std::string UnsetFields(const google::protobuf::Message& message) {
  std::set<std::string> all, set;
  AllFieldPaths(message.GetDescriptor(), "", &all);
  SetFieldPaths(message, "", &set);
  std::string missing;
  for (const std::string& path : all) {
    if (set.count(path) == 0) missing += path + " ";
  }
  return missing;
}

template <typename Message>
Message ThroughBytes(const Message& message) {
  Message parsed;
  EXPECT_TRUE(parsed.ParseFromString(message.SerializeAsString()));
  return parsed;
}

TEST(RecordingConvertTest, TransitionBatchSurvivesRecordingBitForBit) {
  for (uint32_t seed = 0; seed < 20; ++seed) {
    const TransitionBatch batch = testing::MakeBatch(seed, 1 + seed % 10);
    const StatusOr<TransitionBatch> back = FromRecording(ThroughBytes(ToRecording(batch)));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_TRUE(testing::SameBits(batch, *back)) << "seed " << seed;
  }
}

TEST(RecordingConvertTest, SamplesHoldNanPayloadsAndSignedZerosThatSurvive) {
  // The sample maker mixes special values in; check that this batch really holds them.
  const TransitionBatch batch = testing::MakeBatch(7, 10);
  int nans = 0, negative_zeros = 0;
  for (float v : batch.obs()) {
    nans += std::isnan(v);
    negative_zeros += (v == 0.0f && std::signbit(v));
  }
  EXPECT_GT(nans, 0);
  EXPECT_GT(negative_zeros, 0);
  EXPECT_TRUE(testing::SameBits(batch, *FromRecording(ToRecording(batch))));
}

TEST(RecordingConvertTest, EmptyBatchStaysEmpty) {
  const TransitionBatch empty;
  const StatusOr<TransitionBatch> back = FromRecording(ToRecording(empty));
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(*back == empty);
}

TEST(RecordingConvertTest, EpisodeReportSurvivesRecordingWithUnknownRoles) {
  for (uint32_t seed = 0; seed < 12; ++seed) {
    const EpisodeReport report = testing::MakeEpisode(seed);
    const StatusOr<EpisodeReport> back = FromRecording(ThroughBytes(ToRecording(report)));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_TRUE(testing::SameBits(report, *back)) << "seed " << seed;
  }
  EpisodeReport odd = testing::MakeEpisode(1);
  odd.role(255);
  EXPECT_EQ(FromRecording(ThroughBytes(ToRecording(odd)))->role(), 255);
}

TEST(RecordingConvertTest, ControlSurvivesRecordingWithEveryListAndUnknownModes) {
  for (uint32_t seed = 0; seed < 12; ++seed) {
    const Control control = testing::MakeControl(seed);
    const StatusOr<Control> back = FromRecording(ThroughBytes(ToRecording(control)));
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_TRUE(testing::SameBits(control, *back)) << "seed " << seed;
  }
}

// An operator's command with every field set to something other than its default.
OperatorCommand FullCommand() {
  OperatorCommand command;
  command.run_id("run-7");
  command.command_id("host-12-ab");
  command.operator_name("me@host");
  command.kind(kCommandGraph);
  command.agent(3);
  command.mode(kMalfunctionActionNoise);
  command.sigma(0.25f);
  command.graph_preset(kGraphPresetPaperAfter);
  CommandEdge edge;
  edge.i(1);
  edge.j(2);
  edge.w(0.5f);
  command.graph_edges().push_back(edge);
  return command;
}

TEST(RecordingConvertTest, OperatorCommandSurvivesRecording) {
  const OperatorCommand command = FullCommand();
  const StatusOr<OperatorCommand> back = FromRecording(ThroughBytes(ToRecording(command)));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(*back == command);
  recording::OperatorCommand odd = ToRecording(command);
  odd.set_kind(300);
  EXPECT_EQ(FromRecording(odd).status().code(), StatusCode::kDataLoss);
}

// A field added to idl/recording.proto but not to the conversion would stay at its default: these
// samples set every field of the wire types to something other than the default.
TEST(RecordingConvertTest, EveryRecordingFieldIsFilledFromAFullySetSample) {
  EXPECT_EQ(UnsetFields(ToRecording(testing::MakeBatch(3, 10))), "");
  EXPECT_EQ(UnsetFields(ToRecording(testing::MakeEpisode(13))), "");
  EXPECT_EQ(UnsetFields(ToRecording(testing::MakeControl(14))), "");
  EXPECT_EQ(UnsetFields(ToRecording(FullCommand())), "");
}

TEST(RecordingConvertTest, EnumerationBeyondAnOctetIsDataLoss) {
  recording::EpisodeReport report = ToRecording(testing::MakeEpisode(0));
  report.set_role(static_cast<recording::ActorRole>(300));
  const StatusOr<EpisodeReport> episode = FromRecording(report);
  ASSERT_FALSE(episode.ok());
  EXPECT_EQ(episode.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(episode.status().message().find("300"), std::string::npos);

  recording::ControlState control = ToRecording(testing::MakeControl(2));
  ASSERT_GT(control.malfunctions_size(), 0);
  control.mutable_malfunctions(0)->set_mode(static_cast<recording::MalfunctionMode>(-1));
  EXPECT_EQ(FromRecording(control).status().code(), StatusCode::kDataLoss);
}

}  // namespace
}  // namespace rqf
