// The runtime end to end, as a user runs it: rqf-launch starts the real rqf-learner and rqf-actor processes
// on the smoke config over real DDS (shared memory + loopback), and the tests read what they leave in the
// run directory -- the processes' JSON event lines (in <run dir>/logs), train.csv, eval.csv, learner.log.
// Each test has its own run directory, DDS domain and topic prefix.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tests/integration/child_process.h"
#include "tests/integration/json_fields.h"

#ifndef RQF_LAUNCH_BINARY
#error "RQF_LAUNCH_BINARY must name the rqf-launch executable"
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
using json_fields::JsonString;

using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = std::chrono::steady_clock;
using transport::testing::ChildProcess;

std::string SmokeConfig() { return std::string(RQF_SOURCE_DIR) + "/configs/smoke.textproto"; }

// The lines of `file` that start with `prefix`, in order.
std::vector<std::string> LinesStartingWith(const std::filesystem::path& file, const std::string& prefix) {
  std::vector<std::string> lines;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(prefix, 0) == 0) lines.push_back(line);
  }
  return lines;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int Column(const std::string& name) const {
    for (size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return int(i);
    }
    return -1;
  }
  long long Int(size_t row, const std::string& name) const {
    return std::stoll(rows.at(row).at(size_t(Column(name))));
  }
};
Csv ReadCsv(const std::filesystem::path& path) {
  Csv csv;
  std::ifstream in(path);
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream stream(line);
    std::string cell;
    while (std::getline(stream, cell, ',')) cells.push_back(cell);
    (first ? csv.header : csv.rows.emplace_back()) = cells;
    first = false;
  }
  return csv;
}

class LaunchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    static int test_index = 0;
    domain_ = 20 + int((getpid() * 7 + test_index++) % 200);
    prefix_ = "rqflaunchtest_" + std::to_string(getpid()) + "_" + name + "/";
    run_dir_ = std::filesystem::temp_directory_path() /
               ("rqf_launch_test_" + std::to_string(getpid()) + "_" + name);
    std::filesystem::remove_all(run_dir_);
  }
  void TearDown() override {
    (void)std::system("fastdds shm clean >/dev/null 2>&1");
    if (!HasFailure()) std::filesystem::remove_all(run_dir_);
  }

  std::vector<std::string> LaunchArgs(const std::vector<std::string>& overrides, bool resume = false) const {
    std::vector<std::string> args = {RQF_LAUNCH_BINARY};
    if (resume) {
      args.push_back("--resume");
    } else {
      args.push_back("--config");
      args.push_back(SmokeConfig());
      for (const std::string& o : overrides) {
        args.push_back("--set");
        args.push_back(o);
      }
    }
    for (const std::string& a :
         {std::string("--run-dir"), run_dir_.string(), std::string("--dds-domain"), std::to_string(domain_),
          std::string("--dds-prefix"), prefix_, std::string("--no-progress")}) {
      args.push_back(a);
    }
    return args;
  }

  std::filesystem::path Log(const std::string& name) const { return run_dir_ / "logs" / name; }

  // The pid in the newest {"event":"joined"} (actors) or {"event":"ready"} (learner) line of a log, once
  // there is one (polled up to `timeout`).
  std::optional<pid_t> WaitForPid(const std::string& log, const std::string& event, size_t nth,
                                  milliseconds timeout) const {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      const auto lines = LinesStartingWith(Log(log), "{\"event\":\"" + event + "\"");
      if (lines.size() >= nth) return pid_t(JsonInt(lines[nth - 1], "pid").value_or(-1));
      std::this_thread::sleep_for(milliseconds(20));
    }
    return std::nullopt;
  }

  // Polls the learner's train.csv (flushed every second or so) until it has at least `episodes` rows.
  bool WaitForEpisodes(size_t episodes, milliseconds timeout) const {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      if (ReadCsv(run_dir_ / "train.csv").rows.size() >= episodes) return true;
      std::this_thread::sleep_for(milliseconds(50));
    }
    return false;
  }

  // Every train.csv episode number 1..N once, in order.
  void ExpectEpisodesNumberedWithoutGaps(const Csv& train) const {
    ASSERT_GE(train.Column("global_episode"), 0);
    for (size_t i = 0; i < train.rows.size(); ++i) EXPECT_EQ(train.Int(i, "global_episode"), (long long)(i + 1));
  }

  int domain_ = 0;
  std::string prefix_;
  std::filesystem::path run_dir_;
};

