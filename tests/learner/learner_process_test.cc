// rqf-learner as a real process over real DDS (shared memory + loopback): this test binary starts the
// learner executable on a shrunken smoke config and plays its actors from its own participant, sending
// valid synthetic transitions within the insert credit of rqf/control and the episode reports (train and
// eval) the run needs to finish. Each test has its own run directory and topic prefix; the domain id
// comes from this process's id.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/config/config_hash.h"
#include "common/config/config_loader.h"
#include "common/rng.h"
#include "common/transport/heartbeat.h"
#include "common/transport/participant.h"
#include "common/transport/reader.h"
#include "common/transport/writer.h"
#include "idl/control.h"
#include "idl/episode_report.h"
#include "idl/params.h"
#include "idl/transition_batch.h"
#include "tests/integration/child_process.h"
#include "tests/integration/json_fields.h"

#ifndef RQF_LEARNER_BINARY
#error "RQF_LEARNER_BINARY must name the rqf-learner executable"
#endif
#ifndef RQF_SOURCE_DIR
#error "RQF_SOURCE_DIR must name the source tree"
#endif

namespace rqf {
namespace {

using json_fields::JsonInt;
using json_fields::JsonNumber;
using json_fields::JsonObject;
using json_fields::JsonString;

using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = std::chrono::steady_clock;
using transport::testing::ChildProcess;

constexpr int kEpisodeSteps = 20;
constexpr int kStepsPerBatch = 10;
constexpr int kTotalEpisodes = 24;
constexpr int kWarmup = 100;
constexpr int kStepsPerUpdate = 10;
constexpr uint32_t kEvalActorId = 100;

// The smoke config shrunk so that a run takes seconds: a 16-unit network, 20-step episodes, 24 episodes,
// the malfunction and graph switch at episode 12, an eval round every 8 episodes and final tests of 2.
std::vector<std::string> TinyOverrides() {
  return {"network.hidden_sizes=[16]",
          "action_maximizer.random_search.num_samples=16",
          "env.episode_steps=" + std::to_string(kEpisodeSteps),
          "actors.steps_per_batch=" + std::to_string(kStepsPerBatch),
          "learner.warmup_env_steps=" + std::to_string(kWarmup),
          "learner.env_steps_per_update=" + std::to_string(kStepsPerUpdate),
          "learner.batch_size=32",
          "learner.replay_capacity=4000",
          "learner.publish_every_updates=2",
          "learner.checkpoint_every_updates=10",
          "learner.rate_limiter_tolerance_env_steps=100",
          "exploration.epsilon_decay_episodes=12",
          "schedule.event[0].at_episode=12",
          "evaluation.every_episodes=8",
          "evaluation.episodes_per_round=2",
          "evaluation.final_test_episodes=2",
          "total_training_episodes=" + std::to_string(kTotalEpisodes)};
}

std::string SmokeConfigPath() { return std::string(RQF_SOURCE_DIR) + "/configs/smoke.textproto"; }

// Rows of a CSV file (header excluded), each split at commas.
std::vector<std::vector<std::string>> ReadCsv(const std::filesystem::path& path,
                                              std::vector<std::string>* header) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream stream(line);
    std::string cell;
    while (std::getline(stream, cell, ',')) cells.push_back(cell);
    if (first) {
      if (header) *header = cells;
      first = false;
    } else {
      rows.push_back(cells);
    }
  }
  return rows;
}
int Column(const std::vector<std::string>& header, const std::string& name) {
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == name) return int(i);
  }
  return -1;
}

// One valid batch of the Ant 4x2 (4 agents, 42 observations, 2 actions), synthetic values; the last step
// of an episode is truncated (time limit).
TransitionBatch MakeValidBatch(const std::string& run_id, uint64_t config_hash, uint32_t actor,
                               uint64_t sequence, uint64_t version, bool ends_episode, Rng& rng) {
  TransitionBatch batch;
  batch.run_id(run_id);
  batch.config_hash(config_hash);
  batch.actor_id(actor);
  batch.sequence_number(sequence);
  batch.policy_version(version);
  batch.num_agents(4);
  batch.obs_dim(42);
  batch.action_dim(2);
  batch.num_steps(kStepsPerBatch);
  for (int i = 0; i < kStepsPerBatch * 4 * 42; ++i) {
    batch.obs().push_back(float(rng.Uniform(-1, 1)));
    batch.next_obs().push_back(float(rng.Uniform(-1, 1)));
  }
  for (int i = 0; i < kStepsPerBatch * 4 * 2; ++i) batch.actions().push_back(float(rng.Uniform(-1, 1)));
  for (int t = 0; t < kStepsPerBatch; ++t) {
    batch.team_reward().push_back(float(rng.Uniform(-0.1, 0.1)));
    batch.terminal().push_back(false);
    batch.truncated().push_back(ends_episode && t == kStepsPerBatch - 1);
  }
  return batch;
}

