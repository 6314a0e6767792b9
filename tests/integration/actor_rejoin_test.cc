// An actor that hears no learner starts over with a new DDS participant (rqf-actor --rejoin-after-s), so that a
// link that failed at the start -- Fast DDS 2.9's TCP transport does not retry a failed logical-port request --
// does not leave it stuck: real rqf-actor and rqf-learner processes, shared memory and loopback only.
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/integration/child_process.h"
#include "tests/integration/json_fields.h"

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
using std::chrono::seconds;
using transport::testing::ChildProcess;

// One train actor, no eval actor, a short run.
const std::vector<std::string> kOverrides = {"--set", "actors.num_train_actors=1", "--set", "actors.num_eval_actors=0",
                                             "--set", "total_training_episodes=10", "--set",
                                             "evaluation.every_episodes=0", "--set", "evaluation.final_test_episodes=0",
                                             "--set", "schedule.event[0].at_episode=5"};

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(ActorRejoinTest, AnActorThatHearsNoLearnerRecreatesItsParticipantAndJoinsOnceTheLearnerIsThere) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("rqf_actor_rejoin_test_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string config = std::string(RQF_SOURCE_DIR) + "/configs/smoke.textproto";
  const std::vector<std::string> dds = {"--dds-domain", std::to_string(40 + int(getpid() % 150)), "--dds-prefix",
                                        "rqfrejoin_" + std::to_string(getpid()) + "/"};
  std::vector<std::string> actor_args = {RQF_ACTOR_BINARY, "--config", config, "--role", "train", "--index", "0",
                                         "--rejoin-after-s", "1", "--wait-for-learner-s", "60", "--log-file",
                                         (dir / "actor.log").string()};
  actor_args.insert(actor_args.end(), kOverrides.begin(), kOverrides.end());
  actor_args.insert(actor_args.end(), dds.begin(), dds.end());
  ChildProcess actor(actor_args);
  ASSERT_TRUE(actor.running());
  std::this_thread::sleep_for(seconds(4));  // no learner yet: the actor starts over about every second
  ASSERT_TRUE(actor.running()) << actor.output();

  std::vector<std::string> learner_args = {RQF_LEARNER_BINARY, "--config", config, "--run-dir", (dir / "run").string()};
  learner_args.insert(learner_args.end(), kOverrides.begin(), kOverrides.end());
  learner_args.insert(learner_args.end(), dds.begin(), dds.end());
  ChildProcess learner(learner_args);
  ASSERT_FALSE(learner.WaitForLine("{\"event\":\"ready\"", seconds(30)).empty()) << learner.output();

  const std::string joined = actor.WaitForLine("{\"event\":\"joined\"", seconds(30));
  ASSERT_FALSE(joined.empty()) << "the actor did not join the learner that came up: " << actor.output();
  EXPECT_GE(JsonInt(joined, "participants_created").value_or(0), 3) << joined;
  const std::string learner_final = learner.WaitForLine("{\"event\":\"final\"", seconds(120));
  ASSERT_FALSE(learner_final.empty()) << learner.output();
  EXPECT_EQ(learner.Wait(seconds(30)), 0);
  EXPECT_EQ(JsonBool(learner_final, "done"), true);
  const std::string actor_final = actor.WaitForLine("{\"event\":\"final\"", seconds(60));
  EXPECT_EQ(actor.Wait(seconds(30)), 0);
  ASSERT_FALSE(actor_final.empty());
  EXPECT_GT(JsonInt(actor_final, "steps_sent").value_or(0), 0);
  const std::string log = ReadFile(dir / "actor.log");
  EXPECT_GE(Count(log, "recreating the DDS participant"), 2) << log;
  (void)std::system("fastdds shm clean >/dev/null 2>&1");
  if (!::testing::Test::HasFailure()) std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rqf
