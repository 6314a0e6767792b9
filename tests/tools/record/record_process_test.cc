// rqf-record as a real process over real DDS (shared memory + loopback): this test publishes a run's
// control state, transition batches and episode reports from its own participant and checks that the
// recording holds every sample exactly, in order, and ends as documented (stop, SIGINT, SIGKILL). Each test
// has its own topic prefix; the domain id comes from this process's id.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/config/config_hash.h"
#include "common/config/config_loader.h"
#include "common/transport/participant.h"
#include "common/transport/writer.h"
#include "tests/integration/child_process.h"
#include "tests/integration/json_fields.h"
#include "tests/tools/record/recording_samples.h"
#include "tests/tools/record/recording_test_files.h"
#include "tools/record/recording_convert.h"
#include "tools/record/recording_reader.h"

#ifndef RQF_RECORD_BINARY
#error "RQF_RECORD_BINARY must name the rqf-record executable"
#endif
#ifndef RQF_SOURCE_DIR
#error "RQF_SOURCE_DIR must name the source tree"
#endif

namespace rqf {
namespace {

using json_fields::JsonInt;

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;
using std::chrono::seconds;
using transport::testing::ChildProcess;

std::string SmokeConfigPath() { return std::string(RQF_SOURCE_DIR) + "/configs/smoke.textproto"; }

bool WaitForFile(const std::filesystem::path& path, Clock::duration timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    if (std::filesystem::exists(path)) return true;
    std::this_thread::sleep_for(milliseconds(5));
  }
  return false;
}

// What a recording holds, each record converted back to its wire sample.
struct Recorded {
  recording::RecordingHeader header;
  std::vector<TransitionBatch> batches;
  std::vector<EpisodeReport> episodes;
  std::vector<Control> controls;
  bool times_ordered = true;
  bool closed_cleanly = false;
  Status status;
};

Recorded ReadRecording(const std::filesystem::path& path) {
  Recorded out;
  auto reader = RecordingReader::Open(path);
  if (!reader.ok()) {
    out.status = reader.status();
    return out;
  }
  out.header = (*reader)->header();
  recording::Record record;
  int64_t last_time = -1;
  for (int guard = 0; guard < 100000; ++guard) {
    const StatusOr<bool> next = (*reader)->Next(&record);
    if (!next.ok()) {
      out.status = next.status();
      return out;
    }
    if (!*next) break;
    if (record.receive_time_ns() < last_time) out.times_ordered = false;
    last_time = record.receive_time_ns();
    if (record.has_transitions()) out.batches.push_back(*FromRecording(record.transitions()));
    if (record.has_episode()) out.episodes.push_back(*FromRecording(record.episode()));
    if (record.has_control()) out.controls.push_back(*FromRecording(record.control()));
  }
  out.closed_cleanly = (*reader)->closed_cleanly();
  return out;
}

class RecordProcessTest : public testing::RecordingFilesTest {
 protected:
  void SetUp() override {
    RecordingFilesTest::SetUp();
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    options_.domain_id = 10 + int(getpid() % 200);
    options_.topic_prefix = "rqfrecordtest_" + std::to_string(getpid()) + "_" + name + "/";
    options_.name = "rqf-record-test-run";
    options_.profile = "local";
    ASSERT_TRUE(transport::Participant::Create(options_, &participant_).ok());
    ASSERT_TRUE(transport::Writer<TransitionBatch>::Create(*participant_, &transitions_).ok());
    ASSERT_TRUE(transport::Writer<EpisodeReport>::Create(*participant_, &episodes_).ok());
    ASSERT_TRUE(transport::Writer<Control>::Create(*participant_, &control_).ok());
    auto config = LoadRunConfig(SmokeConfigPath());
    ASSERT_TRUE(config.ok()) << config.status().ToString();
    config_hash_ = ConfigHash(*config);
    out_ = dir_ / "run.rqfrec";
  }

  std::vector<std::string> RecordArgs(const std::vector<std::string>& extra) const {
    std::vector<std::string> args = {RQF_RECORD_BINARY,
                                     "--config",
                                     SmokeConfigPath(),
                                     "--dds-domain",
                                     std::to_string(options_.domain_id),
                                     "--dds-prefix",
                                     options_.topic_prefix,
                                     "--dds-profile",
                                     "local",
                                     "--out",
                                     out_.string(),
                                     "--report-period-ms",
                                     "500"};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }

  Control RunControl(const std::string& run_id, bool stop) const {
    Control control = testing::MakeControl(1);
    control.run_id(run_id);
    control.config_hash(config_hash_);
    control.stop(stop);
    return control;
  }