EpisodeReport MakeReport(const std::string& run_id, uint32_t actor, uint8_t role, uint64_t version,
                         uint64_t round) {
  EpisodeReport report;
  report.run_id(run_id);
  report.actor_id(actor);
  report.role(role);
  report.policy_version(version);
  report.global_episode(-1);
  report.eval_round_id(round);
  report.episode_return(1.5f);
  report.length(kEpisodeSteps);
  report.reward_terms().stable(0.2f);
  report.reward_terms().forward(1.3f);
  if (role == kRoleEval) {
    for (int t = 0; t < kEpisodeSteps; ++t) {
      report.trajectory_xy().push_back(0.01f * float(t));
      report.trajectory_xy().push_back(0.0f);
    }
  }
  return report;
}

// The actors of the run, played by this test: two train actors (ids 0 and 1) that send while their
// cumulative sent env steps are below their credit, and an eval actor that answers each eval request. The
// train actors keep the credit as actor/actor_worker.cc does (learner/learner_engine.h, ControlState): each
// batch carries env_steps_before, each actor's heartbeat carries its count of env steps sent, and at a new
// learner the count is rebased to env_steps_received + env_steps_lost. Without the heartbeat, batches lost at
// the tail of the stream stay uncounted for good: the learner's control can reach the actors before its
// transitions reader has matched their writer, and what is written then never arrives (after a kill, once
// DDS forgot the dead reader, writes succeed with nobody to receive them); once such batches use up the
// warm-up credit the actors are throttled and the learner, having received nothing, grants no more (seen
// after a resume: sent 250, received 150, allowed 250 per actor for 120 s). The actors also wait for a
// matched reader before writing, which keeps that loss out of a run's first start.
class FakeActors {
 public:
  explicit FakeActors(const transport::ParticipantOptions& options) {
    EXPECT_TRUE(transport::Participant::Create(options, &participant_).ok());
    EXPECT_TRUE(transport::Writer<TransitionBatch>::Create(*participant_, &transitions_).ok());
    EXPECT_TRUE(transport::Writer<EpisodeReport>::Create(*participant_, &episodes_).ok());
    EXPECT_TRUE(transport::Reader<Control>::Create(*participant_, &control_reader_).ok());
    EXPECT_TRUE(transport::Reader<Params>::Create(*participant_, &params_reader_).ok());
    EXPECT_TRUE(HeartbeatWriter::Create(*participant_, &status_writer_).ok());
  }

  // Steps the actors until the control state says stop, `until` returns true, or `deadline`. Returns
  // true if it ended by stop or `until`.
  template <typename Until>
  bool Run(Clock::time_point deadline, Until until) {
    std::vector<Control> controls;
    std::vector<transport::SampleMeta> metas;
    std::vector<Params> params;
    while (Clock::now() < deadline) {
      if (control_reader_->Take(16, milliseconds(2), &controls, &metas).ok()) {
        if (!control_writer_.empty() && metas.back().writer_id != control_writer_)
          OnNewLearner(controls.back());
        control_writer_ = metas.back().writer_id;
        control_ = controls.back();
        last_control_at_ = Clock::now();
        ++controls_received_;
        if (control_->stop()) stop_seen_ = true;
      }
      if (params_reader_->Take(4, milliseconds(0), &params).ok()) {
        for (const Params& p : params) {
          versions_.push_back(p.version());
          params_run_ids_.insert(p.run_id());
          if (!p.agents().empty()) layer_sizes_ = p.agents()[0].layer_sizes();
        }
      }
      if (stop_seen_ || until()) return true;
      if (!control_ || versions_.empty()) continue;
      // A sample written while no reader is matched reaches no later reader (common/transport/writer.h):
      // the learner's control can arrive before its readers have matched these writers.
      if (transitions_->MatchedReaders() < 1 || episodes_->MatchedReaders() < 1) {
        std::this_thread::sleep_for(milliseconds(1));
        continue;
      }
      bool sent = ServeEval();
      for (uint32_t id : {0u, 1u}) sent |= StepTrainActor(id);
      MaybeSendHeartbeats();
      if (!sent) std::this_thread::sleep_for(milliseconds(1));
    }
    std::printf("%s\n", Describe().c_str());
    return false;
  }

  // The actors' view at a deadline: what the test needs to tell a stall of the credit from one of DDS.
  std::string Describe() const {
    std::ostringstream out;
    out << "[ FAKE ACTORS ] controls received " << controls_received_ << " (last "
        << (control_ ? std::chrono::duration_cast<milliseconds>(Clock::now() - last_control_at_).count() : -1)
        << " ms ago, writer " << control_writer_ << "), new learners seen " << new_learners_seen_
        << ", batches sent " << batches_sent_ << ", last version " << (versions_.empty() ? 0 : versions_.back());
    if (control_) {
      out << ", control: episodes " << control_->global_episodes() << ", rate limited " << control_->rate_limited()
          << ", eval round " << control_->eval_request().round_id();
      for (const InsertCredit& credit : control_->insert_credit()) {
        const auto it = actors_.find(credit.actor_id());
        out << "; actor " << credit.actor_id() << " sent " << (it == actors_.end() ? 0 : it->second.sent_steps)
            << " received " << credit.env_steps_received() << " lost " << credit.env_steps_lost() << " allowed "
            << credit.env_steps_allowed();
      }
    }
    return out.str();
  }