TEST_F(LaunchTest, SmokeRunCompletesWithCountersThatAgreeAndTheScheduleOnTime) {
  ChildProcess launch(LaunchArgs({}));
  ASSERT_TRUE(launch.running());
  const std::string final_line = launch.WaitForLine("{\"event\":\"final\"", seconds(180));
  ASSERT_FALSE(final_line.empty()) << "rqf-launch printed no final line";
  EXPECT_EQ(launch.Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] %s\n", final_line.c_str());
  EXPECT_EQ(JsonBool(final_line, "completed"), true);
  EXPECT_EQ(JsonInt(final_line, "actor_restarts"), 0);
  EXPECT_EQ(JsonInt(final_line, "learner_restarts"), 0);

  // Every transition an actor sent was inserted once or counted as rejected.
  const auto learner_final = LinesStartingWith(Log("learner.stderr.log"), "{\"event\":\"final\"");
  ASSERT_EQ(learner_final.size(), 1u);
  long long batches_sent = 0, steps_sent = 0, train_episodes = 0;
  for (const std::string name : {"actor-train-0.log", "actor-train-1.log"}) {
    const auto lines = LinesStartingWith(Log(name), "{\"event\":\"final\"");
    ASSERT_EQ(lines.size(), 1u) << name;
    EXPECT_EQ(JsonBool(lines[0], "stopped_by_request"), false) << name << " did not end by the learner's stop";
    EXPECT_EQ(JsonInt(lines[0], "learners_seen"), 1);
    batches_sent += JsonInt(lines[0], "batches_sent").value_or(0);
    steps_sent += JsonInt(lines[0], "steps_sent").value_or(0);
    train_episodes += JsonInt(lines[0], "episodes_reported").value_or(0);
  }
  EXPECT_EQ(JsonInt(learner_final[0], "batches_received"), batches_sent);
  EXPECT_EQ(JsonInt(learner_final[0], "rejected_total"), 0);
  EXPECT_EQ(JsonInt(learner_final[0], "env_steps"), steps_sent);
  EXPECT_EQ(JsonInt(learner_final[0], "replay_size"), steps_sent);  // replay holds 20k, the run fewer
  // The update-to-data ratio: one update per 10 env steps after the 1000 of warm-up.
  EXPECT_EQ(JsonInt(learner_final[0], "updates"), (steps_sent - 1000) / 10);

  const Csv train = ReadCsv(run_dir_ / "train.csv");
  ExpectEpisodesNumberedWithoutGaps(train);
  EXPECT_GE(train.rows.size(), 80u);
  EXPECT_LE((long long)train.rows.size(), train_episodes);
  // The malfunction of agent 0 and the phase switch at episode 40: none before. Episodes already granted
  // insert credit when episode 40 was counted may still finish in phase 0 (the phase never goes back), and
  // of the phase-1 episodes only those already running at the switch (one per train env: 2 actors x 1
  // env) may finish without the malfunction.
  int previous_phase = 0, phase1_without = 0;
  for (size_t i = 0; i < train.rows.size(); ++i) {
    const long long episode = train.Int(i, "global_episode");
    const int phase = int(train.Int(i, "phase"));
    EXPECT_GE(phase, previous_phase) << "episode " << episode;
    previous_phase = phase;
    if (episode <= 40) {
      EXPECT_EQ(phase, 0) << "episode " << episode;
      EXPECT_EQ(train.Int(i, "malfunction"), 0) << "episode " << episode;
    } else if (phase == 1 && train.Int(i, "malfunction") == 0) {
      ++phase1_without;
    }
  }
  EXPECT_EQ(previous_phase, 1);
  EXPECT_LE(phase1_without, 2);
  // The graph switch with it.
  EXPECT_FALSE(LinesStartingWith(run_dir_ / "learner.log", "").empty());
  bool switched = false;
  for (const std::string& line : LinesStartingWith(run_dir_ / "learner.log", "")) {
    switched |= line.find("schedule event 0 at episode 40") != std::string::npos;
  }
  EXPECT_TRUE(switched);

  // Eval rounds on schedule: periodic ones at episodes 20, 40, 60 (80 is the end: its final test), and a
  // final test of each phase, at episodes 40 and 80.
  const Csv eval = ReadCsv(run_dir_ / "eval.csv");
  std::map<long long, int> periodic_at, final_at;
  for (size_t i = 0; i < eval.rows.size(); ++i) {
    (eval.Int(i, "final_test") ? final_at : periodic_at)[eval.Int(i, "global_episode")]++;
    EXPECT_EQ(eval.Int(i, "episodes"), eval.Int(i, "final_test") ? 10 : 5);
  }
  EXPECT_EQ(final_at, (std::map<long long, int>{{40, 1}, {80, 1}}));
  for (long long due : {20, 40, 60}) EXPECT_EQ(periodic_at[due], 1) << "round due at " << due;
  const auto eval_final = LinesStartingWith(Log("actor-eval-0.log"), "{\"event\":\"final\"");
  ASSERT_EQ(eval_final.size(), 1u);
  EXPECT_GE(JsonInt(eval_final[0], "episodes_reported").value_or(0), 5 * 3 + 10 * 2);
}

