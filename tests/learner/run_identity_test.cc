// A run directory names its run, and no new run is written over another: every entry point (rqf-launch,
// rqf-learner, rqf-train) takes the new run's folder from NewRunDirectory, and --resume refuses a folder without a
// run before reading anything else in it.
#include "learner/run_identity.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

namespace rqf {
namespace {

class RunIdentityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = std::filesystem::temp_directory_path() / ("rqf_run_identity_" + std::to_string(::getpid()));
    std::filesystem::remove_all(root_);
    std::filesystem::create_directories(root_);
  }
  void TearDown() override { std::filesystem::remove_all(root_); }

  // A folder holding a run, as a learner leaves it.
  std::filesystem::path MakeRun(const std::string& name) {
    const std::filesystem::path dir = root_ / name;
    std::filesystem::create_directories(dir);
    EXPECT_TRUE(WriteRunId(dir, NewRunId(name)).ok());
    return dir;
  }

  std::filesystem::path root_;
};

TEST_F(RunIdentityTest, ANewRunTakesTheDefaultFolderWhileItHoldsNoRun) {
  const auto dir = NewRunDirectory(root_ / "smoke", {});
  ASSERT_TRUE(dir.ok()) << dir.status().ToString();
  EXPECT_EQ(*dir, root_ / "smoke");
}

TEST_F(RunIdentityTest, ANewRunGoesToTheFirstFreeNumberedFolderWhenTheDefaultHoldsARun) {
  MakeRun("smoke");
  MakeRun("smoke-2");
  const auto dir = NewRunDirectory(root_ / "smoke", {});
  ASSERT_TRUE(dir.ok()) << dir.status().ToString();
  EXPECT_EQ(*dir, root_ / "smoke-3");
}

TEST_F(RunIdentityTest, AnAskedFolderThatHoldsARunIsRefusedNotOverwritten) {
  const auto earlier = MakeRun("mine");
  const auto dir = NewRunDirectory(root_ / "smoke", earlier);
  ASSERT_FALSE(dir.ok());
  EXPECT_EQ(dir.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(dir.status().message().find("already holds run"), std::string::npos) << dir.status().ToString();
}

TEST_F(RunIdentityTest, AnAskedFolderThatIsAFileIsAUsageError) {
  const auto file = root_ / "a-file";
  std::ofstream(file) << "not a folder\n";
  const auto dir = NewRunDirectory(root_ / "smoke", file);
  ASSERT_FALSE(dir.ok());
  EXPECT_EQ(dir.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(dir.status().message().find("is a file"), std::string::npos) << dir.status().ToString();
}

TEST_F(RunIdentityTest, AnEmptyAskedFolderIsUsed) {
  std::filesystem::create_directories(root_ / "empty");
  const auto dir = NewRunDirectory(root_ / "smoke", root_ / "empty");
  ASSERT_TRUE(dir.ok()) << dir.status().ToString();
  EXPECT_EQ(*dir, root_ / "empty");
}

TEST_F(RunIdentityTest, ResumingAFolderWithoutARunSaysSoByName) {
  std::filesystem::create_directories(root_ / "empty");
  const Status empty = CheckHoldsARun(root_ / "empty");
  EXPECT_EQ(empty.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(empty.message().find("holds no run"), std::string::npos) << empty.ToString();
  const Status missing = CheckHoldsARun(root_ / "nowhere");
  EXPECT_EQ(missing.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(missing.message().find("not a run directory"), std::string::npos) << missing.ToString();
  EXPECT_TRUE(CheckHoldsARun(MakeRun("resumable")).ok());
}

}  // namespace
}  // namespace rqf