  int64_t env_steps_sent() const { return steps_sent_total_; }
  int64_t batches_sent() const { return batches_sent_; }
  int64_t train_episodes_sent() const { return train_episodes_sent_; }
  int64_t eval_episodes_sent() const { return eval_episodes_sent_; }
  int64_t eval_rounds_served() const { return int64_t(rounds_served_.size()); }
  int64_t new_learners_seen() const { return new_learners_seen_; }
  bool stop_seen() const { return stop_seen_; }
  const std::optional<Control>& control() const { return control_; }
  const std::vector<uint64_t>& versions() const { return versions_; }
  const std::set<std::string>& params_run_ids() const { return params_run_ids_; }
  const std::vector<uint32_t>& layer_sizes() const { return layer_sizes_; }
  const transport::Participant& participant() const { return *participant_; }

 private:
  struct TrainActor {
    uint64_t sequence = 0;
    uint64_t sent_steps = 0;  // cumulative, compared with the credit
    int steps_in_episode = 0;
  };

  // A restarted learner knows only the env steps of its checkpoint: the steps sent after it went to the
  // dead learner and are lost, but an actor's own count still holds them, and the credit
  // (env_steps_allowed = what the learner received from the actor + its share of the rate limiter's
  // credit) would stay below that count for good. So the actor takes the new learner's count of what it
  // received (InsertCredit.env_steps_received) as its own. A batch still in flight at that moment is
  // then counted by the learner but no longer by the actor: a one-off over-grant of at most those steps.
  // Its eval rounds begin again after the checkpoint, with the round ids of then: serve them again.
  void OnNewLearner(const Control& control) {
    ++new_learners_seen_;
    rounds_served_.clear();
    for (auto& [id, actor] : actors_) actor.sent_steps = AccountedFor(control, id);
  }

  // What the learner counts the actor's credit against: received or counted lost.
  static uint64_t AccountedFor(const Control& control, uint32_t id) {
    for (const InsertCredit& credit : control.insert_credit()) {
      if (credit.actor_id() == id) return credit.env_steps_received() + credit.env_steps_lost();
    }
    return 0;
  }

  // Each train actor's count of env steps sent, as the real actors' heartbeats carry it (every 200 ms): the
  // learner counts what of it has not arrived after its grace as lost, and the credit goes on.
  void MaybeSendHeartbeats() {
    const auto now = Clock::now();
    if (now - last_heartbeat_ < milliseconds(200)) return;
    last_heartbeat_ = now;
    for (uint32_t id : {0u, 1u}) {
      Heartbeat beat;
      beat.run_id = control_->run_id();
      beat.process_kind = uint8_t(ProcessKind::kTrainActor);
      beat.id = id;
      beat.host = "learner_process_test";
      beat.pid = int32_t(getpid());
      beat.state = uint8_t(ProcessState::kRunning);
      beat.last_version_seen = versions_.back();
      beat.env_steps_sent = actors_[id].sent_steps;
      (void)status_writer_->Write(beat);  // best effort, as the actors' heartbeats
    }
  }

  static uint64_t AllowedFor(const Control& control, uint32_t id) {
    if (!control.rate_limited()) return std::numeric_limits<uint64_t>::max();
    for (const InsertCredit& credit : control.insert_credit()) {
      if (credit.actor_id() == id) return credit.env_steps_allowed();
    }
    return 0;
  }

  bool StepTrainActor(uint32_t id) {
    TrainActor& actor = actors_[id];
    if (actor.sent_steps >= AllowedFor(*control_, id)) return false;  // throttled
    const bool ends_episode = actor.steps_in_episode + kStepsPerBatch >= kEpisodeSteps;
    TransitionBatch batch = MakeValidBatch(control_->run_id(), control_->config_hash(), id, actor.sequence,
                                           versions_.back(), ends_episode, rng_);
    batch.env_steps_before(actor.sent_steps);
    // Long enough for DDS to forget a killed learner's reader (5 s lease), which holds writes until then.
    const transport::TransportStatus status = transitions_->Write(batch, seconds(15));
    EXPECT_TRUE(status.ok()) << status.ToString();
    if (!status.ok()) return false;
    ++actor.sequence;
    ++batches_sent_;
    actor.sent_steps += kStepsPerBatch;
    steps_sent_total_ += kStepsPerBatch;
    actor.steps_in_episode += kStepsPerBatch;
    if (ends_episode) {
      actor.steps_in_episode = 0;
      const EpisodeReport report = MakeReport(control_->run_id(), id, kRoleTrain, versions_.back(), 0);
      EXPECT_TRUE(episodes_->Write(report, seconds(15)).ok());
      ++train_episodes_sent_;
    }
    return true;
  }

  bool ServeEval() {
    const EvalRequest& request = control_->eval_request();
    if (request.round_id() == 0) return false;
    // A round still requested 2 s after it was served lost its reports (sent to a learner that died, or
    // to a restarted one before its reader had matched): serve it again.
    const auto now = Clock::now();
    auto served = rounds_served_.find(request.round_id());
    if (served != rounds_served_.end() && now - served->second < seconds(2)) return false;
    rounds_served_[request.round_id()] = now;
    for (uint32_t e = 0; e < request.episodes(); ++e) {
      const EpisodeReport report = MakeReport(control_->run_id(), kEvalActorId, kRoleEval,
                                              request.pinned_version(), request.round_id());
      EXPECT_TRUE(episodes_->Write(report, seconds(15)).ok());
      ++eval_episodes_sent_;
    }
    return true;
  }

