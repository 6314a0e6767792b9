// The checked-in recording tests/fixtures/smoke-malfunction.rqfrec (a real run of the smoke config, scaled
// down, with the malfunction of agent 0 at episode 6; regenerate with tests/fixtures/make_replay_fixture.sh):
// a learner fed it offline and through DDS reaches the weights hash recorded beside it, damaged copies give
// the documented errors, and the malfunction's zero actions are in it and reach replay.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/blas_threads.h"
#include "common/config/config_loader.h"
#include "learner/learner_engine.h"
#include "learner/weights_hash.h"
#include "tests/integration/child_process.h"
#include "tests/integration/json_fields.h"
#include "tools/record/recording_reader.h"
#include "tools/replay/offline_replay.h"

#ifndef RQF_SOURCE_DIR
#error "RQF_SOURCE_DIR must name the source tree"
#endif

namespace rqf {
namespace {

using json_fields::JsonString;

using std::chrono::seconds;
using transport::testing::ChildProcess;

const std::filesystem::path kFixture = std::filesystem::path(RQF_SOURCE_DIR) / "tests/fixtures/smoke-malfunction.rqfrec";
const std::filesystem::path kSidecar = std::filesystem::path(RQF_SOURCE_DIR) / "tests/fixtures/smoke-malfunction.json";

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
std::string Hex(uint64_t value) {
  char text[17];
  std::snprintf(text, sizeof(text), "%016llx", (unsigned long long)value);
  return text;
}

// Replays `file` offline into a fresh engine of its recorded config and run id.
StatusOr<OfflineReplayResult> ReplayFile(const std::filesystem::path& file) {
  RQF_ASSIGN_OR_RETURN(std::unique_ptr<RecordingReader> reader, RecordingReader::Open(file));
  LearnerEngineOptions options;
  options.run_id = reader->header().run_id();
  RQF_ASSIGN_OR_RETURN(std::unique_ptr<LearnerEngine> engine, LearnerEngine::Create(reader->header().config(), options));
  return ReplayOffline(reader.get(), engine.get());
}

class FixtureReplayTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = std::filesystem::temp_directory_path() / ("rqf_fixture_replay_" + std::to_string(getpid()) + "_" + name);
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    (void)std::system("fastdds shm clean >/dev/null 2>&1");
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  std::filesystem::path dir_;
};

TEST_F(FixtureReplayTest, OfflineReplayIsDeterministicAndMatchesTheRecordedHashForThisKernel) {
  const auto first = ReplayFile(kFixture);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  const auto second = ReplayFile(kFixture);
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(first->weights_hash, second->weights_hash);
  EXPECT_GT(first->updates, 0);
  EXPECT_EQ(first->batches_rejected, 0);
  EXPECT_TRUE(first->closed_cleanly);

  // Float results are bit-identical for one kernel (its summation order); the sidecar has the hash for the
  // kernels the fixture was made with.
  const std::string sidecar = ReadFile(kSidecar);
  const std::string expected = JsonString(sidecar, BlasKernelName());
  if (expected.empty()) {
    GTEST_SKIP() << "the sidecar has no weights hash for the BLAS kernel '" << BlasKernelName()
                 << "' (it has: " << sidecar << "); regenerate with tests/fixtures/make_replay_fixture.sh";
  }
  EXPECT_EQ(Hex(first->weights_hash), expected) << "kernel " << BlasKernelName();
}

TEST_F(FixtureReplayTest, LearnerFedTheFixtureThroughDdsEndsWithTheOfflineWeights) {
  const auto offline = ReplayFile(kFixture);
  ASSERT_TRUE(offline.ok()) << offline.status().ToString();
  auto reader = RecordingReader::Open(kFixture);
  ASSERT_TRUE(reader.ok());
  // The learner gets the recorded config (lockstep) through a file; a run dir of its own.
  ASSERT_TRUE(WriteResolvedConfig((*reader)->header().config(), dir_ / "config").ok());
  const std::string domain = std::to_string(30 + int(getpid() % 150));
  const std::string prefix = "rqffixturetest_" + std::to_string(getpid()) + "/";
  ChildProcess learner({RQF_LEARNER_BINARY, "--config", (dir_ / "config" / "config.textproto").string(), "--run-dir",
                        (dir_ / "run").string(), "--dds-domain", domain, "--dds-prefix", prefix});
  ASSERT_FALSE(learner.WaitForLine("{\"event\":\"ready\"", seconds(30)).empty()) << learner.output();
  ChildProcess replay({RQF_REPLAY_BINARY, "--in", kFixture.string(), "--mode", "dds", "--pace", "lockstep",
                       "--retarget-run", "--dds-domain", domain, "--dds-prefix", prefix, "--wait-s", "60"});
  ASSERT_FALSE(replay.WaitForLine("{\"event\":\"final\"", seconds(120)).empty()) << replay.output();
  EXPECT_EQ(replay.Wait(seconds(30)), 0);
  // The learner may be done already (the recording holds the whole run); else stop it.
  std::string final_line = learner.WaitForLine("{\"event\":\"final\"", seconds(3));
  if (final_line.empty()) {
    kill(learner.pid(), SIGINT);
    final_line = learner.WaitForLine("{\"event\":\"final\"", seconds(60));
  }
  ASSERT_FALSE(final_line.empty()) << learner.output();
  EXPECT_EQ(learner.Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] offline %lld updates, hash %s; learner: %s\n", (long long)offline->updates,
              Hex(offline->weights_hash).c_str(), final_line.c_str());
  EXPECT_EQ(JsonString(final_line, "weights_hash"), Hex(offline->weights_hash));
}