  // Publishes `batches` transition batches (every third of another run) and an episode report after every
  // fifth; returns what was sent.
  void Publish(int batches, std::vector<TransitionBatch>* sent_batches,
               std::vector<EpisodeReport>* sent_episodes) {
    ASSERT_TRUE(transitions_->WaitForMatchedReaders(1, seconds(30)).ok());
    ASSERT_TRUE(episodes_->WaitForMatchedReaders(1, seconds(30)).ok());
    for (int i = 0; i < batches; ++i) {
      sent_batches->push_back(testing::MakeBatch(uint32_t(i), 10));
      ASSERT_TRUE(transitions_->Write(sent_batches->back(), seconds(10)).ok()) << "batch " << i;
      if (i % 5 == 4) {
        sent_episodes->push_back(testing::MakeEpisode(uint32_t(i)));
        ASSERT_TRUE(episodes_->Write(sent_episodes->back(), seconds(10)).ok()) << "episode after batch " << i;
      }
    }
    ASSERT_TRUE(transitions_->WaitForAcknowledgments(seconds(30)).ok());
    ASSERT_TRUE(episodes_->WaitForAcknowledgments(seconds(30)).ok());
  }

  static void ExpectSameSamples(const Recorded& recorded, const std::vector<TransitionBatch>& batches,
                                const std::vector<EpisodeReport>& episodes) {
    ASSERT_EQ(recorded.batches.size(), batches.size());
    for (size_t i = 0; i < batches.size(); ++i)
      EXPECT_TRUE(testing::SameBits(recorded.batches[i], batches[i])) << "batch " << i;
    ASSERT_EQ(recorded.episodes.size(), episodes.size());
    for (size_t i = 0; i < episodes.size(); ++i)
      EXPECT_TRUE(testing::SameBits(recorded.episodes[i], episodes[i])) << "episode " << i;
    EXPECT_TRUE(recorded.times_ordered);
  }

  transport::ParticipantOptions options_;
  std::unique_ptr<transport::Participant> participant_;
  std::unique_ptr<transport::Writer<TransitionBatch>> transitions_;
  std::unique_ptr<transport::Writer<EpisodeReport>> episodes_;
  std::unique_ptr<transport::Writer<Control>> control_;
  uint64_t config_hash_ = 0;
  std::filesystem::path out_;
};

TEST_F(RecordProcessTest, RecordsEverySampleOfTheRunExactlyAndExitsWhenTheControlSaysStop) {
  ChildProcess recorder(RecordArgs({"--exit-on-stop", "--quiet-ms", "300"}));
  ASSERT_TRUE(recorder.running());
  ASSERT_FALSE(recorder.WaitForLine("{\"event\":\"ready\"", seconds(30)).empty()) << recorder.output();

  const std::string run_id = "record-test-run";
  const Control first = RunControl(run_id, /*stop=*/false);
  ASSERT_TRUE(control_->Write(first, seconds(5)).ok());
  // The recording starts once the control state named the run.
  ASSERT_TRUE(WaitForFile(out_.string() + ".partial", seconds(30)));
  std::vector<TransitionBatch> batches;
  std::vector<EpisodeReport> episodes;
  const auto publish_start = Clock::now();
  Publish(60, &batches, &episodes);
  const double publish_seconds = std::chrono::duration<double>(Clock::now() - publish_start).count();
  const Control stop = RunControl(run_id, /*stop=*/true);
  ASSERT_TRUE(control_->Write(stop, seconds(5)).ok());

  const std::string final_line = recorder.WaitForLine("{\"event\":\"final\"", seconds(30));
  ASSERT_FALSE(final_line.empty()) << recorder.output();
  EXPECT_EQ(recorder.Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] %zu batches of 10 steps + %zu episodes published in %.3f s; final line: %s\n",
              batches.size(), episodes.size(), publish_seconds, final_line.c_str());
  EXPECT_EQ(JsonInt(final_line, "transition_batches").value_or(-1), (long long)batches.size());
  EXPECT_EQ(JsonInt(final_line, "bytes").value_or(-1), (long long)std::filesystem::file_size(out_));
  EXPECT_FALSE(std::filesystem::exists(out_.string() + ".partial"));

  const Recorded recorded = ReadRecording(out_);
  ASSERT_TRUE(recorded.status.ok()) << recorded.status.ToString();
  EXPECT_TRUE(recorded.closed_cleanly);
  EXPECT_EQ(recorded.header.run_id(), run_id);
  EXPECT_EQ(recorded.header.config_hash(), config_hash_);
  EXPECT_EQ(ConfigHash(recorded.header.config()), config_hash_);
  ASSERT_EQ(recorded.header.topics_size(), 4);  // transitions, episodes, control, command
  EXPECT_EQ(recorded.header.topics(0).topic_name(), options_.topic_prefix + "transitions");
  EXPECT_EQ(recorded.header.topics(0).type_name(), "rqf::TransitionBatch");
  ExpectSameSamples(recorded, batches, episodes);
  ASSERT_EQ(recorded.controls.size(), 2u);
  EXPECT_TRUE(testing::SameBits(recorded.controls[0], first));
  EXPECT_TRUE(testing::SameBits(recorded.controls[1], stop));
}