  std::unique_ptr<transport::Participant> participant_;
  std::unique_ptr<transport::Writer<TransitionBatch>> transitions_;
  std::unique_ptr<transport::Writer<EpisodeReport>> episodes_;
  std::unique_ptr<transport::Reader<Control>> control_reader_;
  std::unique_ptr<transport::Reader<Params>> params_reader_;
  std::unique_ptr<HeartbeatWriter> status_writer_;
  Clock::time_point last_heartbeat_;
  Rng rng_{42};
  std::optional<Control> control_;
  std::string control_writer_;
  Clock::time_point last_control_at_;
  int64_t controls_received_ = 0;
  bool stop_seen_ = false;
  std::vector<uint64_t> versions_;
  std::set<std::string> params_run_ids_;
  std::vector<uint32_t> layer_sizes_;
  std::map<uint32_t, TrainActor> actors_;
  std::map<uint64_t, Clock::time_point> rounds_served_;  // round id -> when its reports were sent
  int64_t steps_sent_total_ = 0, batches_sent_ = 0, train_episodes_sent_ = 0, eval_episodes_sent_ = 0;
  int64_t new_learners_seen_ = 0;
};

class LearnerProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    options_.domain_id = 10 + int(getpid() % 200);
    options_.topic_prefix = "rqflearnertest_" + std::to_string(getpid()) + "_" + name + "/";
    options_.name = "rqf-test-actors";
    options_.profile = "local";
    run_dir_ = std::filesystem::temp_directory_path() /
               ("rqf_learner_process_test_" + std::to_string(getpid()) + "_" + name);
    std::filesystem::remove_all(run_dir_);
  }
  void TearDown() override {
    // A killed process leaves its segments in /dev/shm; this removes those of dead processes only.
    (void)std::system("fastdds shm clean >/dev/null 2>&1");
    if (!HasFailure()) std::filesystem::remove_all(run_dir_);
  }

  std::vector<std::string> LearnerArgs(bool resume) const {
    std::vector<std::string> args = {RQF_LEARNER_BINARY};
    if (resume) {
      args.push_back("--resume");
    } else {
      args.push_back("--config");
      args.push_back(SmokeConfigPath());
      for (const std::string& o : TinyOverrides()) {
        args.push_back("--set");
        args.push_back(o);
      }
    }
    for (const std::string& a :
         {std::string("--run-dir"), run_dir_.string(), std::string("--dds-domain"),
          std::to_string(options_.domain_id), std::string("--dds-prefix"), options_.topic_prefix,
          std::string("--dds-profile"), options_.profile, std::string("--log-period-ms"), std::string("1000"),
          std::string("--stats-every-updates"), std::string("5")}) {
      args.push_back(a);
    }
    return args;
  }

  // Checks that learner.csv / train.csv agree with the final line and with what the actors sent.
  // `other_steps`: accepted env steps that did not come from `actors`.
  void ExpectFilesAgree(const std::string& final_line, const FakeActors& actors, int64_t other_steps = 0) {
    std::vector<std::string> header;
    const auto train = ReadCsv(run_dir_ / "train.csv", &header);
    EXPECT_EQ(int64_t(train.size()), JsonInt(final_line, "global_episodes").value_or(-1));
    const int episode_column = Column(header, "global_episode");
    ASSERT_GE(episode_column, 0);
    for (size_t i = 0; i < train.size(); ++i)
      EXPECT_EQ(train[i][size_t(episode_column)], std::to_string(i + 1));

    const auto learner = ReadCsv(run_dir_ / "learner.csv", &header);
    ASSERT_FALSE(learner.empty());
    const int updates_column = Column(header, "updates"), steps_column = Column(header, "env_steps");
    ASSERT_GE(updates_column, 0);
    ASSERT_GE(steps_column, 0);
    const long long last_updates = std::stoll(learner.back()[size_t(updates_column)]);
    const long long last_steps = std::stoll(learner.back()[size_t(steps_column)]);
    EXPECT_LE(last_updates, JsonInt(final_line, "updates").value_or(-1));
    EXPECT_LE(last_steps, actors.env_steps_sent() + other_steps);
    // The update-to-data ratio of the config: updates never run ahead of the inserted env steps.
    EXPECT_LE(last_updates, (last_steps - kWarmup) / kStepsPerUpdate);
  }

  bool HasCheckpointAfterStart() const {
    std::error_code error;
    for (const auto& entry : std::filesystem::directory_iterator(run_dir_ / "checkpoints", error)) {
      const std::string name = entry.path().filename().string();
      if (name.starts_with("ckpt-") && name.ends_with(".binpb") &&
          name.find("sidecar") == std::string::npos && name != "ckpt-000000000000.binpb") {
        return true;
      }
    }
    return false;
  }

  transport::ParticipantOptions options_;
  std::filesystem::path run_dir_;
};