TEST_F(FixtureReplayTest, TruncatedAndCorruptedCopiesGiveTheDocumentedErrors) {
  const std::string bytes = ReadFile(kFixture);
  ASSERT_GT(bytes.size(), 100000u);
  // Cut in the middle of the file: a clean end after the last complete record, the tail reported.
  const auto cut = dir_ / "cut.rqfrec";
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  const auto truncated = ReplayFile(cut);
  ASSERT_TRUE(truncated.ok()) << truncated.status().ToString();
  EXPECT_TRUE(truncated->truncated_tail);
  EXPECT_FALSE(truncated->closed_cleanly);
  const auto whole = ReplayFile(kFixture);
  ASSERT_TRUE(whole.ok());
  EXPECT_LT(truncated->records, whole->records);
  EXPECT_GT(truncated->records, 0);

  // A flipped byte in a late frame: DataLoss naming the frame's byte offset, and rqf-replay exits 1.
  std::string damaged = bytes;
  damaged[bytes.size() * 3 / 4] = char(damaged[bytes.size() * 3 / 4] ^ 0x5a);
  const auto corrupt = dir_ / "corrupt.rqfrec";
  std::ofstream(corrupt, std::ios::binary) << damaged;
  const auto result = ReplayFile(corrupt);
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(result.status().message().find("at byte"), std::string::npos) << result.status().ToString();
  ChildProcess replay({RQF_REPLAY_BINARY, "--in", corrupt.string(), "--mode", "offline"});
  EXPECT_EQ(replay.Wait(seconds(60)), 1);

  // Not a recording at all: exit 2.
  const auto foreign = dir_ / "foreign.rqfrec";
  std::ofstream(foreign) << "learner { batch_size: 3 }\n";
  ChildProcess foreign_replay({RQF_REPLAY_BINARY, "--in", foreign.string(), "--mode", "offline"});
  EXPECT_EQ(foreign_replay.Wait(seconds(60)), 2);
}

TEST_F(FixtureReplayTest, TheMalfunctionsZeroActionsAreRecordedAndReachReplay) {
  auto reader = RecordingReader::Open(kFixture);
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  const int action_dim = 2, agents = 4;
  bool malfunction_announced = false;
  int zero_batches_after = 0, batches_before = 0, zero_batches_before = 0;
  recording::Record record;
  for (int guard = 0; guard < 100000; ++guard) {
    const auto more = (*reader)->Next(&record);
    ASSERT_TRUE(more.ok()) << more.status().ToString();
    if (!*more) break;
    if (record.has_control()) {
      for (const auto& m : record.control().malfunctions()) {
        if (m.agent() == 0 && m.mode() == recording::MALFUNCTION_ZERO_ACTION) malfunction_announced = true;
      }
      continue;
    }
    if (!record.has_transitions()) continue;
    const auto& batch = record.transitions();
    bool agent0_zero = batch.num_steps() > 0;
    for (uint32_t t = 0; t < batch.num_steps(); ++t) {
      for (int k = 0; k < action_dim; ++k) agent0_zero &= batch.actions(int((t * agents + 0) * action_dim + k)) == 0.0f;
    }
    if (!malfunction_announced) {
      ++batches_before;
      zero_batches_before += agent0_zero;
    } else {
      zero_batches_after += agent0_zero;
    }
  }
  ASSERT_TRUE(malfunction_announced) << "the fixture holds no control state with the malfunction";
  EXPECT_GT(batches_before, 0);
  EXPECT_EQ(zero_batches_before, 0) << "before the malfunction agent 0 acts";
  EXPECT_GT(zero_batches_after, 0) << "after it, agent 0's recorded actions are zeros";
  // The learner takes them like any other transition.
  const auto replayed = ReplayFile(kFixture);
  ASSERT_TRUE(replayed.ok());
  EXPECT_EQ(replayed->batches_rejected, 0);
}

}  // namespace
}  // namespace rqf
