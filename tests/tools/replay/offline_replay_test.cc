// Offline replay feeds a learner engine from a recording: the same file gives bit-identical weights every
// time, the same weights as feeding the engine the original samples, rejects what the learner rejected,
// and stops at a corrupt frame with its offset.
#include "tools/replay/offline_replay.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "tests/tools/replay/replay_fixture.h"
#include "tools/record/recording_convert.h"
#include "tools/record/recording_format.h"
#include "learner/weights_hash.h"

namespace rqf {
namespace {

class OfflineReplayTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("rqf_offline_replay_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    records_ = testing::SmallRunRecords(/*episodes_per_actor=*/12);
    path_ = dir_ / "small_run.rqfrec";
    testing::WriteSmallRunRecording(path_, records_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::unique_ptr<LearnerEngine> NewEngine() const {
    LearnerEngineOptions options;
    options.run_id = testing::kReplayRunId;
    auto engine = LearnerEngine::Create(testing::SmallRunConfig(), options);
    EXPECT_TRUE(engine.ok()) << engine.status().ToString();
    return engine.ok() ? std::move(engine).value() : nullptr;
  }

  StatusOr<OfflineReplayResult> Replay(const std::filesystem::path& path) const {
    auto reader = RecordingReader::Open(path);
    if (!reader.ok()) return reader.status();
    auto engine = NewEngine();
    if (engine == nullptr) return InternalError("no engine");
    return ReplayOffline(reader->get(), engine.get());
  }

  std::filesystem::path dir_;
  std::filesystem::path path_;
  std::vector<recording::Record> records_;
};

TEST_F(OfflineReplayTest, ReplayingTheSameRecordingTwiceGivesBitIdenticalWeights) {
  const auto first = Replay(path_);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  const auto second = Replay(path_);
  ASSERT_TRUE(second.ok()) << second.status().ToString();
  EXPECT_GT(first->updates, 20);
  EXPECT_EQ(first->updates, second->updates);
  EXPECT_EQ(first->weights_hash, second->weights_hash);
  EXPECT_TRUE(first->closed_cleanly);
  // The updates changed the weights.
  EXPECT_NE(first->weights_hash, WeightsHash(NewEngine()->CurrentWeights()));
  std::printf("[ MEASURED ] %lld records, %lld updates, weights hash %016llx\n", (long long)first->records,
              (long long)first->updates, (unsigned long long)first->weights_hash);
}

TEST_F(OfflineReplayTest, ReplayGivesTheWeightsOfFeedingTheEngineTheOriginalSamples) {
  auto engine = NewEngine();
  for (const auto& record : records_) {
    if (record.has_transitions()) {
      (void)engine->Ingest(*FromRecording(record.transitions()));
      engine->RunPendingUpdates(std::numeric_limits<int64_t>::max());
      (void)engine->MaybeWeights();
    } else if (record.has_episode()) {
      (void)engine->OnEpisode(*FromRecording(record.episode()));
    }
  }
  const auto replayed = Replay(path_);
  ASSERT_TRUE(replayed.ok()) << replayed.status().ToString();
  EXPECT_GT(replayed->updates, 20);
  EXPECT_EQ(replayed->updates, engine->Stats().updates);
  EXPECT_EQ(replayed->weights_hash, WeightsHash(engine->CurrentWeights()));
}

TEST_F(OfflineReplayTest, SamplesTheLearnerRejectedAreRejectedAgainForTheSameReasons) {
  const auto result = Replay(path_);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_EQ(result->batches_rejected, 3);
  EXPECT_EQ(result->rejected_by_reason.at("foreign_run"), 1);
  EXPECT_EQ(result->rejected_by_reason.at("non_finite"), 1);
  EXPECT_EQ(result->rejected_by_reason.at("duplicate_sequence"), 1);
  EXPECT_EQ(result->controls_skipped, 2);
  EXPECT_EQ(result->episodes, 24);
}

TEST_F(OfflineReplayTest, RecordingCutShortReplaysItsCompleteRecords) {
  std::ifstream in(path_, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto cut = dir_ / "cut.rqfrec.partial";
  std::ofstream(cut, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size() / 2));
  const auto result = Replay(cut);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  EXPECT_TRUE(result->truncated_tail);
  EXPECT_FALSE(result->closed_cleanly);
  EXPECT_GT(result->records, 0);
  EXPECT_LT(result->records, int64_t(records_.size()));
}

TEST_F(OfflineReplayTest, CorruptRecordStopsTheReplayNamingItsOffset) {
  std::ifstream in(path_, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  bytes[bytes.size() / 2] ^= 0x04;
  const auto damaged = dir_ / "damaged.rqfrec";
  std::ofstream(damaged, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
  const auto result = Replay(damaged);
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(result.status().message().find("checksum"), std::string::npos) << result.status().ToString();
  EXPECT_NE(result.status().message().find("at byte "), std::string::npos);
}

}  // namespace
}  // namespace rqf