TEST_F(LearnerProcessTest, RunsToStopWithActorsAndItsCountersAgreeWithWhatWasSent) {
  FakeActors actors(options_);
  ChildProcess learner(LearnerArgs(/*resume=*/false));
  ASSERT_TRUE(learner.running());
  const std::string ready = learner.WaitForLine("{\"event\":\"ready\"", seconds(30));
  ASSERT_FALSE(ready.empty()) << learner.output();
  const std::string run_id = JsonString(ready, "run_id");

  ASSERT_TRUE(actors.Run(Clock::now() + seconds(120), [] { return false; }))
      << "the run did not stop in time";
  EXPECT_TRUE(actors.stop_seen());
  const std::string final_line = learner.WaitForLine("{\"event\":\"final\"", seconds(30));
  ASSERT_FALSE(final_line.empty());
  EXPECT_EQ(learner.Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] final line: %s\n", final_line.c_str());

  // The control state names the run and the hash of the config this test loaded alike.
  auto config = LoadRunConfig(SmokeConfigPath(), TinyOverrides());
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  ASSERT_TRUE(actors.control().has_value());
  EXPECT_EQ(actors.control()->run_id(), run_id);
  EXPECT_EQ(actors.control()->config_hash(), ConfigHash(*config));
  EXPECT_EQ(JsonString(ready, "config_hash"), ConfigHashHex(ConfigHash(*config)));

  // Every batch and report sent arrived and was accepted once.
  EXPECT_NE(final_line.find("\"done\":true"), std::string::npos);
  EXPECT_EQ(JsonInt(final_line, "batches_received"), actors.batches_sent());
  EXPECT_EQ(JsonInt(final_line, "env_steps"), actors.env_steps_sent());
  EXPECT_EQ(JsonInt(final_line, "rejected_total"), 0);
  EXPECT_EQ(JsonInt(final_line, "global_episodes"), actors.train_episodes_sent());
  // The time to the first batch and the streaming time after it: the steady rate's denominator.
  EXPECT_GT(JsonNumber(final_line, "first_batch_s").value_or(0), 0);
  EXPECT_GT(JsonNumber(final_line, "streaming_s").value_or(0), 0);
  EXPECT_GE(actors.train_episodes_sent(), kTotalEpisodes);
  EXPECT_EQ(JsonInt(final_line, "episodes_received"),
            actors.train_episodes_sent() + actors.eval_episodes_sent());
  // Rounds at episodes 8 and 16 (and 24, if requested before the end), the final tests of the phase that
  // ended at episode 12 and of the end.
  EXPECT_GE(actors.eval_rounds_served(), 3);
  EXPECT_GE(JsonInt(final_line, "final_tests_done").value_or(0), 2);

  // Weights: versions arrive in increasing order, of this run and of the config's network shape.
  ASSERT_GE(actors.versions().size(), 2u);
  for (size_t i = 1; i < actors.versions().size(); ++i)
    EXPECT_GT(actors.versions()[i], actors.versions()[i - 1]);
  EXPECT_LE(int64_t(actors.versions().back()), JsonInt(final_line, "weights_version").value_or(0));
  EXPECT_EQ(actors.params_run_ids(), std::set<std::string>{run_id});
  EXPECT_EQ(actors.layer_sizes().front(), 42u);
  EXPECT_EQ(actors.layer_sizes().size(), 3u);  // 42 -> 16 -> K
  EXPECT_GT(JsonInt(final_line, "updates").value_or(0), 0);

  ExpectFilesAgree(final_line, actors);
  EXPECT_TRUE(std::filesystem::exists(run_dir_ / "config.textproto"));
  EXPECT_TRUE(std::filesystem::exists(run_dir_ / "learner.log"));
  EXPECT_FALSE(std::filesystem::is_empty(run_dir_ / "checkpoints"));
}