TEST_F(LaunchTest, ActorKilledWithSigkillIsRestartedWithCurrentWeightsAndTheRunCompletes) {
  ChildProcess launch(LaunchArgs({"total_training_episodes=400", "schedule.event[0].at_episode=200"}));
  ASSERT_TRUE(launch.running());
  const std::optional<pid_t> pid = WaitForPid("actor-train-1.log", "joined", 1, seconds(60));
  ASSERT_TRUE(pid.has_value());
  ASSERT_TRUE(WaitForEpisodes(60, seconds(120)));
  ASSERT_EQ(kill(*pid, SIGKILL), 0);
  const std::string final_line = launch.WaitForLine("{\"event\":\"final\"", seconds(240));
  ASSERT_FALSE(final_line.empty());
  EXPECT_EQ(launch.Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] %s\n", final_line.c_str());
  EXPECT_EQ(JsonBool(final_line, "completed"), true);
  EXPECT_EQ(JsonInt(final_line, "actor_restarts"), 1);

  // The restarted actor joined the same run and acted with the learner's current weights, not from scratch.
  const auto joined = LinesStartingWith(Log("actor-train-1.log"), "{\"event\":\"joined\"");
  ASSERT_EQ(joined.size(), 2u);
  EXPECT_EQ(JsonString(joined[0], "run_id"), JsonString(joined[1], "run_id"));
  const auto finals = LinesStartingWith(Log("actor-train-1.log"), "{\"event\":\"final\"");
  ASSERT_EQ(finals.size(), 1u);  // the killed one printed none
  EXPECT_GT(JsonInt(finals[0], "weights_applied").value_or(0), 0);
  EXPECT_GT(JsonInt(finals[0], "env_steps").value_or(0), 0);
  const auto learner_final = LinesStartingWith(Log("learner.stderr.log"), "{\"event\":\"final\"");
  ASSERT_EQ(learner_final.size(), 1u);
  EXPECT_EQ(JsonInt(learner_final[0], "rejected_total"), 0);
  bool restart_logged = false;
  for (const std::string& line : LinesStartingWith(run_dir_ / "learner.log", "")) {
    restart_logged |= line.find("actor 1 restarted") != std::string::npos;
  }
  EXPECT_TRUE(restart_logged);
  const Csv train = ReadCsv(run_dir_ / "train.csv");
  ExpectEpisodesNumberedWithoutGaps(train);
  EXPECT_GE(train.rows.size(), 400u);
}

