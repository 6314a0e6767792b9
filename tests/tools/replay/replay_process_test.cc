// rqf-replay as a real process. Offline, it prints the weights hash that the in-process replay gives. Into
// DDS, what it publishes is recorded by a real rqf-record exactly as the original recording holds it
// (identical samples), at the recorded pace when asked, and under the learner's run id with --retarget-run.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/config/config_hash.h"
#include "common/config/config_loader.h"
#include "common/transport/participant.h"
#include "common/transport/writer.h"
#include "idl/command.h"
#include "idl/control.h"
#include "idl/episode_report.h"
#include "tests/integration/child_process.h"
#include "tests/integration/json_fields.h"
#include "tests/tools/replay/replay_fixture.h"
#include "tools/record/recording_convert.h"
#include "tools/record/recording_reader.h"
#include "tools/replay/offline_replay.h"
#include "learner/weights_hash.h"

#ifndef RQF_RECORD_BINARY
#error "RQF_RECORD_BINARY must name the rqf-record executable"
#endif
#ifndef RQF_REPLAY_BINARY
#error "RQF_REPLAY_BINARY must name the rqf-replay executable"
#endif
#ifndef RQF_LEARNER_BINARY
#error "RQF_LEARNER_BINARY must name the rqf-learner executable"
#endif

namespace rqf {
namespace {

using json_fields::JsonBool;
using json_fields::JsonNumber;
using json_fields::JsonString;

using std::chrono::seconds;
using transport::testing::ChildProcess;

// The transitions and episode records of a recording (controls left out), and its receive-time span.
// DDS keeps the order within a topic, not across topics, so each topic's samples are kept apart.
struct Samples {
  std::vector<recording::Record> records;
  std::vector<std::string> transitions;  // serialised recording::TransitionBatch, in order
  std::vector<std::string> episodes;     // serialised recording::EpisodeReport, in order
  int64_t span_ns = 0;
  Status status;
};

Samples ReadSamples(const std::filesystem::path& path) {
  Samples out;
  auto reader = RecordingReader::Open(path);
  if (!reader.ok()) {
    out.status = reader.status();
    return out;
  }
  recording::Record record;
  int64_t first = -1;
  for (int guard = 0; guard < 100000; ++guard) {
    const StatusOr<bool> next = (*reader)->Next(&record);
    if (!next.ok()) {
      out.status = next.status();
      return out;
    }
    if (!*next) break;
    if (record.has_control()) continue;
    if (first < 0) first = record.receive_time_ns();
    out.span_ns = record.receive_time_ns() - first;
    out.records.push_back(record);
    if (record.has_transitions()) out.transitions.push_back(record.transitions().SerializeAsString());
    if (record.has_episode()) out.episodes.push_back(record.episode().SerializeAsString());
  }
  return out;
}

class ReplayProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = std::filesystem::temp_directory_path() /
           ("rqf_replay_process_" + std::to_string(getpid()) + "_" + name);
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    domain_ = std::to_string(10 + int(getpid() % 200));
    prefix_ = "rqfreplaytest_" + std::to_string(getpid()) + "_" + name + "/";
    original_ = dir_ / "original.rqfrec";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::vector<std::string> DdsArgs() const {
    return {"--dds-domain", domain_, "--dds-prefix", prefix_, "--dds-profile", "local"};
  }

  // Starts rqf-record on this test's topics, recording run `run_id` into `out`.
  std::unique_ptr<ChildProcess> StartRecorder(const std::filesystem::path& out,
                                              const std::string& run_id) const {
    std::vector<std::string> args = {
        RQF_RECORD_BINARY, "--config", testing::SmokeConfigPath(), "--run-id", run_id, "--out", out.string()};
    for (const std::string& a : DdsArgs()) args.push_back(a);
    auto recorder = std::make_unique<ChildProcess>(args);
    EXPECT_FALSE(recorder->WaitForLine("{\"event\":\"ready\"", seconds(30)).empty()) << recorder->output();
    return recorder;
  }

