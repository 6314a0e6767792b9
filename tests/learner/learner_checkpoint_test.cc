#include "learner/learner_checkpoint.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>

namespace rqf {
namespace {

std::filesystem::path TempDir(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("rqf_ckpt_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

QFunctionalSpec SmallSpec() {
  QFunctionalSpec spec;
  spec.hidden_sizes = {8};
  return spec;
}

// The file names of the checkpoint folder live in learner_checkpoint.h alone; the tools read them from there.
TEST(CheckpointNamesTest, ACheckpointFileNamesItsUpdateCountAndAPhasePolicyItsPhase) {
  EXPECT_EQ(CheckpointUpdates(CheckpointPathsFor("/r/checkpoints", 1234).checkpoint), 1234);
  EXPECT_EQ(CheckpointUpdates("/r/checkpoints/ckpt-000000000042.binpb"), 42);
  EXPECT_EQ(CheckpointUpdates("/r/checkpoints/ckpt-000000000042.binpb.sidecar.binpb"), -1);
  EXPECT_EQ(CheckpointUpdates(PhasePolicyPath("/r/checkpoints", 0)), -1) << "not pruned with the checkpoints";
  EXPECT_EQ(PhasePolicyPath("/r/checkpoints", 1), std::filesystem::path("/r/checkpoints/phase-1-final.binpb"));
}

TEST(LearnerCheckpointTest, AnAgentRoundTripsExactly) {
  Rng rng(1);
  auto team = MakeTeam<float>(1, SmallSpec(), AdamOptions{}, rng);
  team[0].optimizer.first_moment().setRandom();
  team[0].optimizer.second_moment().setRandom();
  team[0].optimizer.set_step(17);
  team[0].target.network().parameters().setRandom();
  checkpoint::AgentState state;
  EncodeAgent(0, team[0], &state);
  EXPECT_EQ(std::vector<int>(state.layer_sizes().begin(), state.layer_sizes().end()),
            (std::vector<int>{42, 8, 6}));
  auto other = MakeTeam<float>(1, SmallSpec(), AdamOptions{}, Rng(2));
  ASSERT_TRUE(DecodeAgent(state, &other[0]).ok());
  EXPECT_TRUE(other[0].prediction.network().parameters() == team[0].prediction.network().parameters());
  EXPECT_TRUE(other[0].target.network().parameters() == team[0].target.network().parameters());
  EXPECT_TRUE(other[0].optimizer.first_moment() == team[0].optimizer.first_moment());
  EXPECT_TRUE(other[0].optimizer.second_moment() == team[0].optimizer.second_moment());
  EXPECT_EQ(other[0].optimizer.step(), 17);
}

TEST(LearnerCheckpointTest, RefusesAnAgentOfAnotherShape) {
  auto team = MakeTeam<float>(1, SmallSpec(), AdamOptions{}, Rng(1));
  checkpoint::AgentState state;
  EncodeAgent(0, team[0], &state);
  QFunctionalSpec wider = SmallSpec();
  wider.hidden_sizes = {16};
  auto other = MakeTeam<float>(1, wider, AdamOptions{}, Rng(1));
  EXPECT_EQ(DecodeAgent(state, &other[0]).code(), StatusCode::kFailedPrecondition);
}

TEST(LearnerCheckpointTest, ANormalizedAgentKeepsItsTrainedNetworkAndStatisticsAndShowsThePolicyOnRawInputs) {
  auto team = MakeTeam<float>(1, SmallSpec(), AdamOptions{}, Rng(1));
  ObservationNormalizer normalizer(1, 42), observed(1, 42);
  Rng rng(5);
  for (int t = 0; t < 50; ++t) {
    Matrix<float> x(42, 1);
    for (int i = 0; i < 42; ++i) x(i, 0) = float(i * 0.1 + rng.Normal());
    (t < 40 ? normalizer : observed).Observe(x);
  }
  checkpoint::AgentState state;
  EncodeNormalizedAgent(0, team[0], normalizer, observed, &state);
  EXPECT_EQ(state.observation_statistics().count(), 40);
  EXPECT_EQ(state.observed_since_update().count(), 10);
  const std::vector<float> policy = normalizer.FoldIntoFirstLayer(
      0, team[0].prediction.network().spec(),
      std::span<const float>(team[0].prediction.network().parameters().data(),
                             size_t(team[0].prediction.network().num_parameters())));
  EXPECT_EQ(std::vector<float>(state.prediction().begin(), state.prediction().end()), policy);

  auto other = MakeTeam<float>(1, SmallSpec(), AdamOptions{}, Rng(2));
  ObservationNormalizer restored(1, 42), restored_observed(1, 42);
  ASSERT_TRUE(DecodeNormalizedAgent(state, &other[0], &restored, &restored_observed).ok());
  EXPECT_TRUE(other[0].prediction.network().parameters() == team[0].prediction.network().parameters());
  EXPECT_EQ(restored.statistics(0).mean, normalizer.statistics(0).mean);
  EXPECT_EQ(restored.statistics(0).m2, normalizer.statistics(0).m2);
  EXPECT_EQ(restored_observed.statistics(0).count, 10);

  checkpoint::AgentState plain;
  EncodeAgent(0, team[0], &plain);
  const Status refused = DecodeNormalizedAgent(plain, &other[0], &restored, &restored_observed);
  EXPECT_EQ(refused.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.message().find("has no observation statistics"), std::string::npos);
}

TEST(LearnerCheckpointTest, RngStatesAndGraphsRoundTrip) {
  Rng rng(99);
  rng.Next();
  auto decoded = DecodeRngState(EncodeRngState(rng.state()));
  ASSERT_TRUE(decoded.ok());
  EXPECT_EQ(*decoded, rng.state());
  EXPECT_FALSE(DecodeRngState("short").ok());
  checkpoint::GraphState state;
  EncodeGraph(RelationalGraph::PaperAfter(4, 1), &state);
  EXPECT_EQ(state.w_size(), 16);
  EXPECT_DOUBLE_EQ(state.w(0 * 4 + 1), 0.1);
  auto graph = DecodeGraph(state);
  ASSERT_TRUE(graph.ok());
  EXPECT_EQ(*graph, RelationalGraph::PaperAfter(4, 1));
}

TEST(LearnerCheckpointTest, FindsTheLatestAndPrunesOldCheckpoints) {
  const auto dir = TempDir("prune");
  for (int64_t updates : {5, 100, 20}) {
    const CheckpointPaths paths = CheckpointPathsFor(dir, updates);
    checkpoint::Checkpoint ckpt;
    ckpt.mutable_counters()->set_updates(updates);
    ASSERT_TRUE(WriteProtoFile(ckpt, paths.checkpoint).ok());
    ASSERT_TRUE(WriteProtoFile(learner::LearnerSidecar(), paths.sidecar).ok());
  }
  auto latest = LatestCheckpoint(dir);
  ASSERT_TRUE(latest.ok());
  EXPECT_EQ(latest->filename(), "ckpt-000000000100.binpb");
  checkpoint::Checkpoint read;
  ASSERT_TRUE(ReadProtoFile(*latest, &read).ok());
  EXPECT_EQ(read.counters().updates(), 100);
  ASSERT_TRUE(PruneCheckpoints(dir, 2).ok());
  EXPECT_FALSE(std::filesystem::exists(CheckpointPathsFor(dir, 5).checkpoint));
  EXPECT_FALSE(std::filesystem::exists(CheckpointPathsFor(dir, 5).sidecar));
  EXPECT_TRUE(std::filesystem::exists(CheckpointPathsFor(dir, 20).checkpoint));
  EXPECT_EQ(LatestCheckpoint(TempDir("empty")).status().code(), StatusCode::kNotFound);
  {
    std::ofstream garbage(dir / "ckpt-000000000200.binpb");
    garbage << "\xff\xff\xff not a proto";
  }
  EXPECT_EQ(ReadProtoFile(dir / "ckpt-000000000200.binpb", &read).code(), StatusCode::kDataLoss);
  std::filesystem::remove_all(dir);
}

// Checkpoints at 100, 200 and 300 updates, each with its sidecar, as the learner writes them.
void WriteCheckpoints(const std::filesystem::path& dir) {
  for (int64_t updates : {100, 200, 300}) {
    const CheckpointPaths paths = CheckpointPathsFor(dir, updates);
    checkpoint::Checkpoint ckpt;
    ckpt.set_run_id("run");
    ckpt.mutable_counters()->set_updates(updates);
    ckpt.add_agents()->mutable_prediction()->Resize(1000, 0.5f);
    learner::LearnerSidecar sidecar;
    sidecar.set_updates(updates);
    ASSERT_TRUE(WriteProtoFile(sidecar, paths.sidecar).ok());
    ASSERT_TRUE(WriteProtoFile(ckpt, paths.checkpoint).ok());
  }
}

std::string ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void WriteBytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

void FlipEightBytesInTheMiddle(const std::filesystem::path& path) {
  std::string bytes = ReadBytes(path);
  for (size_t i = bytes.size() / 2; i < bytes.size() / 2 + 8; ++i) bytes[i] = char(~bytes[i]);
  WriteBytes(path, bytes);
}

void TruncateToAThird(const std::filesystem::path& path) {
  const std::string bytes = ReadBytes(path);
  WriteBytes(path, bytes.substr(0, bytes.size() / 3));
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(LearnerCheckpointTest, ReadingACheckpointWithFlippedBytesIsDataLossNamingTheFile) {
  const auto dir = TempDir("flipped_read");
  WriteCheckpoints(dir);
  const auto file = CheckpointPathsFor(dir, 300).checkpoint;
  FlipEightBytesInTheMiddle(file);
  checkpoint::Checkpoint read;
  const Status status = ReadProtoFile(file, &read);
  EXPECT_EQ(status.code(), StatusCode::kDataLoss);
  EXPECT_TRUE(Contains(status.message(), file.string() + " is damaged: checksum mismatch"))
      << status.message();
  bool verified = false;
  ASSERT_TRUE(ReadProtoFile(CheckpointPathsFor(dir, 200).checkpoint, &read, &verified).ok());
  EXPECT_TRUE(verified);
  std::filesystem::remove_all(dir);
}

TEST(LearnerCheckpointTest, AResumeSkipsANewestCheckpointWithFlippedBytes) {
  const auto dir = TempDir("flipped");
  WriteCheckpoints(dir);
  FlipEightBytesInTheMiddle(CheckpointPathsFor(dir, 300).checkpoint);
  auto whole = NewestWholeCheckpoint(dir);
  ASSERT_TRUE(whole.ok()) << whole.status().ToString();
  EXPECT_EQ(whole->checkpoint, CheckpointPathsFor(dir, 200).checkpoint);
  ASSERT_EQ(whole->skipped.size(), 1u);
  EXPECT_TRUE(Contains(whole->skipped[0], "ckpt-000000000300.binpb is damaged: checksum mismatch"))
      << whole->skipped[0];
  std::filesystem::remove_all(dir);
}

TEST(LearnerCheckpointTest, AResumeSkipsANewestCheckpointCutToAThird) {
  const auto dir = TempDir("truncated");
  WriteCheckpoints(dir);
  TruncateToAThird(CheckpointPathsFor(dir, 300).checkpoint);
  auto whole = NewestWholeCheckpoint(dir);
  ASSERT_TRUE(whole.ok()) << whole.status().ToString();
  EXPECT_EQ(whole->checkpoint, CheckpointPathsFor(dir, 200).checkpoint);
  ASSERT_EQ(whole->skipped.size(), 1u);
  EXPECT_TRUE(Contains(whole->skipped[0], "ckpt-000000000300.binpb is damaged")) << whole->skipped[0];
  EXPECT_TRUE(Contains(whole->skipped[0], "(truncated)")) << whole->skipped[0];
  std::filesystem::remove_all(dir);
}

TEST(LearnerCheckpointTest, AResumeSkipsCheckpointsWhoseSidecarIsMissingOrDamaged) {
  const auto dir = TempDir("sidecar");
  WriteCheckpoints(dir);
  std::filesystem::remove(CheckpointPathsFor(dir, 300).sidecar);
  FlipEightBytesInTheMiddle(CheckpointPathsFor(dir, 200).sidecar);
  auto whole = NewestWholeCheckpoint(dir);
  ASSERT_TRUE(whole.ok()) << whole.status().ToString();
  EXPECT_EQ(whole->checkpoint, CheckpointPathsFor(dir, 100).checkpoint);
  ASSERT_EQ(whole->skipped.size(), 2u);
  EXPECT_TRUE(Contains(whole->skipped[0],
                       "ckpt-000000000300.binpb: its sidecar "
                       "ckpt-000000000300.binpb.sidecar.binpb is missing"))
      << whole->skipped[0];
  EXPECT_TRUE(Contains(whole->skipped[1], "ckpt-000000000200.binpb.sidecar.binpb is damaged"))
      << whole->skipped[1];
  std::filesystem::remove_all(dir);
}

TEST(LearnerCheckpointTest, ASidecarOfAnotherCheckpointIsNotWhole) {
  const auto dir = TempDir("swapped");
  WriteCheckpoints(dir);
  std::filesystem::copy_file(CheckpointPathsFor(dir, 200).sidecar, CheckpointPathsFor(dir, 300).sidecar,
                             std::filesystem::copy_options::overwrite_existing);
  auto whole = NewestWholeCheckpoint(dir);
  ASSERT_TRUE(whole.ok());
  EXPECT_EQ(whole->checkpoint, CheckpointPathsFor(dir, 200).checkpoint);
  ASSERT_EQ(whole->skipped.size(), 1u);
  EXPECT_TRUE(Contains(whole->skipped[0], "is of another checkpoint (200 updates, the checkpoint 300)"))
      << whole->skipped[0];
  std::filesystem::remove_all(dir);
}

TEST(LearnerCheckpointTest, WhenEveryCheckpointIsDamagedTheErrorNamesEachAndWhy) {
  const auto dir = TempDir("all");
  WriteCheckpoints(dir);
  FlipEightBytesInTheMiddle(CheckpointPathsFor(dir, 300).checkpoint);
  TruncateToAThird(CheckpointPathsFor(dir, 200).checkpoint);
  std::filesystem::remove(CheckpointPathsFor(dir, 100).sidecar);
  auto whole = NewestWholeCheckpoint(dir);
  ASSERT_EQ(whole.status().code(), StatusCode::kDataLoss);
  const std::string& message = whole.status().message();
  EXPECT_TRUE(Contains(message, "no whole checkpoint in " + dir.string() + " (each of the 3 is damaged)"))
      << message;
  EXPECT_TRUE(Contains(message, "ckpt-000000000300.binpb is damaged: checksum mismatch")) << message;
  EXPECT_TRUE(Contains(message, "ckpt-000000000200.binpb is damaged: the file holds")) << message;
  EXPECT_TRUE(Contains(message, "ckpt-000000000100.binpb: its sidecar")) << message;
  EXPECT_EQ(NewestWholeCheckpoint(TempDir("none")).status().code(), StatusCode::kNotFound);
  std::filesystem::remove_all(dir);
}

TEST(LearnerCheckpointTest, ACheckpointOfTheFormatBeforeChecksumsIsStillRead) {
  const auto dir = TempDir("legacy");
  checkpoint::Checkpoint ckpt;
  ckpt.set_format_version(kCheckpointFormatVersion);
  ckpt.mutable_counters()->set_updates(7);
  WriteBytes(dir / "ckpt-000000000007.binpb", ckpt.SerializeAsString());
  checkpoint::Checkpoint read;
  bool verified = true;
  ASSERT_TRUE(ReadProtoFile(dir / "ckpt-000000000007.binpb", &read, &verified).ok());
  EXPECT_EQ(read.counters().updates(), 7);
  EXPECT_FALSE(verified);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rqf
