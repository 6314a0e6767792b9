// A learner resumed over a damaged newest checkpoint (bytes flipped, cut short, sidecar gone) continues
// from the newest whole one instead of loading corrupt weights or giving up; with none whole it refuses. A
// damaged replay snapshot costs the replay only.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

#include "learner/learner_checkpoint.h"
#include "learner/learner_engine.h"
#include "tests/learner/learner_test_util.h"

namespace rqf {
namespace {

using testing::kRunId;
using testing::MakeBatch;
using testing::SmallConfig;

std::unique_ptr<LearnerEngine> MakeEngine(const std::filesystem::path& run_dir, bool snapshot_replay = false) {
  LearnerEngineOptions options;
  options.run_id = kRunId;
  options.run_dir = run_dir;
  options.snapshot_replay = snapshot_replay;
  auto engine = LearnerEngine::Create(SmallConfig(), options);
  EXPECT_TRUE(engine.ok()) << engine.status().ToString();
  return std::move(engine).value();
}

// A run directory with two checkpoints: after 300 env steps (20 updates) and after 600 (50 updates).
struct TwoCheckpoints {
  std::filesystem::path run_dir, older, newer;
  int64_t older_updates = 0, newer_updates = 0;
};

TwoCheckpoints WriteTwoCheckpoints(const std::string& name, bool snapshot_replay = false) {
  TwoCheckpoints run;
  run.run_dir =
      std::filesystem::temp_directory_path() / ("rqf_fallback_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(run.run_dir);
  auto engine = MakeEngine(run.run_dir, snapshot_replay);
  Rng rng(5);
  uint64_t sequence = 0;
  for (int b = 0; b < 12; ++b)
    EXPECT_EQ(engine->Ingest(MakeBatch(engine->config_hash(), 0, sequence++, 25, rng)), std::nullopt);
  run.older_updates = engine->Stats().updates;
  run.older = engine->WriteCheckpoint().value();
  for (int b = 0; b < 12; ++b)
    EXPECT_EQ(engine->Ingest(MakeBatch(engine->config_hash(), 0, sequence++, 25, rng)), std::nullopt);
  run.newer_updates = engine->Stats().updates;
  run.newer = engine->WriteCheckpoint().value();
  EXPECT_LT(run.older_updates, run.newer_updates);
  return run;
}

std::string ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void WriteBytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

TEST(LearnerResumeFallbackTest, EightFlippedBytesInTheNewestCheckpointResumeFromTheOlderOne) {
  const TwoCheckpoints run = WriteTwoCheckpoints("flipped");
  std::string bytes = ReadBytes(run.newer);
  for (size_t i = bytes.size() / 2; i < bytes.size() / 2 + 8; ++i) bytes[i] = char(~bytes[i]);
  WriteBytes(run.newer, bytes);
  auto resumed = MakeEngine(run.run_dir);
  const Status status = resumed->RestoreLatest();
  ASSERT_TRUE(status.ok()) << status.ToString();
  EXPECT_EQ(resumed->Stats().updates, run.older_updates);
  EXPECT_EQ(resumed->Stats().env_steps, 300);
  std::filesystem::remove_all(run.run_dir);
}

TEST(LearnerResumeFallbackTest, ANewestCheckpointCutToAThirdResumesFromTheOlderOne) {
  const TwoCheckpoints run = WriteTwoCheckpoints("truncated");
  const std::string bytes = ReadBytes(run.newer);
  WriteBytes(run.newer, bytes.substr(0, bytes.size() / 3));
  auto resumed = MakeEngine(run.run_dir);
  ASSERT_TRUE(resumed->RestoreLatest().ok());
  EXPECT_EQ(resumed->Stats().updates, run.older_updates);
  std::filesystem::remove_all(run.run_dir);
}

TEST(LearnerResumeFallbackTest, ANewestCheckpointWithoutItsSidecarResumesFromTheOlderOne) {
  const TwoCheckpoints run = WriteTwoCheckpoints("sidecar");
  std::filesystem::remove(CheckpointPathsFor(run.newer).sidecar);
  auto resumed = MakeEngine(run.run_dir);
  ASSERT_TRUE(resumed->RestoreLatest().ok());
  EXPECT_EQ(resumed->Stats().updates, run.older_updates);
  std::filesystem::remove_all(run.run_dir);
}

TEST(LearnerResumeFallbackTest, ADamagedReplaySnapshotResumesTheCheckpointWithAnEmptyReplayThatWarmsUpAgain) {
  const TwoCheckpoints run = WriteTwoCheckpoints("replay", /*snapshot_replay=*/true);
  const std::filesystem::path replay = CheckpointPathsFor(run.newer).replay;
  ASSERT_TRUE(std::filesystem::exists(replay));
  std::string bytes = ReadBytes(replay);
  for (size_t i = bytes.size() / 2; i < bytes.size() / 2 + 8; ++i) bytes[i] = char(~bytes[i]);
  WriteBytes(replay, bytes);
  auto resumed = MakeEngine(run.run_dir, /*snapshot_replay=*/true);
  const Status status = resumed->RestoreLatest();
  ASSERT_TRUE(status.ok()) << status.ToString();
  const LearnerStats stats = resumed->Stats();
  EXPECT_EQ(stats.updates, run.newer_updates);  // the newest checkpoint's weights and counters
  EXPECT_EQ(stats.env_steps, 600);
  EXPECT_EQ(stats.replay_size, 0);
  // Actor 0 continues its sequence: 100 env steps of warm-up again before the next update.
  Rng rng(6);
  ASSERT_EQ(resumed->Ingest(MakeBatch(resumed->config_hash(), 0, 24, 100, rng)), std::nullopt);
  EXPECT_EQ(resumed->Stats().updates, run.newer_updates);
  ASSERT_EQ(resumed->Ingest(MakeBatch(resumed->config_hash(), 0, 25, 20, rng)), std::nullopt);
  EXPECT_EQ(resumed->Stats().updates, run.newer_updates + 2);
  std::filesystem::remove_all(run.run_dir);
}

TEST(LearnerResumeFallbackTest, WithEveryCheckpointDamagedTheResumeIsDataLossNamingEachFile) {
  const TwoCheckpoints run = WriteTwoCheckpoints("all");
  for (const auto& file : {run.older, run.newer}) {
    const std::string bytes = ReadBytes(file);
    WriteBytes(file, bytes.substr(0, bytes.size() / 2));
  }
  // The checkpoint of the start (0 updates) is there too when rqf-learner writes it; this run has none.
  auto resumed = MakeEngine(run.run_dir);
  const Status status = resumed->RestoreLatest();
  EXPECT_EQ(status.code(), StatusCode::kDataLoss);  // exit code 1
  EXPECT_NE(status.message().find(run.older.string() + " is damaged"), std::string::npos) << status.message();
  EXPECT_NE(status.message().find(run.newer.string() + " is damaged"), std::string::npos) << status.message();
  EXPECT_EQ(resumed->Stats().updates, 0);
  std::filesystem::remove_all(run.run_dir);
}

}  // namespace
}  // namespace rqf
