// Two runs on one DDS domain and topic prefix (issue 22): each learner would reject the other's actors' samples
// and the second run would sit at episode 0 for ever. The second is refused at its start instead, with a message
// that names the other run, the domain and the prefix, and exit code 2; the first is not disturbed.
// Real rqf-launch runs of the smoke config over shared memory and loopback.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/integration/child_process.h"
#include "tests/integration/json_fields.h"

#ifndef RQF_LAUNCH_BINARY
#error "RQF_LAUNCH_BINARY must name the rqf-launch executable"
#endif
#ifndef RQF_SOURCE_DIR
#error "RQF_SOURCE_DIR must name the source tree"
#endif

namespace rqf {
namespace {

using json_fields::JsonBool;
using json_fields::JsonInt;
using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = std::chrono::steady_clock;
using transport::testing::ChildProcess;

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

class TwoRunsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    domain_ = 40 + int((getpid() * 13) % 180);
    prefix_ = "rqftworuns_" + std::to_string(getpid()) + "/";
    dir_ = std::filesystem::temp_directory_path() / ("rqf_two_runs_test_" + std::to_string(getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    (void)std::system("fastdds shm clean >/dev/null 2>&1");
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }

  // rqf-launch of the smoke config into dir_/`name`, its stderr into dir_/`name`.stderr.log.
  ChildProcess Launch(const std::string& name, const std::string& extra) const {
    const std::string command = std::string("exec ") + RQF_LAUNCH_BINARY + " --config " + RQF_SOURCE_DIR +
                                "/configs/smoke.textproto --run-dir " + (dir_ / name).string() + " --dds-domain " +
                                std::to_string(domain_) + " --dds-prefix " + prefix_ + " --no-progress " + extra +
                                " 2> " + (dir_ / (name + ".stderr.log")).string();
    return ChildProcess({"/bin/sh", "-c", command});
  }

  int domain_ = 0;
  std::string prefix_;
  std::filesystem::path dir_;
};

TEST_F(TwoRunsTest, ASecondRunOnTheSameDomainAndPrefixIsRefusedAtItsStartWithExitTwo) {
  // Run A trains far longer than the test lasts; it is stopped at the end.
  ChildProcess first = Launch("a", "--set total_training_episodes=100000");
  ASSERT_TRUE(first.running());
  const auto deadline = Clock::now() + seconds(120);
  while (Clock::now() < deadline && ReadFile(dir_ / "a" / "train.csv").find("\n3,") == std::string::npos) {
    std::this_thread::sleep_for(milliseconds(50));
  }
  ASSERT_NE(ReadFile(dir_ / "a" / "train.csv").find("\n3,"), std::string::npos) << "run A did not train in 120 s";

  ChildProcess second = Launch("b", "");
  const std::string refused = second.WaitForLine("{\"event\":\"final\"", seconds(60));
  ASSERT_FALSE(refused.empty()) << "the second run was not refused within 60 s";
  EXPECT_EQ(second.Wait(seconds(30)), 2);
  EXPECT_EQ(JsonBool(refused, "ok"), false);
  EXPECT_EQ(JsonInt(refused, "global_episodes"), 0);
  const std::string says = ReadFile(dir_ / "b.stderr.log");
  EXPECT_NE(says.find("another run ('smoke-"), std::string::npos) << says;
  EXPECT_NE(says.find("is live on DDS domain " + std::to_string(domain_) + ", topic prefix '" + prefix_ + "'"),
            std::string::npos)
      << says;
  EXPECT_NE(says.find("--dds-domain or --dds-prefix"), std::string::npos) << says;
  // Refused before it wrote anything: the same run directory takes the run again with another prefix.
  EXPECT_FALSE(std::filesystem::exists(dir_ / "b" / "run_id"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "b" / "config.textproto"));

  // Run A went on undisturbed, and stops cleanly.
  ASSERT_TRUE(first.running());
  ASSERT_EQ(kill(first.pid(), SIGINT), 0);
  const std::string stopped = first.WaitForLine("{\"event\":\"final\"", seconds(60));
  ASSERT_FALSE(stopped.empty());
  EXPECT_EQ(first.Wait(seconds(30)), 0);
  EXPECT_EQ(JsonBool(stopped, "ok"), true);
  EXPECT_EQ(JsonInt(stopped, "learner_restarts"), 0);
  EXPECT_GE(JsonInt(stopped, "global_episodes").value_or(0), 3);
}

}  // namespace
}  // namespace rqf