  // Runs rqf-replay into DDS with `extra` flags; returns its final line.
  std::string ReplayIntoDds(const std::vector<std::string>& extra) const {
    std::vector<std::string> args = {RQF_REPLAY_BINARY, "--in", original_.string(), "--mode", "dds"};
    for (const std::string& a : DdsArgs()) args.push_back(a);
    args.insert(args.end(), extra.begin(), extra.end());
    ChildProcess replay(args);
    const std::string final_line = replay.WaitForLine("{\"event\":\"final\"", seconds(120));
    EXPECT_EQ(replay.Wait(seconds(30)), 0) << replay.output();
    return final_line;
  }

  void ExpectLockstepLearnerMatchesOffline(OfflineReplayResult* offline_result);

  static void StopRecorder(ChildProcess* recorder) {
    ASSERT_EQ(kill(recorder->pid(), SIGINT), 0);
    EXPECT_EQ(recorder->Wait(seconds(30)), 0);
  }

  std::filesystem::path dir_;
  std::string domain_;
  std::string prefix_;
  std::filesystem::path original_;
};

TEST_F(ReplayProcessTest, OfflineModePrintsTheWeightsHashOfTheInProcessReplay) {
  testing::WriteSmallRunRecording(original_, testing::SmallRunRecords(/*episodes_per_actor=*/12));
  ChildProcess replay({RQF_REPLAY_BINARY, "--in", original_.string(), "--mode", "offline"});
  const std::string final_line = replay.WaitForLine("{\"event\":\"final\"", seconds(120));
  ASSERT_FALSE(final_line.empty()) << replay.output();
  EXPECT_EQ(replay.Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] %s\n", final_line.c_str());

  auto reader = RecordingReader::Open(original_);
  ASSERT_TRUE(reader.ok());
  LearnerEngineOptions options;
  options.run_id = testing::kReplayRunId;
  auto engine = LearnerEngine::Create(testing::SmallRunConfig(), options);
  ASSERT_TRUE(engine.ok());
  const auto in_process = ReplayOffline(reader->get(), engine->get());
  ASSERT_TRUE(in_process.ok()) << in_process.status().ToString();
  EXPECT_EQ(JsonString(final_line, "weights_hash"), ConfigHashHex(in_process->weights_hash));
  EXPECT_EQ(JsonNumber(final_line, "updates").value_or(-1), double((*engine)->Stats().updates));
}

TEST_F(ReplayProcessTest, DdsModeRepublishesSamplesThatRecordIdentically) {
  testing::WriteSmallRunRecording(original_, testing::SmallRunRecords(/*episodes_per_actor=*/6));
  const auto copy = dir_ / "copy.rqfrec";
  auto recorder = StartRecorder(copy, testing::kReplayRunId);
  const std::string final_line = ReplayIntoDds({"--pace", "fast"});
  std::printf("[ MEASURED ] %s\n", final_line.c_str());
  StopRecorder(recorder.get());

  const Samples original = ReadSamples(original_);
  const Samples copied = ReadSamples(copy);
  ASSERT_TRUE(original.status.ok() && copied.status.ok()) << copied.status.ToString();
  ASSERT_EQ(copied.transitions.size(), original.transitions.size());
  for (size_t i = 0; i < original.transitions.size(); ++i)
    EXPECT_EQ(copied.transitions[i], original.transitions[i]) << "transition batch " << i;
  ASSERT_EQ(copied.episodes.size(), original.episodes.size());
  for (size_t i = 0; i < original.episodes.size(); ++i)
    EXPECT_EQ(copied.episodes[i], original.episodes[i]) << "episode " << i;
}

TEST_F(ReplayProcessTest, OriginalPaceKeepsTheRecordedGaps) {
  constexpr int64_t kSpanNs = 600'000'000;
  testing::WriteSmallRunRecording(original_, testing::SmallRunRecords(/*episodes_per_actor=*/3, kSpanNs));
  const Samples original = ReadSamples(original_);
  const auto copy = dir_ / "copy.rqfrec";
  auto recorder = StartRecorder(copy, testing::kReplayRunId);
  const std::string final_line = ReplayIntoDds({"--pace", "original"});
  StopRecorder(recorder.get());
  const Samples copied = ReadSamples(copy);
  ASSERT_TRUE(copied.status.ok()) << copied.status.ToString();
  ASSERT_EQ(copied.records.size(), original.records.size());
  std::printf("[ MEASURED ] recorded span of the samples %.3f s, re-recorded span %.3f s; %s\n",
              double(original.span_ns) / 1e9, double(copied.span_ns) / 1e9, final_line.c_str());
  EXPECT_GE(JsonNumber(final_line, "seconds").value_or(0), double(original.span_ns) / 1e9 - 0.01);
  EXPECT_GE(copied.span_ns, original.span_ns * 9 / 10);
}

TEST_F(ReplayProcessTest, RetargetRunReplaysTheRecordedRunAsTheLearnersRun) {
  testing::WriteSmallRunRecording(original_, testing::SmallRunRecords(/*episodes_per_actor=*/2));
  // The test plays a freshly started learner: its control state names a new run.
  transport::ParticipantOptions options;
  options.domain_id = std::stoi(domain_);
  options.topic_prefix = prefix_;
  options.profile = "local";
  std::unique_ptr<transport::Participant> participant;
  ASSERT_TRUE(transport::Participant::Create(options, &participant).ok());
  std::unique_ptr<transport::Writer<Control>> control_writer;
  ASSERT_TRUE(transport::Writer<Control>::Create(*participant, &control_writer).ok());
  Control control;
  control.run_id("fresh-learner-run");
  control.config_hash(ConfigHash(*LoadRunConfig(testing::SmokeConfigPath())));
  ASSERT_TRUE(control_writer->Write(control, seconds(5)).ok());

  const auto copy = dir_ / "copy.rqfrec";
  auto recorder = StartRecorder(copy, "fresh-learner-run");
  const std::string final_line = ReplayIntoDds({"--retarget-run"});
  EXPECT_EQ(JsonString(final_line, "run_id"), "fresh-learner-run");
  StopRecorder(recorder.get());

  const Samples original = ReadSamples(original_);
  const Samples copied = ReadSamples(copy);
  ASSERT_TRUE(copied.status.ok()) << copied.status.ToString();
  ASSERT_EQ(copied.transitions.size(), original.transitions.size());
  ASSERT_EQ(copied.episodes.size(), original.episodes.size());
  int foreign = 0;
  for (size_t i = 0; i < original.transitions.size(); ++i) {
    recording::TransitionBatch expected;
    ASSERT_TRUE(expected.ParseFromString(original.transitions[i]));
    if (expected.run_id() == testing::kReplayRunId) expected.set_run_id("fresh-learner-run");
    foreign += expected.run_id() == "another-run";
    EXPECT_EQ(copied.transitions[i], expected.SerializeAsString()) << "transition batch " << i;
  }
  for (size_t i = 0; i < original.episodes.size(); ++i) {
    recording::EpisodeReport expected;
    ASSERT_TRUE(expected.ParseFromString(original.episodes[i]));
    if (expected.run_id() == testing::kReplayRunId) expected.set_run_id("fresh-learner-run");
    EXPECT_EQ(copied.episodes[i], expected.SerializeAsString()) << "episode " << i;
  }
  EXPECT_EQ(foreign, 1);  // another run's sample stays another run's
}

// The learner process fed through DDS by rqf-replay (lockstep mode, a fresh learner: --retarget-run) and
// the engine fed offline from the same file accept, reject and update alike, and end with the same weights
// (read back from the checkpoint the learner writes when it is stopped).
// The small run's records with an operator's command in the middle: the graph becomes PAPER_AFTER(1) after the
// 6th episode report (the schedule's own switch comes at episode 12), and the command is there twice, as rqf-ctl
// sends it again when a reply is slow.
std::vector<recording::Record> RecordsWithAGraphCommand() {
  std::vector<recording::Record> records = testing::SmallRunRecords(/*episodes_per_actor=*/12);
  OperatorCommand command;
  command.run_id(testing::kReplayRunId);
  command.command_id("replay-test-graph");
  command.operator_name("tester@host");
  command.kind(kCommandGraph);
  command.agent(1);
  command.graph_preset(kGraphPresetPaperAfter);
  recording::Record record;
  *record.mutable_command() = ToRecording(command);
  int episodes = 0;
  for (size_t i = 0; i < records.size(); ++i) {
    if (records[i].has_episode() && ++episodes == 6) {
      record.set_receive_time_ns(records[i].receive_time_ns());
      records.insert(records.begin() + long(i) + 1, {record, record});
      break;
    }
  }
  return records;
}

// The offline replay of the recording at `path` into a fresh engine of the small run, kept in *engine.
StatusOr<OfflineReplayResult> ReplaySmallRunOffline(const std::filesystem::path& path,
                                                    std::unique_ptr<LearnerEngine>* engine) {
  LearnerEngineOptions options;
  options.run_id = testing::kReplayRunId;
  RQF_ASSIGN_OR_RETURN(*engine, LearnerEngine::Create(testing::SmallRunConfig(), options));
  RQF_ASSIGN_OR_RETURN(std::unique_ptr<RecordingReader> reader, RecordingReader::Open(path));
  return ReplayOffline(reader.get(), engine->get());
}

// Replays the recording at original_ offline and, into a real rqf-learner over DDS, in lockstep; the learner must
// end with the offline replay's updates, env steps and weights (its final line and its final checkpoint).
void ReplayProcessTest::ExpectLockstepLearnerMatchesOffline(OfflineReplayResult* offline_result) {
  std::unique_ptr<LearnerEngine> offline_engine;
  const auto offline = ReplaySmallRunOffline(original_, &offline_engine);
  ASSERT_TRUE(offline.ok()) << offline.status().ToString();
  *offline_result = *offline;

  const auto run_dir = dir_ / "learner_run";
  std::vector<std::string> learner_args = {
      RQF_LEARNER_BINARY, "--config", testing::SmokeConfigPath(), "--run-dir", run_dir.string(),
      "--log-period-ms",  "1000"};
  for (const std::string& o : testing::SmallRunOverrides()) {
    learner_args.push_back("--set");
    learner_args.push_back(o);
  }
  for (const std::string& a : DdsArgs()) learner_args.push_back(a);
  ChildProcess learner(learner_args);
  const std::string ready = learner.WaitForLine("{\"event\":\"ready\"", seconds(30));
  ASSERT_FALSE(ready.empty()) << learner.output();
  const std::string run_id = JsonString(ready, "run_id");

  // Lockstep: the learner sees the file's order across the two topics (the schedule's graph switch at
  // episode 12 falls between transition batches), so that it does what the offline replay does.
  const std::string replayed = ReplayIntoDds({"--retarget-run", "--pace", "lockstep"});
  EXPECT_EQ(JsonString(replayed, "run_id"), run_id);
  // The small run's records hold no eval episodes: the end-of-phase test at episode 12 waits, and the replay says so.
  EXPECT_EQ(JsonBool(replayed, "learner_done"), false) << replayed;
  // Acknowledged samples are in the learner's readers; it ingests them within milliseconds.
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ASSERT_EQ(kill(learner.pid(), SIGINT), 0);
  const std::string final_line = learner.WaitForLine("{\"event\":\"final\"", seconds(60));
  ASSERT_FALSE(final_line.empty()) << learner.output();
  EXPECT_EQ(learner.Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] offline: %lld updates, weights hash %016llx; learner final line: %s\n",
              (long long)offline->updates, (unsigned long long)offline->weights_hash, final_line.c_str());
  EXPECT_EQ(JsonNumber(final_line, "updates").value_or(-1), double(offline->updates));
  EXPECT_EQ(JsonNumber(final_line, "env_steps").value_or(-1), double(offline_engine->Stats().env_steps));
  EXPECT_EQ(JsonNumber(final_line, "rejected_total").value_or(-1), double(offline->batches_rejected));
  char offline_hash[17];
  std::snprintf(offline_hash, sizeof(offline_hash), "%016llx", (unsigned long long)offline->weights_hash);
  EXPECT_EQ(JsonString(final_line, "weights_hash"), offline_hash) << "the learner's own final line";

