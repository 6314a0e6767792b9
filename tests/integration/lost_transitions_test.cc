// Lost transitions do not deadlock a run (issue 22). The smoke run over real DDS (shared memory + loopback): a
// learner that drops batches as if lost on the wire, and a learner stopped (SIGSTOP) for seconds under rqf-launch,
// both complete; the lost env steps are counted and logged, and the launcher notices the stall.
// Each test has its own run directory, DDS domain and topic prefix.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/integration/child_process.h"
#include "tests/integration/json_fields.h"

#ifndef RQF_LAUNCH_BINARY
#error "RQF_LAUNCH_BINARY must name the rqf-launch executable"
#endif
#ifndef RQF_LEARNER_BINARY
#error "RQF_LEARNER_BINARY must name the rqf-learner executable"
#endif
#ifndef RQF_ACTOR_BINARY
#error "RQF_ACTOR_BINARY must name the rqf-actor executable"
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

// A shorter smoke run: 40 episodes, the malfunction at 20.
const std::vector<std::string> kOverrides = {"--set", "total_training_episodes=40", "--set",
                                             "schedule.event[0].at_episode=20"};

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

class LostTransitionsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    static int test_index = 0;
    domain_ = 30 + int((getpid() * 11 + test_index++) % 190);
    prefix_ = "rqflost_" + std::to_string(getpid()) + "_" + name + "/";
    dir_ = std::filesystem::temp_directory_path() / ("rqf_lost_test_" + std::to_string(getpid()) + "_" + name);
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    (void)std::system("fastdds shm clean >/dev/null 2>&1");
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }

  std::vector<std::string> Dds() const {
    return {"--dds-domain", std::to_string(domain_), "--dds-prefix", prefix_};
  }
  std::vector<std::string> Actor(const std::string& role, int index) const {
    std::vector<std::string> args = {RQF_ACTOR_BINARY, "--run-dir", (dir_ / "run").string(), "--role", role,
                                     "--index", std::to_string(index), "--wait-for-learner-s", "60"};
    for (const std::string& a : Dds()) args.push_back(a);
    return args;
  }

  int domain_ = 0;
  std::string prefix_;
  std::filesystem::path dir_;
};

TEST_F(LostTransitionsTest, BatchesLostOnTheWaySpendTheirCreditAndTheRunCompletes) {
  // Every 5th batch the learner takes is dropped unseen: a fifth of the env steps is lost, far more than the
  // rate limiter's tolerance of 500. Credit granted against the received steps alone would stall at once.
  std::vector<std::string> learner_args = {RQF_LEARNER_BINARY, "--run-dir", (dir_ / "run").string(), "--config",
                                           std::string(RQF_SOURCE_DIR) + "/configs/smoke.textproto",
                                           "--test-drop-every-nth-batch", "5", "--lost-transitions-grace-ms", "2000"};
  for (const std::string& a : kOverrides) learner_args.push_back(a);
  for (const std::string& a : Dds()) learner_args.push_back(a);
  ChildProcess learner(learner_args);
  ASSERT_TRUE(learner.running());
  ASSERT_NE(learner.WaitForLine("{\"event\":\"ready\"", seconds(60)), "") << learner.output();
  ChildProcess eval(Actor("eval", 0));
  ChildProcess train0(Actor("train", 0));
  ChildProcess train1(Actor("train", 1));

  const std::string learner_final = learner.WaitForLine("{\"event\":\"final\"", seconds(240));
  ASSERT_NE(learner_final, "") << "the run with lost batches did not finish in 240 s";
  EXPECT_EQ(learner.Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] learner: %s\n", learner_final.c_str());
  long long steps_sent = 0;
  for (ChildProcess* actor : {&train0, &train1, &eval}) {
    const std::string line = actor->WaitForLine("{\"event\":\"final\"", seconds(60));
    EXPECT_EQ(actor->Wait(seconds(30)), 0);
    ASSERT_NE(line, "");
    EXPECT_EQ(JsonBool(line, "stopped_by_request"), false) << line;
    steps_sent += JsonInt(line, "steps_sent").value_or(0);
  }
  EXPECT_EQ(JsonBool(learner_final, "done"), true);
  const long long received = JsonInt(learner_final, "env_steps").value_or(0);
  const long long lost = JsonInt(learner_final, "env_steps_lost").value_or(0);
  EXPECT_GT(lost, 500) << "more than the tolerance was lost, and the run went on";
  // Every env step sent was received or counted lost, but for the last batches of the run (sent after the
  // learner's last look, or within the grace at the end).
  EXPECT_LE(received + lost, steps_sent);
  EXPECT_GE(received + lost, steps_sent - 2 * 1000);
  // The update-to-data ratio holds on what was received: one update per 10 env steps after the warm-up.
  EXPECT_EQ(JsonInt(learner_final, "updates"), (received - 1000) / 10);
  const std::string log = ReadFile(dir_ / "run" / "learner.log");
  EXPECT_NE(log.find("were lost on the way"), std::string::npos);
  EXPECT_NE(log.find("lost env steps"), std::string::npos) << "the progress line counts them";
}