// Issue 30: the eval actor SIGKILLed mid-run. Its round used to be issued again with later weights and the
// rounds due meanwhile vanished from eval.csv. Now every periodic round due is in eval.csv or in eval_missed.csv
// with its reason, no periodic round measures weights from after the episode it is filed under, and both final
// tests ran.
TEST_F(LaunchTest, EvalActorKilledWithSigkillLosesNoRoundSilentlyAndNoRoundMeasuresLaterWeights) {
  ChildProcess launch(LaunchArgs({"total_training_episodes=400", "schedule.event[0].at_episode=200"}));
  ASSERT_TRUE(launch.running());
  const std::optional<pid_t> pid = WaitForPid("actor-eval-0.log", "joined", 1, seconds(60));
  ASSERT_TRUE(pid.has_value());
  ASSERT_TRUE(WaitForEpisodes(50, seconds(120)));
  ASSERT_EQ(kill(*pid, SIGKILL), 0);
  const std::string final_line = launch.WaitForLine("{\"event\":\"final\"", seconds(300));
  ASSERT_FALSE(final_line.empty());
  EXPECT_EQ(launch.Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] %s\n", final_line.c_str());
  EXPECT_EQ(JsonBool(final_line, "completed"), true);
  EXPECT_EQ(JsonInt(final_line, "actor_restarts"), 1);
  EXPECT_EQ(LinesStartingWith(Log("actor-eval-0.log"), "{\"event\":\"joined\"").size(), 2u);
  const auto learner_final = LinesStartingWith(Log("learner.stderr.log"), "{\"event\":\"final\"");
  ASSERT_EQ(learner_final.size(), 1u);
  std::printf("[ MEASURED ] learner: %s\n", learner_final[0].c_str());

  const Csv eval = ReadCsv(run_dir_ / "eval.csv");
  ASSERT_GE(eval.Column("weights_episode"), 0);
  std::map<long long, int> periodic_at, final_at;
  for (size_t i = 0; i < eval.rows.size(); ++i) {
    const long long due = eval.Int(i, "global_episode");
    const bool final_test = eval.Int(i, "final_test") != 0;
    (final_test ? final_at : periodic_at)[due]++;
    // A periodic round measures the policy of the episode it is filed under (pinned when it fell due).
    if (!final_test) EXPECT_LE(eval.Int(i, "weights_episode"), due) << "round " << eval.Int(i, "round");
  }
  EXPECT_EQ(final_at, (std::map<long long, int>{{200, 1}, {400, 1}}));
  std::map<long long, int> missed_at;
  const Csv missed = ReadCsv(run_dir_ / "eval_missed.csv");  // absent (no rows) when none was missed
  for (size_t i = 0; i < missed.rows.size(); ++i) {
    missed_at[missed.Int(i, "global_episode")]++;
    EXPECT_GT(missed.rows[i].at(size_t(missed.Column("reason"))).size(), 10u);
  }
  // Rounds fall due every 20 episodes; the one at 400 is the end's final test.
  for (long long due = 20; due < 400; due += 20) {
    EXPECT_EQ(periodic_at[due] + missed_at[due], 1) << "the round due at episode " << due;
  }
  EXPECT_EQ(JsonInt(learner_final[0], "eval_rounds_missed"), (long long)missed.rows.size());
}