  LearnerEngineOptions restored_options;
  restored_options.run_id = run_id;
  restored_options.run_dir = run_dir;
  auto restored = LearnerEngine::Create(testing::SmallRunConfig(), restored_options);
  ASSERT_TRUE(restored.ok()) << restored.status().ToString();
  const Status status = (*restored)->RestoreLatest();
  ASSERT_TRUE(status.ok()) << status.ToString();
  EXPECT_EQ((*restored)->Stats().updates, offline->updates);
  EXPECT_EQ(WeightsHash((*restored)->CurrentWeights()), offline->weights_hash);
}

// The small run's records with its evaluation rounds answered, as a recording of a whole lockstep run holds them:
// wherever an engine fed the records so far has a round active, the round's episodes follow (an eval actor's
// reports with the round id and the pinned version).
std::vector<recording::Record> RecordsWithTheirEvalRounds(const std::filesystem::path& scratch) {
  const std::vector<recording::Record> training = testing::SmallRunRecords(/*episodes_per_actor=*/12);
  std::vector<recording::Record> records;
  uint64_t answered = 0;
  for (size_t next = 0; next <= training.size();) {
    std::filesystem::remove(scratch);
    testing::WriteSmallRunRecording(scratch, records);
    std::unique_ptr<LearnerEngine> engine;
    EXPECT_TRUE(ReplaySmallRunOffline(scratch, &engine).ok());
    const EvalRequest round = engine->ControlState().eval_request();
    if (round.round_id() > answered) {
      for (uint32_t e = 0; e < round.episodes(); ++e) {
        EpisodeReport report;
        report.run_id(testing::kReplayRunId);
        report.actor_id(2);
        report.role(kRoleEval);
        report.policy_version(round.pinned_version());
        report.eval_round_id(round.round_id());
        report.global_episode(-1);
        report.episode_return(1.0f + float(e));
        report.length(20);
        recording::Record record;
        *record.mutable_episode() = ToRecording(report);
        records.push_back(record);
      }
      answered = round.round_id();
      continue;  // a queued round may be next
    }
    if (next == training.size()) break;
    records.push_back(training[next++]);
  }
  for (size_t i = 0; i < records.size(); ++i) records[i].set_receive_time_ns(int64_t(i) * 1000000);
  return records;
}