TEST_F(RecordProcessTest, SigintClosesTheRecordingWithEverythingAlreadyReceived) {
  ChildProcess recorder(RecordArgs({"--run-id", "given-run"}));
  ASSERT_TRUE(recorder.running());
  ASSERT_FALSE(recorder.WaitForLine("{\"event\":\"ready\"", seconds(30)).empty()) << recorder.output();
  std::vector<TransitionBatch> batches;
  std::vector<EpisodeReport> episodes;
  Publish(25, &batches, &episodes);
  ASSERT_EQ(kill(recorder.pid(), SIGINT), 0);
  ASSERT_FALSE(recorder.WaitForLine("{\"event\":\"final\"", seconds(30)).empty()) << recorder.output();
  EXPECT_EQ(recorder.Wait(seconds(30)), 0);

  const Recorded recorded = ReadRecording(out_);
  ASSERT_TRUE(recorded.status.ok()) << recorded.status.ToString();
  EXPECT_TRUE(recorded.closed_cleanly);
  EXPECT_EQ(recorded.header.run_id(), "given-run");
  ExpectSameSamples(recorded, batches, episodes);
  EXPECT_TRUE(recorded.controls.empty());
}

TEST_F(RecordProcessTest, KilledRecorderLeavesAPartialFileReadableUpToItsLastFlush) {
  ChildProcess recorder(RecordArgs({"--run-id", "killed-run", "--flush-interval-ms", "20"}));
  ASSERT_TRUE(recorder.running());
  ASSERT_FALSE(recorder.WaitForLine("{\"event\":\"ready\"", seconds(30)).empty()) << recorder.output();
  std::vector<TransitionBatch> batches;
  std::vector<EpisodeReport> episodes;
  Publish(25, &batches, &episodes);
  // Acknowledged = in the recorder's reader; give it time to take, append and write out (20 ms interval).
  std::this_thread::sleep_for(milliseconds(500));
  ASSERT_EQ(kill(recorder.pid(), SIGKILL), 0);
  EXPECT_EQ(recorder.Wait(seconds(30)), -1);  // died from the signal
  EXPECT_FALSE(std::filesystem::exists(out_));

  const Recorded recorded = ReadRecording(out_.string() + ".partial");
  ASSERT_TRUE(recorded.status.ok()) << recorded.status.ToString();
  EXPECT_FALSE(recorded.closed_cleanly);
  EXPECT_EQ(recorded.header.run_id(), "killed-run");
  ExpectSameSamples(recorded, batches, episodes);
}

TEST_F(RecordProcessTest, ControlOfTheRunWithAnotherConfigHashIsAConfigErrorExitTwo) {
  ChildProcess recorder(RecordArgs({}));
  ASSERT_TRUE(recorder.running());
  ASSERT_FALSE(recorder.WaitForLine("{\"event\":\"ready\"", seconds(30)).empty()) << recorder.output();
  Control control = RunControl("other-config-run", false);
  control.config_hash(config_hash_ ^ 1);
  ASSERT_TRUE(control_->Write(control, seconds(5)).ok());
  EXPECT_EQ(recorder.Wait(seconds(30)), 2);
  EXPECT_FALSE(std::filesystem::exists(out_));
  EXPECT_FALSE(std::filesystem::exists(out_.string() + ".partial"));
}

TEST(RecordCommandLineTest, HelpExitsZeroAndAMissingOutputIsAUsageError) {
  {
    ChildProcess help({RQF_RECORD_BINARY, "--help"});
    help.WaitForLine("Options:", seconds(10));
    EXPECT_EQ(help.Wait(seconds(10)), 0);
    EXPECT_NE(help.output().find("--out"), std::string::npos) << help.output();
  }
  {
    ChildProcess missing({RQF_RECORD_BINARY, "--config", SmokeConfigPath()});
    EXPECT_EQ(missing.Wait(seconds(10)), 2);
  }
  {
    ChildProcess neither({RQF_RECORD_BINARY, "--out", "/tmp/rqf_record_never.rqfrec"});
    EXPECT_EQ(neither.Wait(seconds(10)), 2);
  }
}

}  // namespace
}  // namespace rqf