TEST_F(LostTransitionsTest, ALearnerStoppedForSecondsIsNoticedByTheLauncherAndTheRunCompletes) {
  const std::filesystem::path launcher_log = dir_ / "launch.stderr.log";
  std::string command = std::string("exec ") + RQF_LAUNCH_BINARY + " --config " + RQF_SOURCE_DIR +
                        "/configs/smoke.textproto --run-dir " + (dir_ / "run").string() +
                        " --no-progress --stall-warning-s 3 --stall-restart-s 0";
  for (const std::string& a : kOverrides) command += " " + a;
  for (const std::string& a : Dds()) command += " " + a;
  command += " 2> " + launcher_log.string();
  ChildProcess launch({"/bin/sh", "-c", command});
  ASSERT_TRUE(launch.running());

  // The learner's pid, once it is ready, and the first episodes.
  std::optional<pid_t> learner;
  const auto deadline = Clock::now() + seconds(120);
  while (Clock::now() < deadline && !learner) {
    const std::string log = ReadFile(dir_ / "run" / "logs" / "learner.stderr.log");
    const size_t ready = log.find("{\"event\":\"ready\"");
    if (ready != std::string::npos && ReadFile(dir_ / "run" / "train.csv").find("\n1,") != std::string::npos) {
      learner = pid_t(JsonInt(log.substr(ready, log.find('\n', ready) - ready), "pid").value_or(-1));
    }
    std::this_thread::sleep_for(milliseconds(50));
  }
  ASSERT_TRUE(learner.has_value() && *learner > 0) << "the learner did not start training in 120 s";
  ASSERT_EQ(kill(*learner, SIGSTOP), 0);
  std::this_thread::sleep_for(seconds(8));
  ASSERT_EQ(kill(*learner, SIGCONT), 0);

  const std::string final_line = launch.WaitForLine("{\"event\":\"final\"", seconds(240));
  ASSERT_FALSE(final_line.empty()) << "the stopped and continued run did not finish in 240 s";
  EXPECT_EQ(launch.Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] %s\n", final_line.c_str());
  EXPECT_EQ(JsonBool(final_line, "completed"), true);
  EXPECT_EQ(JsonInt(final_line, "learner_restarts"), 0);
  const std::string launcher_says = ReadFile(launcher_log);
  EXPECT_NE(launcher_says.find("has made no progress for 3 s while not paused"), std::string::npos) << launcher_says;
  const std::string learner_log = ReadFile(dir_ / "run" / "logs" / "learner.stderr.log");
  const size_t final_at = learner_log.find("{\"event\":\"final\"");
  ASSERT_NE(final_at, std::string::npos);
  std::printf("[ MEASURED ] learner: %s\n", learner_log.substr(final_at, learner_log.find('\n', final_at) - final_at).c_str());
}

}  // namespace
}  // namespace rqf
