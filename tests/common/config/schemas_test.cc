// The on-disk schemas: a checkpoint and a recording survive serialization, embed the resolved config
// unchanged (same hash), and a length-delimited record stream cut short is readable up to its last
// complete record.
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/delimited_message_util.h>
#include <gtest/gtest.h>

#include "common/config/config_defaults.h"
#include "common/config/config_hash.h"
#include "idl/checkpoint.pb.h"
#include "idl/recording.pb.h"

namespace rqf {
namespace {

config::RunConfig ResolvedDefaultConfig() {
  config::RunConfig config;
  ResolveDefaults(&config);
  return config;
}

TEST(SchemasTest, CheckpointRoundTripsWithItsConfigAndHash) {
  checkpoint::Checkpoint saved;
  saved.set_format_version(1);
  saved.set_run_id("run-1");
  *saved.mutable_config() = ResolvedDefaultConfig();
  saved.set_config_hash(ConfigHash(saved.config()));
  saved.set_weights_version(17);
  saved.mutable_counters()->set_updates(1000);
  (*saved.mutable_counters()->mutable_rejected_by_reason())["non_finite"] = 3;
  checkpoint::AgentState& agent = *saved.add_agents();
  agent.set_agent(0);
  for (int width : {42, 256, 6}) agent.add_layer_sizes(width);
  for (int i = 0; i < 1000; ++i) {
    agent.add_prediction(0.001f * i);
    agent.add_target(-0.001f * i);
    agent.mutable_adam()->add_m(1e-6f * i);
    agent.mutable_adam()->add_v(1e-9f * i);
  }
  agent.mutable_adam()->set_step(1000);
  saved.add_rng()->set_state(std::string(32, '\x7f'));
  saved.mutable_graph()->set_num_agents(4);
  for (int i = 0; i < 16; ++i) saved.mutable_graph()->add_w(i % 5 == 0 ? 1.0 : 0.1);
  saved.mutable_schedule()->set_next_event(1);

  const std::string bytes = saved.SerializeAsString();
  // Packed floats: 4 bytes each plus a few bytes of framing per field.
  EXPECT_LT(bytes.size(), 4 * 4000 + 2000);
  checkpoint::Checkpoint loaded;
  ASSERT_TRUE(loaded.ParseFromString(bytes));
  EXPECT_EQ(loaded.SerializeAsString(), bytes);
  EXPECT_EQ(ConfigHash(loaded.config()), loaded.config_hash());
  EXPECT_EQ(loaded.agents(0).prediction(999), 0.001f * 999);  // floats are stored bit-exact
  EXPECT_EQ(loaded.counters().rejected_by_reason().at("non_finite"), 3);
}

TEST(SchemasTest, TruncatedRecordingIsReadableUpToItsLastCompleteRecord) {
  std::string file;
  {
    google::protobuf::io::StringOutputStream output(&file);
    recording::RecordingHeader header;
    header.set_format_version(1);
    header.set_run_id("run-1");
    *header.mutable_config() = ResolvedDefaultConfig();
    ASSERT_TRUE(google::protobuf::util::SerializeDelimitedToZeroCopyStream(header, &output));
    for (int i = 0; i < 10; ++i) {
      recording::Record record;
      record.set_receive_time_ns(1000 * i);
      recording::TransitionBatch& batch = *record.mutable_transitions();
      batch.set_sequence_number(i);
      batch.set_num_steps(2);
      for (int k = 0; k < 2 * 4 * 42; ++k) batch.add_obs(0.5f);
      ASSERT_TRUE(google::protobuf::util::SerializeDelimitedToZeroCopyStream(record, &output));
    }
  }
  const std::string truncated = file.substr(0, file.size() - 100);  // a crash in the middle of record 9
  google::protobuf::io::ArrayInputStream input(truncated.data(), static_cast<int>(truncated.size()));
  recording::RecordingHeader header;
  bool clean_eof = false;
  ASSERT_TRUE(google::protobuf::util::ParseDelimitedFromZeroCopyStream(&header, &input, &clean_eof));
  EXPECT_EQ(header.run_id(), "run-1");
  int complete = 0;
  recording::Record record;
  for (int guard = 0; guard < 100; ++guard) {
    record.Clear();
    if (!google::protobuf::util::ParseDelimitedFromZeroCopyStream(&record, &input, &clean_eof)) break;
    EXPECT_EQ(record.transitions().sequence_number(), static_cast<uint64_t>(complete));
    ++complete;
  }
  EXPECT_EQ(complete, 9);
  EXPECT_FALSE(clean_eof);  // the cut is detected, not taken for the end of the file
}

}  // namespace
}  // namespace rqf
