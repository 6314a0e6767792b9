#include "learner/replay_snapshot.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace rqf {
namespace {

const ReplayShape kShape{/*num_agents=*/2, /*observation_dim=*/3, /*action_dim=*/2};

std::filesystem::path TempFile(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("rqf_replay_" + name + "_" + std::to_string(::getpid()));
}

void Fill(ReplayBuffer& replay, int n, float offset) {
  for (int t = 0; t < n; ++t) {
    Matrix<float> obs = Matrix<float>::Constant(3, 2, offset + t);
    Matrix<float> act = Matrix<float>::Constant(2, 2, 0.001f * t);
    Matrix<float> next = Matrix<float>::Constant(3, 2, offset + t + 0.5f);
    replay.Insert(obs, act, float(t), t % 3 == 0, next);
  }
}

TEST(ReplaySnapshotTest, RestoresTheSameContentsAndSampling) {
  const auto path = TempFile("round_trip");
  ReplayBuffer original(/*capacity=*/50, kShape);
  Fill(original, 70, 0.0f);  // wrapped around: the ring order must survive
  ASSERT_TRUE(ReplaySnapshot::Write(original, path).ok());
  ReplayBuffer restored(50, kShape);
  Fill(restored, 5, 100.0f);  // replaced entirely
  ASSERT_TRUE(ReplaySnapshot::Read(path, &restored).ok());
  EXPECT_EQ(restored.inserted(), 70);
  EXPECT_EQ(restored.size(), 50);
  Rng a(3), b(3);
  JointBatch<float> x, y;
  original.Sample(64, a, &x);
  restored.Sample(64, b, &y);
  for (int j = 0; j < 2; ++j) {
    EXPECT_TRUE(x.observations[j] == y.observations[j]);
    EXPECT_TRUE(x.actions[j] == y.actions[j]);
    EXPECT_TRUE(x.next_observations[j] == y.next_observations[j]);
  }
  EXPECT_TRUE(x.rewards == y.rewards);
  EXPECT_TRUE(x.terminals == y.terminals);
  std::filesystem::remove(path);
}

TEST(ReplaySnapshotTest, KeepsTheEpisodeLinksOfNStepReturns) {
  const auto path = TempFile("n_step");
  ReplayBuffer original(/*capacity=*/50, kShape);
  // One long episode: step t's next observations are step t + 1's observations, each step the predecessor's
  // successor.
  int64_t previous = -1;
  for (int t = 0; t < 70; ++t) {
    previous = original.Insert(Matrix<float>::Constant(3, 2, float(t)), Matrix<float>::Zero(2, 2), 1.0f,
                               /*terminal=*/false, Matrix<float>::Constant(3, 2, float(t + 1)), previous);
  }
  ASSERT_TRUE(ReplaySnapshot::Write(original, path).ok());
  ReplayBuffer restored(50, kShape);
  ASSERT_TRUE(ReplaySnapshot::Read(path, &restored).ok());
  Rng a(4), b(4);
  JointBatch<float> x, y;
  const NStepReturns three{.n = 3, .gamma = 1.0};
  original.Sample(64, a, &x, three);
  restored.Sample(64, b, &y, three);
  EXPECT_TRUE(x.rewards == y.rewards);
  EXPECT_TRUE(x.bootstrap_discounts == y.bootstrap_discounts);
  EXPECT_TRUE(x.next_observations[0] == y.next_observations[0]);
  EXPECT_GT(y.rewards.maxCoeff(), 2.5f);  // some three-step returns were composed after the restore
  std::filesystem::remove(path);
}

TEST(ReplaySnapshotTest, RefusesAnotherCapacityOrShape) {
  const auto path = TempFile("shape");
  ReplayBuffer original(50, kShape);
  Fill(original, 10, 0.0f);
  ASSERT_TRUE(ReplaySnapshot::Write(original, path).ok());
  ReplayBuffer bigger(60, kShape);
  EXPECT_EQ(ReplaySnapshot::Read(path, &bigger).code(), StatusCode::kFailedPrecondition);
  ReplayBuffer wider(50, ReplayShape{2, 4, 2});
  EXPECT_EQ(ReplaySnapshot::Read(path, &wider).code(), StatusCode::kFailedPrecondition);
  std::filesystem::remove(path);
}

TEST(ReplaySnapshotTest, DetectsACorruptOrTruncatedFileAndLeavesTheBufferAlone) {
  const auto path = TempFile("corrupt");
  ReplayBuffer original(50, kShape);
  Fill(original, 10, 0.0f);
  ASSERT_TRUE(ReplaySnapshot::Write(original, path).ok());
  const auto size = std::filesystem::file_size(path);
  {
    std::fstream file(path, std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(std::streamoff(size / 2));
    file.put('\x7f');
  }
  ReplayBuffer target(50, kShape);
  Fill(target, 3, 9.0f);
  EXPECT_EQ(ReplaySnapshot::Read(path, &target).code(), StatusCode::kDataLoss);
  EXPECT_EQ(target.inserted(), 3);
  std::filesystem::resize_file(path, size - 20);
  EXPECT_EQ(ReplaySnapshot::Read(path, &target).code(), StatusCode::kDataLoss);
  EXPECT_EQ(target.inserted(), 3);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace rqf