TEST_F(LearnerProcessTest, RejectsAndCountsForeignGarbageWhileTheRunCompletes) {
  FakeActors actors(options_);
  ChildProcess learner(LearnerArgs(/*resume=*/false));
  ASSERT_TRUE(learner.running());
  const std::string ready = learner.WaitForLine("{\"event\":\"ready\"", seconds(30));
  ASSERT_FALSE(ready.empty());
  const std::string run_id = JsonString(ready, "run_id");
  auto config = LoadRunConfig(SmokeConfigPath(), TinyOverrides());
  ASSERT_TRUE(config.ok());
  const uint64_t hash = ConfigHash(*config);

  // A foreign participant on the run's topics.
  transport::ParticipantOptions foreign_options = options_;
  foreign_options.name = "rqf-test-foreign";
  std::unique_ptr<transport::Participant> foreign;
  ASSERT_TRUE(transport::Participant::Create(foreign_options, &foreign).ok());
  std::unique_ptr<transport::Writer<TransitionBatch>> garbage;
  std::unique_ptr<transport::Writer<EpisodeReport>> garbage_episodes;
  ASSERT_TRUE(transport::Writer<TransitionBatch>::Create(*foreign, &garbage).ok());
  ASSERT_TRUE(transport::Writer<EpisodeReport>::Create(*foreign, &garbage_episodes).ok());
  ASSERT_TRUE(garbage->WaitForMatchedReaders(1, seconds(20)).ok());
  ASSERT_TRUE(garbage_episodes->WaitForMatchedReaders(1, seconds(20)).ok());

  constexpr int kEach = 5;
  Rng rng(9);
  std::map<std::string, int> sent;
  for (int i = 0; i < kEach; ++i) {
    // Foreign actor ids (50..), so that their sequence numbers never collide with the real actors'.
    TransitionBatch other_run = MakeValidBatch("another-run", hash, 50, uint64_t(i), 1, false, rng);
    TransitionBatch other_hash = MakeValidBatch(run_id, hash ^ 1, 51, uint64_t(i), 1, false, rng);
    TransitionBatch wrong_shape = MakeValidBatch(run_id, hash, 52, uint64_t(i), 1, false, rng);
    wrong_shape.obs_dim(41);
    TransitionBatch short_sequence = MakeValidBatch(run_id, hash, 53, uint64_t(i), 1, false, rng);
    short_sequence.next_obs().pop_back();
    TransitionBatch nan = MakeValidBatch(run_id, hash, 54, uint64_t(i), 1, false, rng);
    nan.obs()[7] = std::numeric_limits<float>::quiet_NaN();
    TransitionBatch inf_reward = MakeValidBatch(run_id, hash, 55, uint64_t(i), 1, false, rng);
    inf_reward.team_reward()[0] = std::numeric_limits<float>::infinity();
    TransitionBatch out_of_range = MakeValidBatch(run_id, hash, 56, uint64_t(i), 1, false, rng);
    out_of_range.actions()[3] = 1.5f;
    for (const auto& [reason, batch] :
         std::vector<std::pair<std::string, TransitionBatch*>>{{"foreign_run", &other_run},
                                                               {"config_hash", &other_hash},
                                                               {"shape", &wrong_shape},
                                                               {"shape", &short_sequence},
                                                               {"non_finite", &nan},
                                                               {"non_finite", &inf_reward},
                                                               {"action_range", &out_of_range}}) {
      ASSERT_TRUE(garbage->Write(*batch, seconds(5)).ok());
      ++sent[reason];
    }
    // A replayed batch of a foreign actor id: sequence numbers 0 and 1 are valid, 1 again is a duplicate
    // (0 again would mean the actor restarted).
    if (i == 0) {
      ASSERT_TRUE(garbage->Write(MakeValidBatch(run_id, hash, 57, 0, 1, false, rng), seconds(5)).ok());
    }
    ASSERT_TRUE(garbage->Write(MakeValidBatch(run_id, hash, 57, 1, 1, false, rng), seconds(5)).ok());
    if (i > 0) ++sent["duplicate_sequence"];
    EpisodeReport foreign_report = MakeReport("another-run", 50, kRoleTrain, 1, 0);
    ASSERT_TRUE(garbage_episodes->Write(foreign_report, seconds(5)).ok());
    EpisodeReport nan_report = MakeReport(run_id, 51, kRoleTrain, 1, 0);
    nan_report.episode_return(std::numeric_limits<float>::quiet_NaN());
    ASSERT_TRUE(garbage_episodes->Write(nan_report, seconds(5)).ok());
  }
  ASSERT_TRUE(garbage->WaitForAcknowledgments(seconds(10)).ok());
  ASSERT_TRUE(garbage_episodes->WaitForAcknowledgments(seconds(10)).ok());

  ASSERT_TRUE(actors.Run(Clock::now() + seconds(120), [] { return false; }))
      << "the run did not stop in time";
  const std::string final_line = learner.WaitForLine("{\"event\":\"final\"", seconds(30));
  ASSERT_FALSE(final_line.empty());
  EXPECT_EQ(learner.Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] final line: %s\n", final_line.c_str());

  // Every garbage batch counted under its reason; the two valid foreign batches accepted.
  int64_t garbage_total = 0;
  for (const auto& [reason, count] : sent) {
    EXPECT_EQ(JsonInt(JsonObject(final_line, "rejected_by_reason"), reason), count) << reason;
    garbage_total += count;
  }
  EXPECT_EQ(JsonInt(final_line, "rejected_total"), garbage_total);
  EXPECT_EQ(JsonInt(final_line, "env_steps"), actors.env_steps_sent() + 2 * kStepsPerBatch);
  // Episode reports: the other-run and NaN ones rejected; the run's own all counted.
  const std::string episodes_rejected = JsonObject(final_line, "episodes_rejected");
  EXPECT_EQ(JsonInt(episodes_rejected, "foreign_run"), kEach) << episodes_rejected;
  EXPECT_EQ(JsonInt(episodes_rejected, "non_finite"), kEach) << episodes_rejected;
  EXPECT_EQ(JsonInt(final_line, "episodes_received"),
            actors.train_episodes_sent() + actors.eval_episodes_sent() + 2 * kEach);
  EXPECT_EQ(JsonInt(final_line, "global_episodes"), actors.train_episodes_sent());
  // The time to the first batch and the streaming time after it: the steady rate's denominator.
  EXPECT_GT(JsonNumber(final_line, "first_batch_s").value_or(0), 0);
  EXPECT_GT(JsonNumber(final_line, "streaming_s").value_or(0), 0);
  EXPECT_NE(final_line.find("\"done\":true"), std::string::npos);

  // learner.csv's cumulative rejection columns end at the same counts.
  std::vector<std::string> header;
  const auto learner_rows = ReadCsv(run_dir_ / "learner.csv", &header);
  ASSERT_FALSE(learner_rows.empty());
  for (const auto& [reason, count] : sent) {
    const int column = Column(header, "rejected_" + reason);
    ASSERT_GE(column, 0) << reason;
    EXPECT_EQ(std::stoll(learner_rows.back()[size_t(column)]), count) << reason;
  }
  ExpectFilesAgree(final_line, actors, 2 * kStepsPerBatch);
}