// Issue 30: a learner fed by rqf-replay --pace lockstep never ended. Fed a recording that holds the run's
// evaluation rounds, it ends by itself when the recording ends, as the offline replay does.
TEST_F(ReplayProcessTest, ALearnerFedAWholeRunInLockstepEndsByItselfWhenTheRecordingEnds) {
  const std::vector<recording::Record> records = RecordsWithTheirEvalRounds(dir_ / "scratch.rqfrec");
  testing::WriteSmallRunRecording(original_, records);
  std::unique_ptr<LearnerEngine> offline_engine;
  const auto offline = ReplaySmallRunOffline(original_, &offline_engine);
  ASSERT_TRUE(offline.ok()) << offline.status().ToString();
  ASSERT_TRUE(offline_engine->done()) << "the records hold every round the run has";
  const LearnerStats offline_stats = offline_engine->Stats();
  ASSERT_EQ(offline_stats.final_tests_done, 2);

  std::vector<std::string> learner_args = {RQF_LEARNER_BINARY, "--config", testing::SmokeConfigPath(), "--run-dir",
                                           (dir_ / "learner_run").string()};
  for (const std::string& o : testing::SmallRunOverrides()) {
    learner_args.push_back("--set");
    learner_args.push_back(o);
  }
  for (const std::string& a : DdsArgs()) learner_args.push_back(a);
  ChildProcess learner(learner_args);
  ASSERT_FALSE(learner.WaitForLine("{\"event\":\"ready\"", seconds(30)).empty()) << learner.output();
  const std::string replayed = ReplayIntoDds({"--retarget-run", "--pace", "lockstep"});
  EXPECT_EQ(JsonBool(replayed, "learner_done"), true) << replayed;
  const std::string final_line = learner.WaitForLine("{\"event\":\"final\"", seconds(30));
  ASSERT_FALSE(final_line.empty()) << "the learner did not end by itself: " << learner.output();
  EXPECT_EQ(learner.Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] learner: %s\n", final_line.c_str());
  EXPECT_EQ(JsonBool(final_line, "done"), true);
  EXPECT_EQ(JsonBool(final_line, "stopped_by_request"), false);
  EXPECT_EQ(JsonNumber(final_line, "eval_rounds_done").value_or(-1), double(offline_stats.eval_rounds_done));
  EXPECT_EQ(JsonNumber(final_line, "final_tests_done").value_or(-1), double(offline_stats.final_tests_done));
  EXPECT_EQ(JsonNumber(final_line, "updates").value_or(-1), double(offline->updates));
}

