// A resumed run rejoins its DDS domain and topic prefix (issue 22, item 7): a run started with --dds-domain and
// --dds-prefix, stopped with Ctrl-C and continued as its hint says (`rqf-launch --resume --run-dir DIR`, no DDS
// flags), runs where it ran before -- not on the config's domain, which may be another live run's.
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
using json_fields::JsonString;
using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = std::chrono::steady_clock;
using transport::testing::ChildProcess;

std::vector<std::string> LinesStartingWith(const std::filesystem::path& file, const std::string& prefix) {
  std::vector<std::string> lines;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(prefix, 0) == 0) lines.push_back(line);
  }
  return lines;
}

size_t Rows(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  size_t rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  return rows > 0 ? rows - 1 : 0;
}

TEST(ResumeEndpointTest, AResumeWithoutDdsFlagsRejoinsTheDomainAndPrefixTheRunWasStartedOn) {
  const int domain = 60 + int((getpid() * 17) % 160);
  const std::string prefix = "rqfresume_" + std::to_string(getpid()) + "/";
  const auto run_dir = std::filesystem::temp_directory_path() / ("rqf_resume_endpoint_test_" + std::to_string(getpid()));
  std::filesystem::remove_all(run_dir);

  ChildProcess started({RQF_LAUNCH_BINARY, "--config", std::string(RQF_SOURCE_DIR) + "/configs/smoke.textproto", "--set",
                        "total_training_episodes=200", "--set", "schedule.event[0].at_episode=100", "--run-dir",
                        run_dir.string(), "--dds-domain", std::to_string(domain), "--dds-prefix", prefix,
                        "--no-progress"});
  ASSERT_TRUE(started.running());
  const auto deadline = Clock::now() + seconds(120);
  while (Clock::now() < deadline && Rows(run_dir / "train.csv") < 20) std::this_thread::sleep_for(milliseconds(50));
  ASSERT_GE(Rows(run_dir / "train.csv"), 20u) << "the run did not train in 120 s";
  ASSERT_EQ(kill(started.pid(), SIGINT), 0);
  const std::string stopped = started.WaitForLine("{\"event\":\"final\"", seconds(60));
  ASSERT_FALSE(stopped.empty());
  EXPECT_EQ(started.Wait(seconds(30)), 0);
  ASSERT_EQ(JsonBool(stopped, "completed"), false) << "stopped before its end";

  // As the hint says: no DDS flags.
  ChildProcess resumed({RQF_LAUNCH_BINARY, "--resume", "--run-dir", run_dir.string(), "--no-progress"});
  const std::string final_line = resumed.WaitForLine("{\"event\":\"final\"", seconds(240));
  ASSERT_FALSE(final_line.empty());
  EXPECT_EQ(resumed.Wait(seconds(30)), 0);
  EXPECT_EQ(JsonBool(final_line, "completed"), true) << final_line;
  const auto readies = LinesStartingWith(run_dir / "logs" / "learner.stderr.log", "{\"event\":\"ready\"");
  ASSERT_EQ(readies.size(), 2u);
  for (const std::string& ready : readies) {
    EXPECT_EQ(JsonInt(ready, "domain_id"), domain) << ready;
    EXPECT_EQ(JsonString(ready, "topic_prefix"), prefix) << ready;
  }
  // The actors followed it there: they joined and finished the run.
  for (const std::string name : {"actor-train-0.log", "actor-train-1.log", "actor-eval-0.log"}) {
    const auto finals = LinesStartingWith(run_dir / "logs" / name, "{\"event\":\"final\"");
    ASSERT_EQ(finals.size(), 2u) << name;
    EXPECT_EQ(JsonBool(finals[1], "stopped_by_request"), false) << name;
  }
  (void)std::system("fastdds shm clean >/dev/null 2>&1");
  if (!::testing::Test::HasFailure()) std::filesystem::remove_all(run_dir);
}

}  // namespace
}  // namespace rqf