TEST_F(LearnerProcessTest, MalformedConfigExitsWithTwoAndNamesFileLineAndField) {
  std::filesystem::create_directories(run_dir_);
  const std::filesystem::path bad = run_dir_ / "bad.textproto";
  std::ofstream(bad) << "run { name: \"x\" }\nlearner {\n  batch_sise: 12\n}\n";
  const std::filesystem::path err = run_dir_ / "stderr.txt";
  const std::string command = std::string(RQF_LEARNER_BINARY) + " --config '" + bad.string() +
                              "' --run-dir '" + (run_dir_ / "run").string() + "' 2>'" + err.string() +
                              "' >/dev/null";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  std::ifstream in(err);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find(bad.string() + ":3:"), std::string::npos) << text;
  EXPECT_NE(text.find("batch_sise"), std::string::npos) << text;
  EXPECT_FALSE(std::filesystem::exists(run_dir_ / "run")) << "nothing is written for a bad config";

  // A bad override and an unknown flag are usage errors too.
  const std::string override_command = std::string(RQF_LEARNER_BINARY) + " --config '" + SmokeConfigPath() +
                                       "' --set learner.batch_size=-3 --run-dir '" +
                                       (run_dir_ / "run").string() + "' 2>'" + err.string() + "' >/dev/null";
  const int override_status = std::system(override_command.c_str());
  ASSERT_TRUE(WIFEXITED(override_status));
  EXPECT_EQ(WEXITSTATUS(override_status), 2);
  const int flag_status =
      std::system((std::string(RQF_LEARNER_BINARY) + " --no-such-flag 2>/dev/null").c_str());
  ASSERT_TRUE(WIFEXITED(flag_status));
  EXPECT_EQ(WEXITSTATUS(flag_status), 2);
}

// Issue 30: a --run-dir that is a file, --resume of an empty folder and of a folder with a run but no checkpoint are
// usage errors said as such, and none of them writes anything.
TEST_F(LearnerProcessTest, BadRunDirectoriesAreRefusedBeforeAnythingIsWritten) {
  std::filesystem::create_directories(run_dir_);
  const std::filesystem::path err = run_dir_ / "stderr.txt";
  auto run = [&](const std::string& args) {
    const std::string command = std::string(RQF_LEARNER_BINARY) + " " + args + " 2>'" + err.string() + "' >/dev/null";
    const int status = std::system(command.c_str());
    std::ifstream in(err);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return std::make_pair(WIFEXITED(status) ? WEXITSTATUS(status) : -1, text);
  };
  const std::filesystem::path file = run_dir_ / "a-file";
  std::ofstream(file) << "x\n";
  auto [file_code, file_text] = run("--config '" + SmokeConfigPath() + "' --run-dir '" + file.string() + "'");
  EXPECT_EQ(file_code, 2) << file_text;
  EXPECT_NE(file_text.find("is a file"), std::string::npos) << file_text;

  const std::filesystem::path empty = run_dir_ / "empty";
  std::filesystem::create_directories(empty);
  auto [empty_code, empty_text] = run("--resume --run-dir '" + empty.string() + "'");
  EXPECT_EQ(empty_code, 2) << empty_text;
  EXPECT_NE(empty_text.find("holds no run"), std::string::npos) << empty_text;
  EXPECT_TRUE(std::filesystem::is_empty(empty));

  // A run whose learner wrote its config and id but no checkpoint yet.
  const std::filesystem::path started = run_dir_ / "started";
  std::filesystem::create_directories(started);
  std::filesystem::copy_file(SmokeConfigPath(), started / "config.textproto");
  std::ofstream(started / "run_id") << "smoke-20261225T000000-00000000\n";
  auto [started_code, started_text] = run("--resume --run-dir '" + started.string() + "'");
  EXPECT_NE(started_code, 0) << started_text;
  EXPECT_NE(started_text.find("no checkpoint"), std::string::npos) << started_text;
  EXPECT_FALSE(std::filesystem::exists(started / "train.csv")) << "no empty CSVs are left behind";
  EXPECT_FALSE(std::filesystem::exists(started / "eval.csv"));
}