TEST_F(ReplayProcessTest, LearnerFedThroughDdsEndsWithTheWeightsOfTheOfflineReplay) {
  testing::WriteSmallRunRecording(original_, testing::SmallRunRecords(/*episodes_per_actor=*/12));
  OfflineReplayResult offline;
  ExpectLockstepLearnerMatchesOffline(&offline);
}

TEST_F(ReplayProcessTest, ALearnerFedARecordedCommandInLockstepEndsWithTheWeightsOfTheOfflineReplay) {
  testing::WriteSmallRunRecording(original_, testing::SmallRunRecords(/*episodes_per_actor=*/12));
  std::unique_ptr<LearnerEngine> engine;
  const auto without = ReplaySmallRunOffline(original_, &engine);
  ASSERT_TRUE(without.ok()) << without.status().ToString();
  std::filesystem::remove(original_);
  testing::WriteSmallRunRecording(original_, RecordsWithAGraphCommand());
  OfflineReplayResult with;
  ExpectLockstepLearnerMatchesOffline(&with);
  EXPECT_EQ(with.commands, 2);
  EXPECT_EQ(with.commands_applied, 1) << "the repeat is a duplicate";
  EXPECT_NE(with.weights_hash, without->weights_hash) << "the command changed the updates between episodes 6 and 12";
}