// Issue 30: when the disk filled mid-run the learner went on past a failed checkpoint, died at the end, and the
// launcher spent minutes restarting it before it said "the learner did not start". Now the run stops at once and
// says that the disk is full; once space is freed, --resume completes the run with every episode in train.csv.
// The run directory is a 2 MiB tmpfs in a mount namespace of the test's own (unshare); the folder is copied out
// after rqf-launch exits, as an operator would move it to a disk with room.
TEST_F(LaunchTest, AFullDiskStopsTheRunAtOnceSayingSoAndAResumeWithRoomCompletesIt) {
  const std::filesystem::path mount_point = run_dir_.string() + "_tmpfs";
  std::filesystem::create_directories(mount_point);
  const std::filesystem::path inside = mount_point / "run";
  std::vector<std::string> launch = LaunchArgs({});
  for (size_t i = 0; i + 1 < launch.size(); ++i) {
    if (launch[i] == "--run-dir") launch[i + 1] = inside.string();
  }
  // Where no mount namespace with a tmpfs can be made (no user namespaces, no privilege), there is nothing to test.
  const std::string probe = "/usr/bin/unshare --mount --map-root-user -- /bin/sh -c \"mount -t tmpfs -o size=1m tmpfs '" +
                            mount_point.string() + "'\" >/dev/null 2>&1";
  if (std::system(probe.c_str()) != 0) {
    std::filesystem::remove(mount_point);
    GTEST_SKIP() << "no mount namespace with a tmpfs here: " << probe;
  }
  std::string command = "mount -t tmpfs -o size=2m tmpfs '" + mount_point.string() + "' || exit 77;";
  for (const std::string& a : launch) command += " '" + a + "'";
  command += "; rc=$?; cp -a '" + inside.string() + "' '" + run_dir_.string() + "'; exit $rc";
  const auto start = Clock::now();
  ChildProcess full({"/usr/bin/unshare", "--mount", "--map-root-user", "--", "/bin/sh", "-c", command});
  const std::string final_line = full.WaitForLine("{\"event\":\"final\"", seconds(180));
  const int code = full.Wait(seconds(60));
  std::filesystem::remove(mount_point);
  ASSERT_NE(code, 77) << "the tmpfs could not be mounted although the probe could";
  ASSERT_FALSE(final_line.empty()) << full.output();
  std::printf("[ MEASURED ] %s\n", final_line.c_str());
  EXPECT_EQ(code, 1) << "a runtime failure";
  EXPECT_EQ(JsonBool(final_line, "disk_full"), true);
  EXPECT_EQ(JsonBool(final_line, "completed"), false);
  EXPECT_EQ(JsonInt(final_line, "learner_restarts"), 0) << "a full disk is not cured by a restart";
  EXPECT_LT(Clock::now() - start, seconds(120));
  const auto learner_final = LinesStartingWith(Log("learner.stderr.log"), "{\"event\":\"final\"");
  if (!learner_final.empty()) EXPECT_EQ(JsonBool(learner_final[0], "disk_full"), true);

  // Room again (the copy on the test's disk): the resume completes the run.
  ChildProcess resume(LaunchArgs({}, /*resume=*/true));
  const std::string resumed = resume.WaitForLine("{\"event\":\"final\"", seconds(180));
  ASSERT_FALSE(resumed.empty());
  EXPECT_EQ(resume.Wait(seconds(30)), 0);
  EXPECT_EQ(JsonBool(resumed, "completed"), true) << resumed;
  const Csv train = ReadCsv(run_dir_ / "train.csv");
  ExpectEpisodesNumberedWithoutGaps(train);
  EXPECT_GE(train.rows.size(), 80u);
}