// Issue 30: a learner whose disk is full before its run begins (here its checkpoint of the start does not
// fit) says so in a final line with disk_full, which rqf-launch reads so as not to restart it into the same
// error, and exits 1. The run directory is a 64 KiB tmpfs in a mount namespace of the test's own (unshare).
TEST_F(LearnerProcessTest, AFullDiskBeforeTheRunBeginsIsSaidInTheFinalLine) {
  const std::filesystem::path mount_point = run_dir_.string() + "_tmpfs";
  std::filesystem::create_directories(mount_point);
  const std::string probe =
      "/usr/bin/unshare --mount --map-root-user -- /bin/sh -c \"mount -t tmpfs -o size=64k "
      "tmpfs '" +
      mount_point.string() + "'\" >/dev/null 2>&1";
  if (std::system(probe.c_str()) != 0) {
    std::filesystem::remove(mount_point);
    GTEST_SKIP() << "no mount namespace with a tmpfs here: " << probe;
  }
  const std::string command = "mount -t tmpfs -o size=64k tmpfs '" + mount_point.string() +
                              "' || exit 77; '" + RQF_LEARNER_BINARY + "' --config '" + SmokeConfigPath() +
                              "' --run-dir '" + (mount_point / "run").string() + "' --dds-domain " +
                              std::to_string(options_.domain_id) + " --dds-prefix '" + options_.topic_prefix +
                              "' 2>/dev/null";
  ChildProcess learner({"/usr/bin/unshare", "--mount", "--map-root-user", "--", "/bin/sh", "-c", command});
  const std::string final_line = learner.WaitForLine("{\"event\":\"final\"", std::chrono::seconds(60));
  const int code = learner.Wait(std::chrono::seconds(30));
  std::filesystem::remove(mount_point);
  ASSERT_NE(code, 77) << "the tmpfs could not be mounted although the probe could";
  EXPECT_EQ(code, 1) << learner.output();
  ASSERT_FALSE(final_line.empty()) << learner.output();
  EXPECT_EQ(json_fields::JsonBool(final_line, "disk_full"), true) << final_line;
  EXPECT_EQ(json_fields::JsonBool(final_line, "done"), false) << final_line;
  EXPECT_NE(final_line.find("No space left on device"), std::string::npos) << final_line;
}

// The learner is killed mid-run (SIGKILL) and restarted with --resume while its actors live on, over the
// local profile (shared memory). The restarted learner must not take the killed one's participant id: Fast
// DDS 2.9 then reuses the dead process's shared-memory ports, and the surviving actors' participant
// exchanged no user data with it for 25 s or more (5 of 19 runs, before common/transport chose fresh ids).
TEST_F(LearnerProcessTest, ResumesAfterSigkillWithTheSameRunIdAndCountersFromTheCheckpoint) {
  FakeActors actors(options_);
  std::string run_id;
  {
    ChildProcess learner(LearnerArgs(/*resume=*/false));
    ASSERT_TRUE(learner.running());
    const std::string ready = learner.WaitForLine("{\"event\":\"ready\"", seconds(30));
    ASSERT_FALSE(ready.empty());
    run_id = JsonString(ready, "run_id");
    // Run to episode 14 and a checkpoint with updates in it (not only the one of update 0), then kill
    // the learner.
    ASSERT_TRUE(actors.Run(Clock::now() + seconds(60), [&] {
      return actors.control() && actors.control()->global_episodes() >= 14 && HasCheckpointAfterStart();
    }));
    ASSERT_FALSE(actors.stop_seen());
    kill(learner.pid(), SIGKILL);
    EXPECT_EQ(learner.Wait(seconds(10)), -1);  // died from the signal
  }
  const uint64_t version_before = actors.versions().back();
  const uint64_t episodes_before = actors.control()->global_episodes();

  ChildProcess resumed(LearnerArgs(/*resume=*/true));
  ASSERT_TRUE(resumed.running());
  const std::string ready = resumed.WaitForLine("{\"event\":\"ready\"", seconds(30));
  ASSERT_FALSE(ready.empty()) << resumed.output();
  EXPECT_EQ(JsonString(ready, "run_id"), run_id);

  // The same actors (same participant, never restarted) pick the resumed learner up and finish the run.
  const size_t versions_before_resume = actors.versions().size();
  ASSERT_TRUE(actors.Run(Clock::now() + seconds(120), [] { return false; }))
      << "the resumed run did not stop";
  const std::string final_line = resumed.WaitForLine("{\"event\":\"final\"", seconds(30));
  ASSERT_FALSE(final_line.empty());
  EXPECT_EQ(resumed.Wait(seconds(30)), 0);
  std::printf("[ MEASURED ] episodes %llu and weights v%llu before the kill; final line after resume: %s\n",
              (unsigned long long)episodes_before, (unsigned long long)version_before, final_line.c_str());

  EXPECT_EQ(actors.new_learners_seen(), 1);
  EXPECT_NE(final_line.find("\"done\":true"), std::string::npos);
  EXPECT_EQ(JsonInt(final_line, "rejected_total"), 0);
  // The resumed learner's weights versions continue after the checkpoint's, and it numbers the episodes
  // from the checkpoint on: train.csv is 1..N without gaps or repeats.
  ASSERT_GT(actors.versions().size(), versions_before_resume);
  const uint64_t first_after = actors.versions()[versions_before_resume];
  EXPECT_GT(first_after, 1u);
  EXPECT_EQ(actors.params_run_ids(), std::set<std::string>{run_id});
  std::vector<std::string> header;
  const auto train = ReadCsv(run_dir_ / "train.csv", &header);
  EXPECT_EQ(int64_t(train.size()), JsonInt(final_line, "global_episodes").value_or(-1));
  EXPECT_GE(int64_t(train.size()), kTotalEpisodes);
  const int episode_column = Column(header, "global_episode");
  ASSERT_GE(episode_column, 0);
  for (size_t i = 0; i < train.size(); ++i)
    EXPECT_EQ(train[i][size_t(episode_column)], std::to_string(i + 1));
  // The episodes reported to the dead learner after its last checkpoint are lost, not double counted.
  EXPECT_LE(JsonInt(final_line, "global_episodes").value_or(0), actors.train_episodes_sent());
}

}  // namespace
}  // namespace rqf