TEST_F(ReplayProcessTest, MissingForeignAndCorruptFilesGiveTheirExitCodes) {
  {
    ChildProcess replay({RQF_REPLAY_BINARY, "--in", (dir_ / "absent.rqfrec").string()});
    EXPECT_EQ(replay.Wait(seconds(30)), 2);
  }
  {
    const auto foreign = dir_ / "foreign.rqfrec";
    std::ofstream(foreign) << "not a recording\n";
    ChildProcess replay({RQF_REPLAY_BINARY, "--in", foreign.string()});
    EXPECT_EQ(replay.Wait(seconds(30)), 2);
  }
  {
    testing::WriteSmallRunRecording(original_, testing::SmallRunRecords(/*episodes_per_actor=*/2));
    std::ifstream in(original_, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    bytes[bytes.size() - 40] ^= 0x01;
    const auto damaged = dir_ / "damaged.rqfrec";
    std::ofstream(damaged, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
    ChildProcess replay({RQF_REPLAY_BINARY, "--in", damaged.string()});
    EXPECT_EQ(replay.Wait(seconds(60)), 1);
  }
  {
    ChildProcess help({RQF_REPLAY_BINARY, "--help"});
    EXPECT_EQ(help.Wait(seconds(30)), 0);
  }
}

}  // namespace
}  // namespace rqf
