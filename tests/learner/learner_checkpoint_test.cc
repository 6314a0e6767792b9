#include "learner/learner_checkpoint.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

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

}  // namespace
}  // namespace rqf