TEST_F(LaunchTest, LearnerKilledWithSigkillResumesFromItsCheckpointAndTheActorsFollowWithoutRestart) {
  ChildProcess launch(LaunchArgs({"total_training_episodes=400", "schedule.event[0].at_episode=200"}));
  ASSERT_TRUE(launch.running());
  const std::optional<pid_t> learner = WaitForPid("learner.stderr.log", "ready", 1, seconds(60));
  ASSERT_TRUE(learner.has_value());
  ASSERT_TRUE(WaitForEpisodes(120, seconds(120)));
  const std::string run_id = JsonString(LinesStartingWith(Log("learner.stderr.log"), "{\"event\":\"ready\"")[0],
                                        "run_id");
  ASSERT_EQ(kill(*learner, SIGKILL), 0);
  const std::string final_line = launch.WaitForLine("{\"event\":\"final\"", seconds(240));
  ASSERT_FALSE(final_line.empty());
  EXPECT_EQ(launch.Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] %s\n", final_line.c_str());
  EXPECT_EQ(JsonBool(final_line, "completed"), true);
  EXPECT_EQ(JsonInt(final_line, "learner_restarts"), 1);
  EXPECT_EQ(JsonInt(final_line, "actor_restarts"), 0);
  EXPECT_EQ(JsonString(final_line, "run_id"), run_id);

  // The same actor processes followed the resumed learner to the end.
  for (const std::string name : {"actor-train-0.log", "actor-train-1.log", "actor-eval-0.log"}) {
    const auto finals = LinesStartingWith(Log(name), "{\"event\":\"final\"");
    ASSERT_EQ(finals.size(), 1u) << name;
    EXPECT_EQ(JsonInt(finals[0], "learners_seen"), 2) << name;
    EXPECT_EQ(JsonBool(finals[0], "stopped_by_request"), false) << name;
  }
  // The resumed learner: same run id, counters from its checkpoint, weights versions continued.
  const auto readies = LinesStartingWith(Log("learner.stderr.log"), "{\"event\":\"ready\"");
  ASSERT_EQ(readies.size(), 2u);
  EXPECT_EQ(JsonString(readies[1], "run_id"), run_id);
  const auto learner_final = LinesStartingWith(Log("learner.stderr.log"), "{\"event\":\"final\"");
  ASSERT_EQ(learner_final.size(), 1u);  // only the resumed one ended normally
  EXPECT_EQ(JsonBool(learner_final[0], "done"), true);
  EXPECT_EQ(JsonInt(learner_final[0], "rejected_total"), 0);
  bool resumed_logged = false;
  for (const std::string& line : LinesStartingWith(run_dir_ / "learner.log", "")) {
    resumed_logged |= line.find("resumed at") != std::string::npos;
  }
  EXPECT_TRUE(resumed_logged);
  const Csv train = ReadCsv(run_dir_ / "train.csv");
  ExpectEpisodesNumberedWithoutGaps(train);
  EXPECT_GE(train.rows.size(), 400u);
}

