#include "learner/learner_engine.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <variant>

#include <gtest/gtest.h>

#include "learner/learner_checkpoint.h"
#include "learner/round_statistics.h"
#include "tests/learner/learner_test_util.h"

namespace rqf {
namespace {

using testing::kRunId;
using testing::MakeBatch;
using testing::MakeEvalReport;
using testing::MakeTrainReport;
using testing::SmallConfig;

std::filesystem::path TempRunDir(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("rqf_engine_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir;
}

std::unique_ptr<LearnerEngine> MakeEngine(const config::RunConfig& config,
                                          const std::filesystem::path& run_dir = {},
                                          bool snapshot_replay = false) {
  LearnerEngineOptions options;
  options.run_id = kRunId;
  options.run_dir = run_dir;
  options.stats_every_updates = 10;
  options.snapshot_replay = snapshot_replay;
  auto engine = LearnerEngine::Create(config, options);
  EXPECT_TRUE(engine.ok()) << engine.status().ToString();
  return std::move(engine).value();
}

// The input of a run: batches of 25 env steps from two actors, and after every 100 steps of an actor
// one training episode of that actor. Fully determined by the seed.
using Input = std::variant<TransitionBatch, EpisodeReport>;
std::vector<Input> MakeStream(uint64_t config_hash, int num_batches, uint64_t seed) {
  Rng rng(seed);
  std::vector<Input> stream;
  uint64_t sequence[2] = {0, 0};
  for (int b = 0; b < num_batches; ++b) {
    const uint32_t actor = b % 2;
    stream.emplace_back(MakeBatch(config_hash, actor, sequence[actor]++, 25, rng));
    if (sequence[actor] % 4 == 0) stream.emplace_back(MakeTrainReport(actor, float(rng.Uniform(0, 10))));
  }
  return stream;
}

void Feed(LearnerEngine& engine, const std::vector<Input>& stream, size_t begin, size_t end) {
  for (size_t i = begin; i < end; ++i) {
    if (const auto* batch = std::get_if<TransitionBatch>(&stream[i])) {
      ASSERT_EQ(engine.Ingest(*batch), std::nullopt) << "input " << i;
    } else {
      ASSERT_TRUE(engine.OnEpisode(std::get<EpisodeReport>(stream[i]))) << "input " << i;
    }
  }
}

void ExpectSameTeam(const LearnerEngine& a, const LearnerEngine& b) {
  ASSERT_EQ(a.team().size(), b.team().size());
  for (size_t j = 0; j < a.team().size(); ++j) {
    const auto& x = a.team()[j];
    const auto& y = b.team()[j];
    // Bit-identical, not approximately equal.
    EXPECT_TRUE(x.prediction.network().parameters() == y.prediction.network().parameters()) << "agent " << j;
    EXPECT_TRUE(x.target.network().parameters() == y.target.network().parameters()) << "agent " << j;
    EXPECT_TRUE(x.optimizer.first_moment() == y.optimizer.first_moment()) << "agent " << j;
    EXPECT_TRUE(x.optimizer.second_moment() == y.optimizer.second_moment()) << "agent " << j;
    EXPECT_EQ(x.optimizer.step(), y.optimizer.step());
  }
}

int64_t TotalCredit(const Control& control) {
  int64_t total = 0;
  for (const InsertCredit& credit : control.insert_credit()) total += int64_t(credit.env_steps_allowed());
  return total;
}

std::vector<std::string> ReadLines(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(LearnerEngineTest, HoldsTenEnvStepsPerUpdateAfterTheWarmUp) {
  const config::RunConfig config = SmallConfig();
  auto engine = MakeEngine(config);
  Rng rng(1);
  // Warm-up of 100 env steps: no update.
  ASSERT_EQ(engine->Ingest(MakeBatch(engine->config_hash(), 0, 0, 99, rng)), std::nullopt);
  EXPECT_EQ(engine->ControlState().phase(), kPhaseWarmup);
  ASSERT_EQ(engine->Ingest(MakeBatch(engine->config_hash(), 0, 1, 1, rng)), std::nullopt);
  EXPECT_EQ(engine->Stats().updates, 0);
  for (int b = 2; b <= 41; ++b) {
    ASSERT_EQ(engine->Ingest(MakeBatch(engine->config_hash(), 0, b, 25, rng)), std::nullopt);
    EXPECT_EQ(engine->Stats().updates, (25 * (b - 1)) / 10)
        << "after " << 25 * (b - 1) << " env steps past the warm-up";
  }
  const LearnerStats stats = engine->Stats();
  EXPECT_EQ(stats.env_steps, 1100);
  EXPECT_EQ(stats.updates, 100);
  EXPECT_EQ(stats.replay_size, 1100);
  EXPECT_EQ(engine->ControlState().phase(), kPhaseTraining);
}

TEST(LearnerEngineTest, ThrottlesActorsThroughTheInsertCreditWhenUpdatesLag) {
  // Not lockstep: updates run only when the learner thread calls RunPendingUpdates.
  const config::RunConfig config = SmallConfig("learner { lockstep: false }");
  auto engine = MakeEngine(config);
  Rng rng(2);
  // Credit before anything: warm-up (100) + tolerance (100 env steps = 10 updates of slack), split over
  // the two train actors of the config.
  Control control = engine->ControlState();
  ASSERT_EQ(control.insert_credit().size(), 2u);
  EXPECT_TRUE(control.rate_limited());
  EXPECT_EQ(TotalCredit(control), 200);
  ASSERT_EQ(engine->Ingest(MakeBatch(engine->config_hash(), 0, 0, 100, rng)), std::nullopt);
  ASSERT_EQ(engine->Ingest(MakeBatch(engine->config_hash(), 1, 0, 100, rng)), std::nullopt);
  control = engine->ControlState();
  // Both actors have used up their share: each may send what it sent, no more.
  EXPECT_EQ(control.insert_credit()[0].env_steps_allowed(), 100u);
  EXPECT_EQ(control.insert_credit()[1].env_steps_allowed(), 100u);
  EXPECT_EQ(engine->Stats().insert_credit, 0);
  // The learner catches up: 10 updates allowed by 100 env steps past the warm-up; each buys 10 env steps.
  EXPECT_EQ(engine->RunPendingUpdates(1000), 10);
  EXPECT_EQ(engine->Stats().insert_credit, 100);
  EXPECT_EQ(TotalCredit(engine->ControlState()), 200 + 100);
  EXPECT_EQ(engine->RunPendingUpdates(1000), 0);
}

TEST(LearnerEngineTest, GivesNoCreditUntilTheAwaitedTrainActorsHaveJoinedAndKeepsGivingItAfterwards) {
  LearnerEngineOptions options;
  options.run_id = kRunId;
  options.wait_for_train_actors = 2;
  auto created = LearnerEngine::Create(SmallConfig(), options);
  ASSERT_TRUE(created.ok()) << created.status().ToString();
  LearnerEngine& engine = *created.value();
  const auto now = std::chrono::steady_clock::now();
  EXPECT_EQ(TotalCredit(engine.ControlState()), 0);
  EXPECT_TRUE(engine.Stats().waiting_for_actors);
  engine.OnActorSentCount(0, 0, now);
  engine.OnActorSentCount(0, 0, now);  // the same actor again: still one
  EXPECT_EQ(TotalCredit(engine.ControlState()), 0);
  EXPECT_EQ(engine.Stats().train_actors_joined, 1);
  engine.OnActorSentCount(1, 0, now);
  EXPECT_FALSE(engine.Stats().waiting_for_actors);
  const Control control = engine.ControlState();
  ASSERT_EQ(control.insert_credit().size(), 2u);
  for (const InsertCredit& credit : control.insert_credit()) EXPECT_GT(credit.env_steps_allowed(), 0u);
  // Actor 1 falls silent for good: the credit is not taken back, the run goes on with actor 0.
  Rng rng(1);
  ASSERT_EQ(engine.Ingest(MakeBatch(engine.config_hash(), 0, 0, 25, rng)), std::nullopt);
  engine.OnActorSentCount(0, 25, now + std::chrono::seconds(60));
  EXPECT_GT(TotalCredit(engine.ControlState()), 25);
  EXPECT_FALSE(engine.Stats().waiting_for_actors);
}

TEST(LearnerEngineTest, StartsAtOnceWhenNoTrainActorsAreAwaited) {
  auto engine = MakeEngine(SmallConfig());
  EXPECT_FALSE(engine->Stats().waiting_for_actors);
  EXPECT_GT(TotalCredit(engine->ControlState()), 0);
}

TEST(LearnerEngineTest, NothingRejectedReachesReplay) {
  auto engine = MakeEngine(SmallConfig());
  Rng rng(3);
  TransitionBatch foreign = MakeBatch(engine->config_hash(), 0, 0, 10, rng, "other-run");
  TransitionBatch hash = MakeBatch(engine->config_hash() ^ 1, 0, 0, 10, rng);
  TransitionBatch nan = MakeBatch(engine->config_hash(), 0, 0, 10, rng);
  nan.next_obs()[5] = std::nanf("");
  TransitionBatch shape = MakeBatch(engine->config_hash(), 0, 0, 10, rng);
  shape.actions().resize(7);
  EXPECT_EQ(engine->Ingest(foreign), RejectReason::kForeignRun);
  EXPECT_EQ(engine->Ingest(hash), RejectReason::kConfigHash);
  EXPECT_EQ(engine->Ingest(nan), RejectReason::kNonFinite);
  EXPECT_EQ(engine->Ingest(shape), RejectReason::kShape);
  const LearnerStats stats = engine->Stats();
  EXPECT_EQ(stats.replay_size, 0);
  EXPECT_EQ(stats.env_steps, 0);
  EXPECT_EQ(stats.rejected_total, 4);
  EXPECT_EQ(stats.rejected_by_reason.at("foreign_run"), 1);
  EXPECT_EQ(stats.rejected_by_reason.at("non_finite"), 1);
  EXPECT_FALSE(engine->OnEpisode(MakeTrainReport(0, 1.0f, "other-run")));
  EXPECT_EQ(engine->Stats().global_episodes, 0);
  EXPECT_EQ(engine->Stats().episodes_rejected.at("foreign_run"), 1);
}

TEST(LearnerEngineTest, EpsilonInTheControlStateDecaysLinearlyByGlobalEpisode) {
  auto engine = MakeEngine(SmallConfig());  // 1.0 -> 0.1 over 10 episodes
  for (int e = 0; e <= 12; ++e) {
    EXPECT_NEAR(engine->ControlState().epsilon(), e >= 10 ? 0.1 : 1.0 - 0.09 * e, 1e-6) << "episode " << e;
    ASSERT_TRUE(engine->OnEpisode(MakeTrainReport(0, 1.0f)));
  }
}

TEST(LearnerEngineTest, TheScheduleSwitchesMalfunctionAndGraphAtTheConfiguredEpisode) {
  auto engine = MakeEngine(SmallConfig(R"pb(
    schedule {
      event {
        at_episode: 6
        malfunction { agent: 1 mode: LOCKED_JOINT }
        graph { preset: PAPER_AFTER agent: 1 }
      }
    }
  )pb"));
  auto weight_into = [](const Control& control, uint32_t j) {
    double c = 0;
    for (const GraphEdge& edge : control.graph_edges()) c += edge.j() == j ? edge.w() : 0.0;
    return c;
  };
  for (int e = 0; e < 6; ++e) {
    const Control control = engine->ControlState();
    EXPECT_TRUE(control.malfunctions().empty()) << "episode " << e;
    EXPECT_NEAR(weight_into(control, 1), 4.0, 1e-6);
    ASSERT_TRUE(engine->OnEpisode(MakeTrainReport(0, 1.0f)));
  }
  const Control control = engine->ControlState();
  ASSERT_EQ(control.malfunctions().size(), 1u);
  EXPECT_EQ(control.malfunctions()[0].agent(), 1u);
  EXPECT_EQ(control.malfunctions()[0].mode(), kMalfunctionLockedJoint);
  EXPECT_NEAR(weight_into(control, 1), 0.4, 1e-6);  // paper_after(1): edges into agent 1 at 0.1
  EXPECT_NEAR(weight_into(control, 0), 4.0, 1e-6);
  EXPECT_EQ(engine->Stats().phase, 1);
}

TEST(LearnerEngineTest, SumUsesTheIdentityGraphWhateverTheScheduleSays) {
  auto engine = MakeEngine(SmallConfig("learner { algorithm: SUM }"));
  const Control control = engine->ControlState();
  ASSERT_EQ(control.graph_edges().size(), 4u);
  for (const GraphEdge& edge : control.graph_edges()) {
    EXPECT_EQ(edge.i(), edge.j());
    EXPECT_FLOAT_EQ(edge.w(), 1.0f);
  }
}

TEST(LearnerEngineTest, RequestsEvalRoundsOnScheduleWithAPinnedVersionAndAggregatesThem) {
  const auto run_dir = TempRunDir("eval");
  auto engine = MakeEngine(SmallConfig(), run_dir);
  ASSERT_TRUE(engine->MaybeWeights());  // version 1: the initial weights
  for (int e = 0; e < 3; ++e) ASSERT_TRUE(engine->OnEpisode(MakeTrainReport(0, 1.0f)));
  EXPECT_EQ(engine->ControlState().eval_request().round_id(), 0u);
  ASSERT_TRUE(engine->OnEpisode(MakeTrainReport(0, 1.0f)));  // the 4th: a round is due
  EvalRequest request = engine->ControlState().eval_request();
  EXPECT_EQ(request.round_id(), 1u);
  EXPECT_EQ(request.pinned_version(), 1u);
  EXPECT_EQ(request.episodes(), 3u);
  // Episodes of the wrong version are stale and do not count.
  EXPECT_FALSE(engine->OnEpisode(MakeEvalReport(1, 2, 99.0f, false)));
  EXPECT_TRUE(engine->OnEpisode(MakeEvalReport(1, 1, 10.0f, false, /*trajectory_steps=*/5)));
  EXPECT_TRUE(engine->OnEpisode(MakeEvalReport(1, 1, 20.0f, true, 5)));
  EXPECT_TRUE(engine->OnEpisode(MakeEvalReport(1, 1, 30.0f, false, 5)));
  EXPECT_EQ(engine->ControlState().eval_request().round_id(), 0u);
  const LearnerStats stats = engine->Stats();
  ASSERT_TRUE(stats.last_eval);
  EXPECT_DOUBLE_EQ(stats.last_eval->mean_return, 20.0);
  EXPECT_NEAR(stats.last_eval->ci95, StudentT95(2) * 10.0 / std::sqrt(3.0), 1e-9);
  EXPECT_NEAR(stats.last_eval->stable_fraction, 2.0 / 3.0, 1e-12);
  EXPECT_EQ(stats.eval_rounds_done, 1);
  EXPECT_EQ(stats.stale_eval_episodes, 1);
  ASSERT_TRUE(engine->FlushMetrics().ok());
  const auto eval = ReadLines(run_dir / "eval.csv");
  ASSERT_EQ(eval.size(), 2u);
  EXPECT_EQ(eval[0],
            "round,global_episode,version,episodes,mean_return,ci95,stddev,stable_fraction,mean_length,"
            "final_test,phase,weights_episode");
  EXPECT_EQ(eval[1].substr(0, 14), "1,4,1,3,20,24.");  // ci95 = 4.303 * 10 / sqrt(3) = 24.84
  EXPECT_EQ(eval[1].substr(eval[1].size() - 6), ",0,0,0") << "periodic, phase 0, version 1 of episode 0";
  const auto trajectories = ReadLines(run_dir / "trajectories" / "round_1.csv");
  EXPECT_EQ(trajectories.size(), 1u + 2u * 5u);  // header + trajectories_to_keep (2) paths of 5 steps
  engine.reset();
  std::filesystem::remove_all(run_dir);
}

// Agent 0 breaks at episode 5, after a final test of 2 episodes; no periodic evaluation.
config::RunConfig FinalTestThenMalfunctionAtEpisode5() {
  return SmallConfig(R"pb(
    evaluation { every_episodes: 0 final_test_episodes: 2 }
    schedule {
      event {
        at_episode: 5
        malfunction { agent: 0 mode: ZERO_ACTION }
      }
    }
  )pb");
}

TEST(LearnerEngineTest, PausesTrainingForTheFinalTestBeforeTheMalfunction) {
  auto engine = MakeEngine(FinalTestThenMalfunctionAtEpisode5());
  ASSERT_TRUE(engine->MaybeWeights());
  for (int e = 0; e < 5; ++e) ASSERT_TRUE(engine->OnEpisode(MakeTrainReport(0, 1.0f)));
  Control control = engine->ControlState();
  EXPECT_TRUE(control.malfunctions().empty());  // not yet: the healthy phase is tested first
  EXPECT_EQ(TotalCredit(control), 0);
  EXPECT_TRUE(engine->Stats().training_paused);
  ASSERT_EQ(control.eval_request().episodes(), 2u);
  const uint64_t round = control.eval_request().round_id();
  ASSERT_TRUE(engine->OnEpisode(MakeEvalReport(round, 1, 5.0f, false)));
  ASSERT_TRUE(engine->OnEpisode(MakeEvalReport(round, 1, 7.0f, false)));
  control = engine->ControlState();
  ASSERT_EQ(control.malfunctions().size(), 1u);
  EXPECT_GT(TotalCredit(control), 0);
  EXPECT_EQ(engine->Stats().final_tests_done, 1);
  EXPECT_TRUE(engine->Stats().last_eval->request.final_test);
  EXPECT_EQ(engine->Stats().last_eval->request.phase, 0);
}

TEST(LearnerEngineTest, KeepsThePolicyOfEachPhasesFinalTestBesideThePrunedCheckpoints) {
  const auto run_dir = TempRunDir("phase_policy");
  auto engine = MakeEngine(FinalTestThenMalfunctionAtEpisode5(), run_dir);
  const auto first = engine->MaybeWeights();
  ASSERT_TRUE(first);
  const auto stream = MakeStream(engine->config_hash(), 12, 3);  // 300 env steps and 2 training episodes
  Feed(*engine, stream, 0, stream.size());
  for (int e = 2; e < 5; ++e) ASSERT_TRUE(engine->OnEpisode(MakeTrainReport(0, 1.0f)));
  ASSERT_TRUE(engine->Stats().training_paused);  // the end-of-phase test is queued
  ASSERT_EQ(engine->ControlState().eval_request().pinned_version(), 1u);
  ASSERT_TRUE(engine->MaybeCheckpoint().ok());
  const std::filesystem::path policy_file = run_dir / "checkpoints" / "phase-0-final.binpb";
  checkpoint::Checkpoint policy;
  ASSERT_TRUE(ReadProtoFile(policy_file, &policy).ok()) << policy_file;
  EXPECT_EQ(policy.schedule().phase(), 0);
  EXPECT_TRUE(policy.schedule().malfunctions_in_force().empty());
  // The tested policy is version 1, the one the test is pinned to, although the networks moved on since.
  EXPECT_EQ(policy.weights_version(), 1u);
  ASSERT_EQ(policy.agents_size(), int(engine->team().size()));
  for (int j = 0; j < policy.agents_size(); ++j) {
    const std::vector<float>& tested = first->agents()[j].values();
    const auto& kept = policy.agents(j).prediction();
    ASSERT_EQ(size_t(kept.size()), tested.size());
    EXPECT_TRUE(std::equal(kept.begin(), kept.end(), tested.begin())) << "agent " << j;
    const auto& now = engine->team()[j].prediction.network().parameters();
    EXPECT_FALSE(std::equal(kept.begin(), kept.end(), now.data())) << "agent " << j << ": no update ran";
  }
  // Written once per phase, and invisible to resuming and pruning: those see ckpt-*.binpb only.
  std::filesystem::remove(policy_file);
  ASSERT_TRUE(engine->MaybeCheckpoint().ok());
  EXPECT_FALSE(std::filesystem::exists(policy_file));
  ASSERT_TRUE(engine->SavePolicy(policy_file).ok());
  auto written = engine->WriteCheckpoint();
  ASSERT_TRUE(written.ok()) << written.status().ToString();
  ASSERT_TRUE(PruneCheckpoints(run_dir / "checkpoints", 1).ok());
  EXPECT_TRUE(std::filesystem::exists(policy_file));
  EXPECT_EQ(LatestCheckpoint(run_dir / "checkpoints").value(), *written);
  std::filesystem::remove_all(run_dir);
}

// Issue 22: the phase policy file was written a version or two after the one its final test measured,
// because updates (and publications) go on during the test from the data already inserted.
TEST(LearnerEngineTest, ThePhasePolicyFileIsTheVersionItsFinalTestIsPinnedToWhateverIsPublishedMeanwhile) {
  const auto run_dir = TempRunDir("phase_policy_version");
  auto config = FinalTestThenMalfunctionAtEpisode5();
  config.mutable_evaluation()->set_stalled_round_timeout_s(10);
  auto engine = MakeEngine(config, run_dir);
  ASSERT_TRUE(engine->MaybeWeights());
  Rng rng(7);
  uint64_t sequence = 0;
  auto publish_next = [&] {  // 5 updates, then the next version
    for (int b = 0; b < 5; ++b) {
      const int steps = sequence == 0 ? 140 : 10;  // the first past the warm-up
      EXPECT_EQ(engine->Ingest(MakeBatch(engine->config_hash(), 0, sequence++, steps, rng)), std::nullopt);
    }
    return engine->MaybeWeights();
  };
  ASSERT_TRUE(publish_next());  // version 2
  for (int e = 0; e < 5; ++e) ASSERT_TRUE(engine->OnEpisode(MakeTrainReport(0, 1.0f)));
  const EvalRequest test = engine->ControlState().eval_request();
  ASSERT_EQ(test.pinned_version(), 2u);
  const auto v3 = publish_next();  // published while the test runs
  ASSERT_TRUE(v3);
  ASSERT_EQ(v3->version(), 3u);
  ASSERT_TRUE(engine->MaybeCheckpoint().ok());
  const std::filesystem::path policy_file = run_dir / "checkpoints" / "phase-0-final.binpb";
  checkpoint::Checkpoint policy;
  ASSERT_TRUE(ReadProtoFile(policy_file, &policy).ok());
  EXPECT_EQ(policy.weights_version(), test.pinned_version());
  EXPECT_EQ(policy.counters().global_episodes(), 0) << "version 2 was published before the 5 episodes";
  EXPECT_FALSE(std::equal(policy.agents(0).prediction().begin(), policy.agents(0).prediction().end(),
                          v3->agents()[0].values().begin()));

  // Nobody runs it: version 2 is published again (lockstep: the round keeps its id); the file stays version 2's.
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(engine->ReissueStalledEvalRound(t0));
  EXPECT_FALSE(engine->ReissueStalledEvalRound(t0 + std::chrono::seconds(11)));
  const EvalRequest again = engine->ControlState().eval_request();
  EXPECT_EQ(again.round_id(), test.round_id());
  ASSERT_EQ(again.pinned_version(), 2u);
  const std::optional<Params> republished = engine->TakeRepublication();
  ASSERT_TRUE(republished);
  EXPECT_EQ(republished->version(), 2u);
  ASSERT_TRUE(engine->MaybeCheckpoint().ok());
  ASSERT_TRUE(ReadProtoFile(policy_file, &policy).ok());
  EXPECT_EQ(policy.weights_version(), 2u);
  for (int j = 0; j < policy.agents_size(); ++j) {
    EXPECT_TRUE(std::equal(policy.agents(j).prediction().begin(), policy.agents(j).prediction().end(),
                           republished->agents()[j].values().begin()))
        << "agent " << j;
  }
  // The test's result is version 2's; the phase then ends.
  ASSERT_TRUE(engine->OnEpisode(MakeEvalReport(again.round_id(), 2, 5.0f, false)));
  ASSERT_TRUE(engine->OnEpisode(MakeEvalReport(again.round_id(), 2, 7.0f, false)));
  EXPECT_EQ(engine->Stats().final_tests_done, 1);
  EXPECT_EQ(engine->Stats().last_eval->request.pinned_version, 2u);
  engine.reset();
  std::filesystem::remove_all(run_dir);
}

// Issue 30: after an eval actor was killed, its round was issued again with later weights and the rounds that
// fell due meanwhile disappeared without a word. Now a round keeps the version it was pinned to when it fell due,
// also when it is issued again, the learner publishes that version again for the restarted eval actor, and a
// round that could not run is listed in eval_missed.csv.
TEST(LearnerEngineTest, AStalledRoundIsIssuedAgainWithItsOwnVersionPublishedAgainAndNoRoundGoesMissingSilently) {
  const auto run_dir = TempRunDir("eval_stall");
  // A round of 3 episodes every 4 training episodes, publish every 5 updates; not lockstep, where the hold on
  // publishing after a republication applies.
  auto config = SmallConfig("learner { lockstep: false }");
  config.mutable_evaluation()->set_stalled_round_timeout_s(10);
  auto engine = MakeEngine(config, run_dir);
  const std::optional<Params> v1 = engine->MaybeWeights();  // version 1 at episode 0
  ASSERT_TRUE(v1);
  Rng rng(5);
  uint64_t sequence = 0;
  auto train_and_publish = [&] {
    for (int b = 0; b < 5; ++b) {
      const int steps = sequence == 0 ? 140 : 10;  // the first past the warm-up
      EXPECT_EQ(engine->Ingest(MakeBatch(engine->config_hash(), 0, sequence++, steps, rng)), std::nullopt);
    }
    engine->RunPendingUpdates(1000);
    const auto params = engine->MaybeWeights();
    return params ? params->version() : 0;
  };
  for (int e = 0; e < 4; ++e) ASSERT_TRUE(engine->OnEpisode(MakeTrainReport(0, 1.0f)));
  const EvalRequest stalled = engine->ControlState().eval_request();
  ASSERT_EQ(stalled.round_id(), 1u);
  ASSERT_EQ(stalled.pinned_version(), 1u);
  EXPECT_FALSE(engine->TakeRepublication()) << "version 1 is the newest: rqf/params holds it";
  // Training goes on; versions 2 and 3 are published at episodes 5 and 6; nobody runs round 1.
  ASSERT_TRUE(engine->OnEpisode(MakeTrainReport(0, 1.0f)));
  ASSERT_EQ(train_and_publish(), 2u);
  ASSERT_TRUE(engine->OnEpisode(MakeTrainReport(0, 1.0f)));
  ASSERT_EQ(train_and_publish(), 3u);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(engine->ReissueStalledEvalRound(t0));
  EXPECT_FALSE(engine->ReissueStalledEvalRound(t0 + std::chrono::seconds(9)));
  ASSERT_TRUE(engine->ReissueStalledEvalRound(t0 + std::chrono::seconds(11)));
  const EvalRequest again = engine->ControlState().eval_request();
  EXPECT_EQ(again.round_id(), 2u);
  EXPECT_EQ(again.pinned_version(), 1u) << "the policy of episode 4, not a later one";
  // Version 1 is published again, with version 1's values, once.
  const auto start = std::chrono::steady_clock::now();
  const std::optional<Params> republished = engine->TakeRepublication();
  ASSERT_TRUE(republished);
  EXPECT_EQ(republished->version(), 1u);
  for (size_t j = 0; j < v1->agents().size(); ++j) EXPECT_EQ(republished->agents()[j].values(), v1->agents()[j].values());
  EXPECT_FALSE(engine->TakeRepublication());
  // It stays rqf/params' last sample until the round has an episode (or 2 s pass).
  const uint64_t held = train_and_publish();
  if (std::chrono::steady_clock::now() - start < std::chrono::milliseconds(1500)) {
    EXPECT_EQ(held, 0u);
  }
  ASSERT_TRUE(engine->OnEpisode(MakeEvalReport(2, 1, 0.0f, false)));
  if (held == 0) {
    const std::optional<Params> v4 = engine->MaybeWeights();
    ASSERT_TRUE(v4) << "the round's episode ends the hold";
    EXPECT_EQ(v4->version(), 4u);
  }

  // Rounds due at 8 and 12 fall due while round 2 runs: the one of 8 is replaced by the one of 12, and listed.
  for (int e = 0; e < 6; ++e) ASSERT_TRUE(engine->OnEpisode(MakeTrainReport(0, 1.0f)));
  ASSERT_EQ(train_and_publish(), 5u);
  for (int e = 0; e < 2; ++e) ASSERT_TRUE(engine->OnEpisode(MakeTrainReport(0, 1.0f)));  // episode 14
  for (int e = 1; e < 3; ++e) ASSERT_TRUE(engine->OnEpisode(MakeEvalReport(2, 1, 10.0f * float(e), false)));
  EXPECT_EQ(engine->Stats().eval_rounds_done, 1);
  const EvalRequest next = engine->ControlState().eval_request();
  EXPECT_EQ(next.round_id(), 3u);
  EXPECT_EQ(next.pinned_version(), 4u) << "the version at hand at episode 12, not the newest (5)";
  EXPECT_EQ(engine->Stats().eval_rounds_missed, 1);
  EXPECT_EQ(engine->Stats().eval_rounds_reissued, 1);
  EXPECT_EQ(engine->Stats().weights_republished, 1);

  ASSERT_TRUE(engine->FlushMetrics().ok());
  const auto eval = ReadLines(run_dir / "eval.csv");
  ASSERT_EQ(eval.size(), 2u);
  EXPECT_EQ(eval[0].substr(eval[0].size() - 22), ",phase,weights_episode");
  // round 2 (the re-issue of round 1): filed at episode 4, version 1, whose weights are of episode 0.
  EXPECT_EQ(eval[1].substr(0, 6), "2,4,1,");
  EXPECT_EQ(eval[1].substr(eval[1].size() - 2), ",0");
  const auto missed = ReadLines(run_dir / "eval_missed.csv");
  ASSERT_EQ(missed.size(), 2u);
  EXPECT_EQ(missed[0], "global_episode,version,reason");
  EXPECT_EQ(missed[1].substr(0, 4), "8,4,");
  EXPECT_NE(missed[1].find("episode 12"), std::string::npos) << missed[1];

  // A checkpoint while round 3 runs; round 3 finishes after it; the learner dies and resumes from it.
  // eval.csv keeps round 2's row (one round done, but its id is 2), drops round 3's (written after the
  // checkpoint), and round 3 is listed as missed; the next round's id is 4, not one that eval.csv has had.
  const StatusOr<std::filesystem::path> checkpoint = engine->WriteCheckpoint();
  ASSERT_TRUE(checkpoint.ok()) << checkpoint.status().ToString();
  for (int e = 0; e < 3; ++e) ASSERT_TRUE(engine->OnEpisode(MakeEvalReport(3, 4, 7.0f, false)));
  EXPECT_EQ(engine->Stats().eval_rounds_done, 2);
  ASSERT_TRUE(engine->FlushMetrics().ok());
  ASSERT_EQ(ReadLines(run_dir / "eval.csv").size(), 3u);
  engine.reset();
  auto resumed = MakeEngine(config, run_dir);
  ASSERT_TRUE(resumed->Restore(*checkpoint).ok());
  ASSERT_TRUE(resumed->FlushMetrics().ok());
  const auto eval_after = ReadLines(run_dir / "eval.csv");
  ASSERT_EQ(eval_after.size(), 2u);
  EXPECT_EQ(eval_after[1].substr(0, 6), "2,4,1,");
  const auto missed_after = ReadLines(run_dir / "eval_missed.csv");
  ASSERT_EQ(missed_after.size(), 3u);
  EXPECT_EQ(missed_after[2].substr(0, 5), "12,4,");
  EXPECT_NE(missed_after[2].find("resumed from a checkpoint"), std::string::npos) << missed_after[2];
  EXPECT_EQ(resumed->Stats().eval_rounds_done, 1);
  for (int e = 0; e < 4; ++e)
    ASSERT_TRUE(resumed->OnEpisode(MakeTrainReport(0, 1.0f)));  // episode 18: due at 16
  (void)resumed->MaybeWeights();                                // the resumed learner's first publication
  const EvalRequest after_resume = resumed->ControlState().eval_request();
  EXPECT_EQ(after_resume.round_id(), 4u);
  resumed.reset();
  std::filesystem::remove_all(run_dir);
}

// Issue 30: a learner fed by rqf-replay --pace lockstep issued its round again after every stall, under a new id,
// so the recorded eval episodes (which carry the recorded id) no longer counted and it never ended. In lockstep a
// stalled round keeps its id, and the recorded episodes complete it.
TEST(LearnerEngineTest, InLockstepAStalledRoundKeepsItsIdSoTheRecordedEpisodesStillCompleteIt) {
  auto config = SmallConfig();  // lockstep
  config.mutable_evaluation()->set_stalled_round_timeout_s(10);
  auto engine = MakeEngine(config);
  ASSERT_TRUE(engine->MaybeWeights());
  for (int e = 0; e < 4; ++e) ASSERT_TRUE(engine->OnEpisode(MakeTrainReport(0, 1.0f)));
  ASSERT_EQ(engine->ControlState().eval_request().round_id(), 1u);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(engine->ReissueStalledEvalRound(t0));
  EXPECT_FALSE(engine->ReissueStalledEvalRound(t0 + std::chrono::seconds(11)));
  EXPECT_EQ(engine->ControlState().eval_request().round_id(), 1u);
  const std::optional<Params> again = engine->TakeRepublication();  // for an eval actor that lost it
  ASSERT_TRUE(again);
  EXPECT_EQ(again->version(), 1u);
  for (int e = 0; e < 3; ++e) ASSERT_TRUE(engine->OnEpisode(MakeEvalReport(1, 1, 1.0f, false)));
  EXPECT_EQ(engine->Stats().eval_rounds_done, 1);
  EXPECT_EQ(engine->Stats().eval_rounds_reissued, 0);
}

TEST(LearnerEngineTest, StopsAtTheTotalEpisodesAfterTheFinalTest) {
  auto engine = MakeEngine(SmallConfig("evaluation { every_episodes: 0 final_test_episodes: 1 }"));
  ASSERT_TRUE(engine->MaybeWeights());
  for (int e = 0; e < 20; ++e) ASSERT_TRUE(engine->OnEpisode(MakeTrainReport(e % 2, 1.0f)));
  Control control = engine->ControlState();
  EXPECT_FALSE(control.stop());
  EXPECT_EQ(TotalCredit(control), 0);
  ASSERT_TRUE(engine->OnEpisode(MakeEvalReport(control.eval_request().round_id(), 1, 3.0f, false)));
  control = engine->ControlState();
  EXPECT_TRUE(control.stop());
  EXPECT_EQ(control.phase(), kPhaseDone);
  EXPECT_TRUE(engine->done());
}

TEST(LearnerEngineTest, PublishesWeightsEveryKUpdatesWithIncreasingVersions) {
  auto engine = MakeEngine(SmallConfig());  // publish every 5 updates
  Rng rng(4);
  auto first = engine->MaybeWeights();
  ASSERT_TRUE(first);
  EXPECT_EQ(first->version(), 1u);
  EXPECT_EQ(first->run_id(), kRunId);
  ASSERT_EQ(first->agents().size(), 4u);
  EXPECT_EQ(first->agents()[0].layer_sizes(), (std::vector<uint32_t>{42, 32, 6}));
  EXPECT_EQ(int64_t(first->agents()[0].values().size()),
            engine->team()[0].prediction.network().num_parameters());
  EXPECT_FALSE(engine->MaybeWeights());
  ASSERT_EQ(engine->Ingest(MakeBatch(engine->config_hash(), 0, 0, 140, rng)), std::nullopt);  // 4 updates
  EXPECT_FALSE(engine->MaybeWeights());
  ASSERT_EQ(engine->Ingest(MakeBatch(engine->config_hash(), 0, 1, 10, rng)), std::nullopt);  // the 5th
  auto second = engine->MaybeWeights();
  ASSERT_TRUE(second);
  EXPECT_EQ(second->version(), 2u);
  EXPECT_EQ(second->update_count(), 5u);
  EXPECT_NE(second->agents()[0].values(), first->agents()[0].values());
}

TEST(LearnerEngineTest, WritesTrainAndLearnerCsvsWithHeadersAndOneRowPerEpisodeOrPeriod) {
  const auto run_dir = TempRunDir("csv");
  {
    auto engine = MakeEngine(SmallConfig(), run_dir);
    const auto stream = MakeStream(engine->config_hash(), 40, 5);  // 1000 env steps, 10 episodes
    Feed(*engine, stream, 0, stream.size());
    EXPECT_EQ(engine->Stats().updates, 90);
  }
  const auto train = ReadLines(run_dir / "train.csv");
  ASSERT_EQ(train.size(), 11u);
  EXPECT_EQ(train[0],
            "global_episode,actor,return,length,flipped,r_stable,r_forward,r_control,r_flip_penalty,"
            "epsilon,policy_version,malfunction,phase");
  EXPECT_EQ(train[1].substr(0, 4), "1,0,");
  EXPECT_EQ(train[10].substr(0, 5), "10,1,");
  const auto learner = ReadLines(run_dir / "learner.csv");
  ASSERT_EQ(learner.size(), 1u + 9u);  // a row every 10 updates
  EXPECT_EQ(
      learner[0].rfind("updates,env_steps,replay_size,loss,mean_q,mean_abs_td,grad_norm,c_0,c_1,c_2,c_3,q_0,q_1,q_2,"
                       "q_3,target_max_0,target_max_1,target_max_2,target_max_3,greedy_a2_0,greedy_a2_1,greedy_a2_2,"
                       "greedy_a2_3,greedy_sat_0,greedy_sat_1,greedy_sat_2,greedy_sat_3,applied_0,applied_1,applied_2,"
                       "applied_3,updates_per_s,",
                       0),
      0u);
  EXPECT_NE(learner[0].find("rejected_foreign_run"), std::string::npos);
  EXPECT_EQ(learner[1].substr(0, 11), "10,200,200,");
  std::filesystem::remove_all(run_dir);
}

TEST(LearnerEngineTest, LockstepRunsAreBitIdenticalForTheSameInputsAndSeed) {
  const config::RunConfig config = SmallConfig();
  auto a = MakeEngine(config);
  auto b = MakeEngine(config);
  const auto stream = MakeStream(a->config_hash(), 60, 6);
  Feed(*a, stream, 0, stream.size());
  Feed(*b, stream, 0, stream.size());
  EXPECT_EQ(a->Stats().updates, 140);
  ExpectSameTeam(*a, *b);
  // Another seed gives other weights: the comparison is not vacuous.
  auto c = MakeEngine(SmallConfig("run { seed: 4 }"));
  const auto stream_c = MakeStream(c->config_hash(), 60, 6);
  Feed(*c, stream_c, 0, stream_c.size());
  EXPECT_FALSE(a->team()[0].prediction.network().parameters() ==
               c->team()[0].prediction.network().parameters());
}

TEST(LearnerEngineTest, CheckpointThenRestoreThenContinueEqualsRunningStraightThrough) {
  const auto run_dir = TempRunDir("ckpt");
  const config::RunConfig config = SmallConfig(R"pb(
    schedule {
      event {
        at_episode: 6
        malfunction { agent: 3 mode: ZERO_ACTION }
        graph { preset: PAPER_AFTER agent: 3 }
      }
    }
  )pb");
  auto straight = MakeEngine(config);
  const auto stream = MakeStream(straight->config_hash(), 80, 7);
  const size_t half = stream.size() / 2;
  Feed(*straight, stream, 0, stream.size());

  std::filesystem::path checkpoint;
  {
    auto first = MakeEngine(config, run_dir, /*snapshot_replay=*/true);
    ASSERT_TRUE(first->MaybeWeights());
    Feed(*first, stream, 0, half);
    auto written = first->WriteCheckpoint();
    ASSERT_TRUE(written.ok()) << written.status().ToString();
    checkpoint = *written;
    // The process "dies" here, after more inputs that the checkpoint does not hold.
    Feed(*first, stream, half, half + 10);
  }
  auto resumed = MakeEngine(config, run_dir, /*snapshot_replay=*/true);
  const Status restored = resumed->Restore(checkpoint);
  ASSERT_TRUE(restored.ok()) << restored.ToString();
  const LearnerStats at_checkpoint = resumed->Stats();
  EXPECT_GT(at_checkpoint.updates, 0);
  EXPECT_GT(at_checkpoint.global_episodes, 6);
  EXPECT_EQ(at_checkpoint.phase, 1);
  EXPECT_EQ(resumed->ControlState().malfunctions().size(), 1u);
  // A resumed learner publishes at once, with the version after the checkpoint's.
  auto weights = resumed->MaybeWeights();
  ASSERT_TRUE(weights);
  EXPECT_GT(weights->version(), 1u);
  Feed(*resumed, stream, half, stream.size());

  ExpectSameTeam(*straight, *resumed);
  const LearnerStats a = straight->Stats(), b = resumed->Stats();
  EXPECT_EQ(a.updates, b.updates);
  EXPECT_EQ(a.env_steps, b.env_steps);
  EXPECT_EQ(a.global_episodes, b.global_episodes);
  EXPECT_EQ(a.replay_size, b.replay_size);
  // train.csv has each episode once: the rows the dead process wrote after the checkpoint were dropped.
  resumed.reset();
  const auto train = ReadLines(run_dir / "train.csv");
  EXPECT_EQ(int64_t(train.size()), 1 + a.global_episodes);
  for (size_t i = 1; i < train.size(); ++i)
    EXPECT_EQ(train[i].substr(0, train[i].find(',')), std::to_string(i));
  std::filesystem::remove_all(run_dir);
}

TEST(LearnerEngineTest, TheTrainingEpisodeOfEachPublishedVersionSurvivesAResume) {
  // An evaluation round pinned to a version published before the resume is filed under that version's
  // episode (eval.csv's weights_episode), which only the checkpoint can tell the resumed learner.
  const auto run_dir = TempRunDir("version_episodes");
  const config::RunConfig config = SmallConfig();
  std::map<uint64_t, int64_t> published;
  std::filesystem::path written_path;
  {
    auto first = MakeEngine(config, run_dir);
    const auto stream = MakeStream(first->config_hash(), 40, 21);
    for (size_t i = 0; i < stream.size(); i += 8) {
      Feed(*first, stream, i, std::min(stream.size(), i + 8));
      if (auto weights = first->MaybeWeights()) published[weights->version()] = first->Stats().global_episodes;
    }
    ASSERT_GE(published.size(), 3u);
    ASSERT_GT(published.rbegin()->second, 0);
    written_path = first->WriteCheckpoint().value();
  }
  auto read_versions = [](const std::filesystem::path& checkpoint) {
    learner::LearnerSidecar sidecar;
    EXPECT_TRUE(ReadProtoFile(CheckpointPathsFor(checkpoint).sidecar, &sidecar).ok());
    return std::map<uint64_t, int64_t>(sidecar.version_episodes().begin(), sidecar.version_episodes().end());
  };
  EXPECT_EQ(read_versions(written_path), published);
  auto resumed = MakeEngine(config, run_dir);
  ASSERT_TRUE(resumed->Restore(written_path).ok());
  const auto rewritten = resumed->WriteCheckpoint();
  ASSERT_TRUE(rewritten.ok()) << rewritten.status().ToString();
  EXPECT_EQ(read_versions(*rewritten), published);
  std::filesystem::remove_all(run_dir);
}

TEST(LearnerEngineTest, ATwinMinLearnerCheckpointsItsSecondNetworksAndResumesExactly) {
  const auto run_dir = TempRunDir("twin");
  const config::RunConfig config = SmallConfig(R"pb(learner { target: TWIN_MIN })pb");
  auto straight = MakeEngine(config);
  const auto stream = MakeStream(straight->config_hash(), 60, 11);
  const size_t half = stream.size() / 2;
  Feed(*straight, stream, 0, stream.size());
  std::filesystem::path written_path;
  {
    auto first = MakeEngine(config, run_dir, /*snapshot_replay=*/true);
    Feed(*first, stream, 0, half);
    auto written = first->WriteCheckpoint();
    ASSERT_TRUE(written.ok()) << written.status().ToString();
    written_path = *written;
  }
  checkpoint::Checkpoint ckpt;
  ASSERT_TRUE(ReadProtoFile(written_path, &ckpt).ok());
  EXPECT_EQ(ckpt.agents_size(), 4);
  EXPECT_EQ(ckpt.twin_agents_size(), 4);
  EXPECT_NE(ckpt.twin_agents(0).prediction(0), ckpt.agents(0).prediction(0));  // two networks, not one copied
  auto resumed = MakeEngine(config, run_dir, /*snapshot_replay=*/true);
  ASSERT_TRUE(resumed->Restore(written_path).ok());
  Feed(*resumed, stream, half, stream.size());
  // The first networks depend on the second through every target: equal teams mean the twins resumed too.
  EXPECT_GT(resumed->Stats().updates, 0);
  ExpectSameTeam(*straight, *resumed);
  std::filesystem::remove_all(run_dir);
}

TEST(LearnerEngineTest, WithObservationNormalizationItPublishesThePolicyOnRawObservationsAndResumesExactly) {
  const auto run_dir = TempRunDir("normalized");
  const config::RunConfig config = SmallConfig(R"pb(network { observation_normalization: true })pb");
  auto straight = MakeEngine(config);
  const auto stream = MakeStream(straight->config_hash(), 60, 13);
  const size_t half = stream.size() / 2;
  Feed(*straight, stream, 0, stream.size());
  std::filesystem::path written_path;
  Params published;
  {
    auto first = MakeEngine(config, run_dir, /*snapshot_replay=*/true);
    Feed(*first, stream, 0, half);
    auto written = first->WriteCheckpoint();
    ASSERT_TRUE(written.ok()) << written.status().ToString();
    written_path = *written;
    published = first->CurrentWeights();
  }
  checkpoint::Checkpoint ckpt;
  ASSERT_TRUE(ReadProtoFile(written_path, &ckpt).ok());
  ASSERT_EQ(ckpt.agents_size(), 4);
  for (int j = 0; j < 4; ++j) {
    const checkpoint::AgentState& agent = ckpt.agents(j);
    EXPECT_GT(agent.observation_statistics().count(), 100) << "agent " << j;
    // The checkpoint's policy is what the actors were sent: the trained network with the normalisation folded in.
    EXPECT_TRUE(std::equal(agent.prediction().begin(), agent.prediction().end(),
                           published.agents()[size_t(j)].values().begin(), published.agents()[size_t(j)].values().end()));
    ASSERT_EQ(agent.normalized_prediction_size(), agent.prediction_size());
    EXPECT_FALSE(std::equal(agent.prediction().begin(), agent.prediction().end(),
                            agent.normalized_prediction().begin()));
  }
  // The folded policy on raw observations is the trained network on normalised ones.
  const MlpSpec& spec = straight->team()[0].prediction.network().spec();
  Mlp<float> trained(spec), policy(spec);
  std::copy(ckpt.agents(2).normalized_prediction().begin(), ckpt.agents(2).normalized_prediction().end(),
            trained.parameters().data());
  std::copy(ckpt.agents(2).prediction().begin(), ckpt.agents(2).prediction().end(), policy.parameters().data());
  ObservationNormalizer normalizer(4, spec.input_dim);
  const checkpoint::ObservationStatistics& stats = ckpt.agents(2).observation_statistics();
  ASSERT_EQ(normalizer.SetStatistics(2, {.count = stats.count(),
                                         .mean = {stats.mean().begin(), stats.mean().end()},
                                         .m2 = {stats.m2().begin(), stats.m2().end()}}),
            "");
  const Matrix<float> raw = 3 * Matrix<float>::Random(spec.input_dim, 16);
  Matrix<float> normalised = raw;
  normalizer.Normalize(2, &normalised);
  MlpWorkspace<float> on_raw, on_normalised;
  policy.Forward(raw, &on_raw);
  trained.Forward(normalised, &on_normalised);
  EXPECT_LT((on_raw.output() - on_normalised.output()).cwiseAbs().maxCoeff(), 1e-4f);

  auto resumed = MakeEngine(config, run_dir, /*snapshot_replay=*/true);
  const Status restored = resumed->Restore(written_path);
  ASSERT_TRUE(restored.ok()) << restored.ToString();
  Feed(*resumed, stream, half, stream.size());
  EXPECT_GT(resumed->Stats().updates, 0);
  ExpectSameTeam(*straight, *resumed);
  const Params a = straight->CurrentWeights(), b = resumed->CurrentWeights();
  EXPECT_EQ(a.agents()[0].values(), b.agents()[0].values());
  std::filesystem::remove_all(run_dir);
}

TEST(LearnerEngineTest, ResumingWithoutAReplaySnapshotContinuesTheCountersAndWarmsUpAgain) {
  const auto run_dir = TempRunDir("noreplay");
  const config::RunConfig config = SmallConfig();
  std::filesystem::path checkpoint;
  int64_t updates = 0;
  {
    auto first = MakeEngine(config, run_dir);
    const auto stream = MakeStream(first->config_hash(), 20, 8);
    Feed(*first, stream, 0, stream.size());
    updates = first->Stats().updates;
    auto written = first->WriteCheckpoint();
    ASSERT_TRUE(written.ok()) << written.status().ToString();
    checkpoint = *written;
  }
  auto resumed = MakeEngine(config, run_dir);
  ASSERT_TRUE(resumed->RestoreLatest().ok());
  EXPECT_EQ(resumed->Stats().updates, updates);
  EXPECT_EQ(resumed->Stats().env_steps, 500);
  EXPECT_EQ(resumed->Stats().replay_size, 0);
  Rng rng(9);
  // Actor 0 continues its sequence (the ledger was checkpointed): 100 env steps of warm-up again.
  ASSERT_EQ(resumed->Ingest(MakeBatch(resumed->config_hash(), 0, 10, 100, rng)), std::nullopt);
  EXPECT_EQ(resumed->Stats().updates, updates);
  ASSERT_EQ(resumed->Ingest(MakeBatch(resumed->config_hash(), 0, 11, 20, rng)), std::nullopt);
  EXPECT_EQ(resumed->Stats().updates, updates + 2);
  EXPECT_EQ(resumed->Ingest(MakeBatch(resumed->config_hash(), 0, 3, 20, rng)),
            RejectReason::kDuplicateSequence);
  std::filesystem::remove_all(run_dir);
}

TEST(LearnerEngineTest, RefusesACheckpointOfAnotherConfig) {
  const auto run_dir = TempRunDir("other");
  std::filesystem::path checkpoint;
  {
    auto first = MakeEngine(SmallConfig(), run_dir);
    auto written = first->WriteCheckpoint();
    ASSERT_TRUE(written.ok());
    checkpoint = *written;
  }
  auto other = MakeEngine(SmallConfig("learner { tau: 0.5 }"));
  const Status status = other->Restore(checkpoint);
  EXPECT_EQ(status.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(status.message().find("config hash"), std::string::npos) << status.message();
  std::filesystem::remove_all(run_dir);
}

TEST(LearnerEngineTest, ActorThreadsAndALearnerThreadKeepTheRatioAndLoseNothing) {
  // The in-process wiring: actor threads ingest while obeying their credit, one learner thread updates.
  auto engine = MakeEngine(SmallConfig("learner { lockstep: false } actors { num_train_actors: 3 }"));
  constexpr int kActors = 3, kBatches = 40, kSteps = 25;
  std::atomic<int> finished{0};
  std::atomic<int64_t> max_lead{0};
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  std::vector<std::thread> actors;
  for (int a = 0; a < kActors; ++a) {
    actors.emplace_back([&, a] {
      Rng rng(100 + a);
      int64_t sent = 0;
      for (int b = 0; b < kBatches && std::chrono::steady_clock::now() < deadline;) {
        const Control control = engine->ControlState();
        uint64_t allowed = 0;
        for (const InsertCredit& credit : control.insert_credit()) {
          if (credit.actor_id() == uint32_t(a)) allowed = credit.env_steps_allowed();
        }
        if (uint64_t(sent) >= allowed) {
          std::this_thread::sleep_for(std::chrono::microseconds(200));
          continue;
        }
        const auto rejected =
            engine->Ingest(MakeBatch(engine->config_hash(), uint32_t(a), uint64_t(b), kSteps, rng));
        EXPECT_EQ(rejected, std::nullopt);
        if (rejected) break;
        sent += kSteps;
        ++b;
      }
      ++finished;
    });
  }
  while (finished.load() < kActors && std::chrono::steady_clock::now() < deadline) {
    engine->WaitForPendingUpdate(std::chrono::milliseconds(5));
    const LearnerStats stats = engine->Stats();  // before catching up: the largest lead
    max_lead = std::max<int64_t>(max_lead.load(), stats.env_steps - 100 - 10 * stats.updates);
    engine->RunPendingUpdates(1000);
  }
  for (std::thread& t : actors) t.join();
  engine->RunPendingUpdates(1000);
  const LearnerStats stats = engine->Stats();
  EXPECT_EQ(stats.env_steps, kActors * kBatches * kSteps);
  EXPECT_EQ(stats.replay_size, kActors * kBatches * kSteps);
  EXPECT_EQ(stats.updates, (kActors * kBatches * kSteps - 100) / 10);
  EXPECT_EQ(stats.rejected_total, 0);
  // The actors never ran further ahead of the updates than the tolerance (100 env steps) plus one batch
  // each (an actor may start a batch with one step of credit) plus the rounding up of the shares.
  EXPECT_LE(max_lead.load(), 100 + kActors * kSteps + kActors);
  EXPECT_GT(max_lead.load(), 0);
}

TEST(LearnerEngineTest, UpdatesUseTheGraphInForceAndTheConfiguredAlgorithm) {
  const auto run_dir = TempRunDir("algorithms");
  const std::string schedule = R"pb(
    schedule {
      event {
        at_episode: 4
        malfunction { agent: 3 mode: ZERO_ACTION }
        graph { preset: PAPER_AFTER agent: 3 }
      }
    }
  )pb";
  std::vector<std::vector<std::string>> c3;  // per algorithm: learner.csv's c_3 column
  std::vector<Vector<float>> weights;
  for (const char* algorithm : {"RQF", "IQF", "SUM"}) {
    std::filesystem::remove_all(run_dir);
    auto engine = MakeEngine(SmallConfig(schedule + "learner { algorithm: " + algorithm + " }"), run_dir);
    const auto stream = MakeStream(engine->config_hash(), 60, 10);  // 15 episodes, 140 updates
    Feed(*engine, stream, 0, stream.size());
    weights.push_back(engine->team()[0].prediction.network().parameters());
    engine.reset();
    const auto lines = ReadLines(run_dir / "learner.csv");
    ASSERT_GT(lines.size(), 2u);
    std::vector<std::string> column;
    for (size_t i = 1; i < lines.size(); ++i) {
      std::vector<std::string> fields;
      std::stringstream row(lines[i]);
      for (std::string field; std::getline(row, field, ',');) fields.push_back(field);
      column.push_back(
          fields.at(10));  // updates,env_steps,replay_size,loss,mean_q,mean_abs_td,grad_norm,c_0..c_3
    }
    c3.push_back(column);
  }
  // RQF: c_3 = 4 under paper_before, 0.4 once the schedule switched to paper_after(3).
  EXPECT_EQ(c3[0].front(), "4");
  EXPECT_EQ(c3[0].back(), "0.4");
  // IQF has no team weights (each agent its own loss); SUM keeps the identity graph.
  EXPECT_EQ(c3[1].front(), "1");
  EXPECT_EQ(c3[1].back(), "1");
  EXPECT_EQ(c3[2].front(), "1");
  EXPECT_EQ(c3[2].back(), "1");
  // Same inputs and seed, different update rules: different weights.
  EXPECT_FALSE(weights[0] == weights[1]);
  EXPECT_FALSE(weights[0] == weights[2]);
  EXPECT_FALSE(weights[1] == weights[2]);
  std::filesystem::remove_all(run_dir);
}

TEST(LearnerEngineTest, RejectsBadOptions) {
  LearnerEngineOptions options;  // no run id
  EXPECT_EQ(LearnerEngine::Create(SmallConfig(), options).status().code(), StatusCode::kInvalidArgument);
  options.run_id = kRunId;
  options.wait_for_train_actors = -1;
  EXPECT_EQ(LearnerEngine::Create(SmallConfig(), options).status().code(), StatusCode::kInvalidArgument);
}

TEST(LearnerEngineTest, RefusesAnUpdateRuleItCannotRunInsteadOfAbortingInAnUpdate) {
  // A config built in code, past the file validator: the top-fraction target with the exact maximiser.
  config::RunConfig config = SmallConfig();
  config.mutable_learner()->set_target(config::LearnerConfig::TOP_FRACTION_MEAN);
  config.mutable_action_maximizer()->mutable_exact_quadratic();
  LearnerEngineOptions options;
  options.run_id = kRunId;
  const auto engine = LearnerEngine::Create(config, options);
  EXPECT_EQ(engine.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(engine.status().message().find("top_fraction_mean needs the random-search maximizer"), std::string::npos)
      << engine.status().message();
}

}  // namespace
}  // namespace rqf