TEST_F(LaunchTest, InterruptStopsEverythingCleanlyAndResumeFinishesTheRun) {
  ChildProcess launch(LaunchArgs({"total_training_episodes=400", "schedule.event[0].at_episode=200"}));
  ASSERT_TRUE(launch.running());
  ASSERT_TRUE(WaitForEpisodes(60, seconds(120)));
  ASSERT_EQ(kill(launch.pid(), SIGINT), 0);
  const std::string stopped = launch.WaitForLine("{\"event\":\"final\"", seconds(60));
  ASSERT_FALSE(stopped.empty());
  EXPECT_EQ(launch.Wait(seconds(30)), 0);
  EXPECT_EQ(JsonBool(stopped, "stopped_by_request"), true);
  EXPECT_EQ(JsonBool(stopped, "completed"), false);
  // Nothing left running: every process of the run printed its final line.
  EXPECT_EQ(LinesStartingWith(Log("learner.stderr.log"), "{\"event\":\"final\"").size(), 1u);
  for (const std::string name : {"actor-train-0.log", "actor-train-1.log", "actor-eval-0.log"}) {
    EXPECT_EQ(LinesStartingWith(Log(name), "{\"event\":\"final\"").size(), 1u) << name;
  }
  const size_t episodes_at_stop = ReadCsv(run_dir_ / "train.csv").rows.size();

  ChildProcess resumed(LaunchArgs({}, /*resume=*/true));
  const std::string final_line = resumed.WaitForLine("{\"event\":\"final\"", seconds(240));
  ASSERT_FALSE(final_line.empty());
  EXPECT_EQ(resumed.Wait(seconds(30)), 0);
  EXPECT_EQ(JsonBool(final_line, "completed"), true);
  EXPECT_EQ(JsonString(final_line, "run_id"), JsonString(stopped, "run_id"));
  const Csv train = ReadCsv(run_dir_ / "train.csv");
  ExpectEpisodesNumberedWithoutGaps(train);
  EXPECT_GE(train.rows.size(), 400u);
  EXPECT_GE(train.rows.size(), episodes_at_stop);

  // A resume of the complete run says so and touches nothing: no actor starts, no checkpoint is rewritten.
  ASSERT_TRUE(std::filesystem::exists(run_dir_ / "complete.json"));
  std::map<std::string, std::filesystem::file_time_type> written;
  for (const auto& entry : std::filesystem::directory_iterator(run_dir_ / "checkpoints")) {
    written[entry.path().filename().string()] = entry.last_write_time();
  }
  const auto train_written = std::filesystem::last_write_time(run_dir_ / "train.csv");
  ChildProcess again(LaunchArgs({}, /*resume=*/true));
  const std::string already = again.WaitForLine("{\"event\":\"final\"", seconds(30));
  EXPECT_EQ(again.Wait(seconds(30)), 0);
  EXPECT_EQ(JsonBool(already, "already_complete"), true) << already;
  std::map<std::string, std::filesystem::file_time_type> after;
  for (const auto& entry : std::filesystem::directory_iterator(run_dir_ / "checkpoints")) {
    after[entry.path().filename().string()] = entry.last_write_time();
  }
  EXPECT_EQ(after, written);
  EXPECT_EQ(std::filesystem::last_write_time(run_dir_ / "train.csv"), train_written);
}

TEST_F(LaunchTest, MalformedConfigsExitWithTwoAndNameTheField) {
  const std::filesystem::path bad = std::filesystem::temp_directory_path() /
                                    ("rqf_launch_test_bad_" + std::to_string(getpid()) + ".textproto");
  {
    std::ofstream out(bad);
    out << "run { name: \"x\" }\nlearner {\n  batch_size: -3\n}\n";
  }
  for (const std::string& binary : {std::string(RQF_LAUNCH_BINARY), std::string(RQF_ACTOR_BINARY)}) {
    const std::string command = binary + " --config " + bad.string() + " > /dev/null 2> " + bad.string() + ".err";
    const int status = std::system(command.c_str());
    ASSERT_TRUE(WIFEXITED(status)) << binary;
    EXPECT_EQ(WEXITSTATUS(status), 2) << binary;
    std::ifstream err(bad.string() + ".err");
    const std::string text((std::istreambuf_iterator<char>(err)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("batch_size"), std::string::npos) << binary << ": " << text;
    EXPECT_NE(text.find(":3"), std::string::npos) << binary << " names no line: " << text;
  }
  const int usage = std::system((std::string(RQF_LAUNCH_BINARY) + " --no-such-flag > /dev/null 2>&1").c_str());
  ASSERT_TRUE(WIFEXITED(usage));
  EXPECT_EQ(WEXITSTATUS(usage), 2);
  const int help = std::system((std::string(RQF_ACTOR_BINARY) + " --help > /dev/null 2>&1").c_str());
  ASSERT_TRUE(WIFEXITED(help));
  EXPECT_EQ(WEXITSTATUS(help), 0);
  std::filesystem::remove(bad);
  std::filesystem::remove(bad.string() + ".err");
}

}  // namespace
}  // namespace rqf
