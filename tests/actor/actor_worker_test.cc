#include "actor/actor_worker.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "common/config/config_defaults.h"
#include "common/config/config_loader.h"
#include "common/config/config_validator.h"
#include "common/rng.h"
#include "idl/episode_report.h"

namespace rqf {
namespace {

constexpr char kRunId[] = "worker-test";
constexpr uint64_t kHash = 0x1234;
// Every loop below stops after this many ticks, far more than any test needs.
constexpr int kMaxTicks = 20000;

// Small networks (16 hidden units, 16 random-search samples) and 20-step episodes, so ticks take
// microseconds.
config::RunConfig TestConfig(const std::string& extra = "") {
  auto parsed = ParseRunConfig(
      R"pb(
        run { name: "worker-test" seed: 5 }
        env { episode_steps: 20 }
        network { hidden_sizes: [ 16 ] }
        action_maximizer { random_search { num_samples: 16 } }
        learner { warmup_env_steps: 10 batch_size: 8 replay_capacity: 1000 }
        evaluation { every_episodes: 4 episodes_per_round: 3 trajectories_to_keep: 1 final_test_episodes: 0 }
        actors { num_train_actors: 1 num_eval_actors: 1 envs_per_actor: 2 steps_per_batch: 5 }
        total_training_episodes: 10
      )pb",
      "test_config");
  EXPECT_TRUE(parsed.ok()) << parsed.status().ToString();
  config::RunConfig config = parsed.value();
  auto more = ParseRunConfig(extra, "test_config_extra");
  EXPECT_TRUE(more.ok()) << more.status().ToString();
  config.MergeFrom(more.value());
  ResolveDefaults(&config);
  const Status valid = ValidateRunConfig(config, "test_config");
  EXPECT_TRUE(valid.ok()) << valid.ToString();
  return config;
}

// Weights of the TestConfig's shape (42 -> 16 -> 6 per agent), small random values from `seed`.
Params MakeParams(uint64_t version, uint64_t seed, const std::string& run_id = kRunId) {
  const std::vector<uint32_t> sizes{42, 16, 6};
  int64_t count = 0;
  for (size_t l = 0; l + 1 < sizes.size(); ++l) count += int64_t(sizes[l]) * sizes[l + 1] + sizes[l + 1];
  Rng rng(seed);
  Params params;
  params.run_id(run_id);
  params.version(version);
  for (int j = 0; j < kNumAgents; ++j) {
    AgentWeights agent;
    agent.layer_sizes(sizes);
    for (int64_t i = 0; i < count; ++i) agent.values().push_back(float(rng.Uniform(-0.3, 0.3)));
    params.agents().push_back(agent);
  }
  return params;
}

Control MakeControl(uint64_t env_steps_allowed, float epsilon = 0.2f) {
  Control control;
  control.run_id(kRunId);
  control.config_hash(kHash);
  control.phase(kPhaseTraining);
  control.epsilon(epsilon);
  control.rate_limited(true);
  InsertCredit credit;
  credit.actor_id(0);
  credit.env_steps_allowed(env_steps_allowed);
  control.insert_credit().push_back(credit);
  return control;
}

Malfunction WireMalfunction(uint32_t agent, uint8_t mode) {
  Malfunction m;
  m.agent(agent);
  m.mode(mode);
  m.sigma(0.0f);
  return m;
}

// Keeps everything it is sent; refuses the first `refusals` sends (back-pressure).
class RecordingSink : public ActorSink {
 public:
  bool Send(const TransitionBatch& batch) override {
    if (refusals > 0) {
      --refusals;
      return false;
    }
    batches.push_back(batch);
    return true;
  }
  bool Send(const EpisodeReport& report) override {
    if (refusals > 0) {
      --refusals;
      return false;
    }
    reports.push_back(report);
    return true;
  }
  int64_t steps() const {
    int64_t n = 0;
    for (const auto& b : batches) n += b.num_steps();
    return n;
  }
  int refusals = 0;
  std::vector<TransitionBatch> batches;
  std::vector<EpisodeReport> reports;
};

std::unique_ptr<ActorWorker> MakeWorker(const config::RunConfig& config, ActorSink* sink,
                                        ActorRole role = ActorRole::kTrain, uint32_t actor_id = 0) {
  ActorWorkerOptions options;
  options.role = role;
  options.actor_id = actor_id;
  options.run_id = kRunId;
  options.config_hash = kHash;
  auto worker = ActorWorker::Create(config, options, sink);
  EXPECT_TRUE(worker.ok()) << worker.status().ToString();
  return std::move(worker).value();
}

// Ticks until `done()` or kMaxTicks; returns the last outcome.
template <typename Done>
TickOutcome TickUntil(ActorWorker& worker, Done done) {
  TickOutcome outcome = TickOutcome::kIdle;
  for (int i = 0; i < kMaxTicks && !done(); ++i) outcome = worker.Tick();
  return outcome;
}

TEST(ActorWorkerTest, WaitsForTheFirstWeightsBeforeActing) {
  RecordingSink sink;
  auto worker = MakeWorker(TestConfig(), &sink);
  ASSERT_TRUE(worker->OfferControl(MakeControl(1000)).ok());
  for (int i = 0; i < 10; ++i) EXPECT_EQ(worker->Tick(), TickOutcome::kWaitingForWeights);
  EXPECT_EQ(worker->stats().env_steps, 0);
  EXPECT_TRUE(sink.batches.empty());

  ASSERT_TRUE(worker->OfferWeights(MakeParams(1, 11)).ok());
  EXPECT_EQ(worker->Tick(), TickOutcome::kStepped);
  EXPECT_EQ(worker->stats().env_steps, 2);  // both envs stepped once
  EXPECT_EQ(worker->stats().acting_version, 1u);
}

TEST(ActorWorkerTest, WaitsForAControlStateBeforeActing) {
  RecordingSink sink;
  auto worker = MakeWorker(TestConfig(), &sink);
  ASSERT_TRUE(worker->OfferWeights(MakeParams(1, 11)).ok());
  EXPECT_EQ(worker->Tick(), TickOutcome::kWaitingForWeights);
  EXPECT_EQ(worker->stats().env_steps, 0);
}

TEST(ActorWorkerTest, NeverSendsMoreEnvStepsThanItsCumulativeCredit) {
  RecordingSink sink;
  auto worker = MakeWorker(TestConfig(), &sink);
  ASSERT_TRUE(worker->OfferWeights(MakeParams(1, 11)).ok());
  ASSERT_TRUE(worker->OfferControl(MakeControl(37)).ok());
  TickOutcome last = TickUntil(*worker, [&] { return worker->stats().credit_pauses >= 3; });
  EXPECT_EQ(last, TickOutcome::kNoCredit);
  // 37 is odd and not a multiple of the batch size: the last step is one env's, and the partial batches
  // were handed over when the credit ran out.
  EXPECT_EQ(sink.steps(), 37);
  EXPECT_EQ(worker->stats().env_steps, 37);
  EXPECT_EQ(worker->stats().steps_sent, 37);

  ASSERT_TRUE(worker->OfferControl(MakeControl(100)).ok());
  const int64_t pauses = worker->stats().credit_pauses;
  TickUntil(*worker, [&] { return worker->stats().credit_pauses > pauses; });
  EXPECT_EQ(sink.steps(), 100);
  for (const TransitionBatch& b : sink.batches) EXPECT_LE(b.num_steps(), 5u);
}

TEST(ActorWorkerTest, SendsNothingToAnActorIdWithoutCredit) {
  RecordingSink sink;
  auto worker = MakeWorker(TestConfig(), &sink, ActorRole::kTrain, /*actor_id=*/3);
  ASSERT_TRUE(worker->OfferWeights(MakeParams(1, 11)).ok());
  ASSERT_TRUE(worker->OfferControl(MakeControl(1000)).ok());  // the credit is for actor 0
  EXPECT_EQ(worker->Tick(), TickOutcome::kNoCredit);
  EXPECT_EQ(sink.steps(), 0);
}

TEST(ActorWorkerTest, BatchesCarryConsecutiveSequenceNumbersVersionRunIdAndHash) {
  RecordingSink sink;
  auto worker = MakeWorker(TestConfig(), &sink);
  ASSERT_TRUE(worker->OfferWeights(MakeParams(1, 11)).ok());
  ASSERT_TRUE(worker->OfferControl(MakeControl(1000)).ok());
  TickUntil(*worker, [&] { return sink.steps() >= 100; });
  ASSERT_TRUE(worker->OfferWeights(MakeParams(2, 12)).ok());
  TickUntil(*worker, [&] { return sink.steps() >= 200; });
  ASSERT_GE(sink.batches.size(), 40u);
  bool saw_version_2 = false;
  for (size_t i = 0; i < sink.batches.size(); ++i) {
    const TransitionBatch& b = sink.batches[i];
    EXPECT_EQ(b.sequence_number(), i);
    EXPECT_EQ(b.run_id(), kRunId);
    EXPECT_EQ(b.config_hash(), kHash);
    EXPECT_EQ(b.actor_id(), 0u);
    EXPECT_EQ(b.num_agents(), 4u);
    EXPECT_EQ(b.obs().size(), size_t(b.num_steps()) * 4 * 42);
    EXPECT_EQ(b.next_obs().size(), b.obs().size());
    EXPECT_EQ(b.actions().size(), size_t(b.num_steps()) * 4 * 2);
    EXPECT_EQ(b.team_reward().size(), b.num_steps());
    EXPECT_TRUE(b.policy_version() == 1 || b.policy_version() == 2);
    if (b.policy_version() == 2) saw_version_2 = true;
    if (saw_version_2) {
      EXPECT_EQ(b.policy_version(), 2u) << "versions never go back";
    }
  }
  EXPECT_TRUE(saw_version_2);
  // 200 steps of 20-step episodes in 2 envs: about 10 train episode reports.
  EXPECT_GE(sink.reports.size(), 8u);
  for (const EpisodeReport& r : sink.reports) {
    EXPECT_EQ(r.role(), kRoleTrain);
    EXPECT_TRUE(r.trajectory_xy().empty());
    EXPECT_GE(r.length(), 1u);
  }
}

TEST(ActorWorkerTest, RejectsWeightsOfAnotherRunOrShapeOrAnOlderVersion) {
  RecordingSink sink;
  auto worker = MakeWorker(TestConfig(), &sink);
  EXPECT_FALSE(worker->OfferWeights(MakeParams(1, 11, "another-run")).ok());
  Params wrong = MakeParams(1, 11);
  wrong.agents()[2].values().pop_back();
  EXPECT_FALSE(worker->OfferWeights(wrong).ok());
  Params layers = MakeParams(1, 11);
  layers.agents()[0].layer_sizes({42, 17, 6});
  EXPECT_FALSE(worker->OfferWeights(layers).ok());
  ASSERT_TRUE(worker->OfferWeights(MakeParams(3, 11)).ok());
  EXPECT_FALSE(worker->OfferWeights(MakeParams(2, 11)).ok());
  EXPECT_FALSE(worker->OfferWeights(MakeParams(3, 11)).ok());
  EXPECT_EQ(worker->stats().weights_rejected, 5);
  EXPECT_EQ(worker->stats().weights_version, 3u);

  Control other = MakeControl(10);
  other.run_id("another-run");
  EXPECT_FALSE(worker->OfferControl(other).ok());
  Control hash = MakeControl(10);
  hash.config_hash(kHash + 1);
  EXPECT_FALSE(worker->OfferControl(hash).ok());
  Control mode = MakeControl(10);
  mode.malfunctions().push_back(WireMalfunction(0, 77));
  EXPECT_FALSE(worker->OfferControl(mode).ok());
  EXPECT_EQ(worker->stats().controls_rejected, 3);
  EXPECT_EQ(worker->Tick(), TickOutcome::kWaitingForWeights) << "no valid control state arrived";
}

// With one env the batches are that env's steps in order; episode ends are where terminal or truncated is
// set.
TEST(ActorWorkerTest, ZeroActionMalfunctionRecordsZerosFromTheNextEpisodeOn) {
  RecordingSink sink;
  auto worker = MakeWorker(TestConfig("actors { envs_per_actor: 1 }"), &sink);
  ASSERT_TRUE(worker->OfferWeights(MakeParams(1, 11)).ok());
  ASSERT_TRUE(worker->OfferControl(MakeControl(1000, /*epsilon=*/1.0f)).ok());
  TickUntil(*worker, [&] { return worker->stats().env_steps >= 7; });  // mid-episode
  Control broken = MakeControl(1000, 1.0f);
  broken.malfunctions().push_back(WireMalfunction(1, kMalfunctionZeroAction));
  ASSERT_TRUE(worker->OfferControl(broken).ok());
  TickUntil(*worker, [&] { return sink.reports.size() >= 4; });

  // Walk the steps in order: episode 0 (started before the control) keeps its agent-1 actions; every
  // later episode records zeros for agent 1 and not for the others.
  int episode = 0;
  int64_t agent1_nonzero_first = 0, agent1_nonzero_later = 0, agent0_nonzero_later = 0, later_steps = 0;
  for (const TransitionBatch& b : sink.batches) {
    for (uint32_t t = 0; t < b.num_steps(); ++t) {
      const float* a = &b.actions()[size_t(t) * 4 * 2];
      const bool agent1_zero = a[2] == 0.0f && a[3] == 0.0f;
      const bool agent0_zero = a[0] == 0.0f && a[1] == 0.0f;
      if (episode == 0) {
        agent1_nonzero_first += !agent1_zero;
      } else {
        agent1_nonzero_later += !agent1_zero;
        agent0_nonzero_later += !agent0_zero;
        ++later_steps;
      }
      if (b.terminal()[t] || b.truncated()[t]) ++episode;
    }
  }
  EXPECT_GE(episode, 3);
  EXPECT_GT(agent1_nonzero_first, 0) << "the episode in progress keeps its malfunctions";
  EXPECT_GT(later_steps, 20);
  EXPECT_EQ(agent1_nonzero_later, 0);
  EXPECT_EQ(agent0_nonzero_later, later_steps);  // uniform random actions are never exactly zero
  EXPECT_FALSE(sink.reports[0].malfunction_in_force());
  EXPECT_TRUE(sink.reports[1].malfunction_in_force());
  EXPECT_EQ(worker->env_malfunction(0, 1), MalfunctionSpec::ZeroAction());
  EXPECT_EQ(worker->env_malfunction(0, 0), MalfunctionSpec::None());
}

TEST(ActorWorkerTest, EvalRoundUsesThePinnedVersionAndReportsTrajectories) {
  RecordingSink sink;
  auto worker = MakeWorker(TestConfig(), &sink, ActorRole::kEval, /*actor_id=*/1);
  ASSERT_TRUE(worker->OfferWeights(MakeParams(1, 11)).ok());
  ASSERT_TRUE(worker->OfferWeights(MakeParams(2, 12)).ok());
  Control control = MakeControl(0);
  ASSERT_TRUE(worker->OfferControl(control).ok());
  EXPECT_EQ(worker->Tick(), TickOutcome::kIdle) << "no round requested";

  control.eval_request().round_id(1);
  control.eval_request().pinned_version(1);  // not the newest version it holds
  control.eval_request().episodes(3);
  ASSERT_TRUE(worker->OfferControl(control).ok());
  TickOutcome last = TickUntil(*worker, [&] { return worker->stats().eval_rounds_run >= 1; });
  EXPECT_EQ(last, TickOutcome::kIdle);
  ASSERT_EQ(sink.reports.size(), 3u);
  for (const EpisodeReport& r : sink.reports) {
    EXPECT_EQ(r.role(), kRoleEval);
    EXPECT_EQ(r.eval_round_id(), 1u);
    EXPECT_EQ(r.policy_version(), 1u);
    EXPECT_EQ(r.actor_id(), 1u);
    EXPECT_GE(r.length(), 1u);
    EXPECT_EQ(r.trajectory_xy().size(), size_t(r.length()) * 2);
    // train.csv's terms: r_stable + r_forward - r_control - r_flip_penalty is the return, flips included.
    const auto& terms = r.reward_terms();
    EXPECT_NEAR(terms.stable() + terms.forward() - terms.control() - terms.flip_penalty(), r.episode_return(),
                1e-3 * std::max(1.0f, std::abs(r.episode_return())));
  }
  EXPECT_TRUE(sink.batches.empty()) << "eval episodes are not training data";
  EXPECT_EQ(worker->Tick(), TickOutcome::kIdle) << "its share of round 1 is done";

  control.eval_request().round_id(2);
  control.eval_request().pinned_version(3);
  ASSERT_TRUE(worker->OfferControl(control).ok());
  for (int i = 0; i < 5; ++i) EXPECT_EQ(worker->Tick(), TickOutcome::kWaitingForPinnedVersion);
  ASSERT_TRUE(worker->OfferWeights(MakeParams(3, 13)).ok());
  TickUntil(*worker, [&] { return worker->stats().eval_rounds_run >= 2; });
  ASSERT_EQ(sink.reports.size(), 6u);
  for (size_t i = 3; i < 6; ++i) {
    EXPECT_EQ(sink.reports[i].eval_round_id(), 2u);
    EXPECT_EQ(sink.reports[i].policy_version(), 3u);
  }
}

TEST(ActorWorkerTest, AnEvalRoundKeepsItsPinnedVersionHoweverManyNewerArriveDuringIt) {
  RecordingSink sink;
  auto worker = MakeWorker(TestConfig(), &sink, ActorRole::kEval, /*actor_id=*/1);
  ASSERT_TRUE(worker->OfferWeights(MakeParams(1, 11)).ok());
  Control control = MakeControl(0);
  control.eval_request().round_id(1);
  control.eval_request().pinned_version(1);
  control.eval_request().episodes(2);
  ASSERT_TRUE(worker->OfferControl(control).ok());
  // 20 newer versions, more than the 16 an eval worker keeps, arrive before the round has begun.
  for (uint64_t v = 2; v <= 21; ++v) ASSERT_TRUE(worker->OfferWeights(MakeParams(v, 10 + v)).ok());
  TickUntil(*worker, [&] { return worker->stats().eval_rounds_run >= 1; });
  EXPECT_EQ(worker->stats().eval_rounds_waited_for_older_version, 0);
  ASSERT_EQ(sink.reports.size(), 2u);
  for (const EpisodeReport& r : sink.reports) EXPECT_EQ(r.policy_version(), 1u);
}

// Issue 30: a restarted eval actor holds only versions newer than the one its round pins. It waits (it used to
// give the round up, and the learner issued it again with later weights); the learner publishes the pinned
// version again, and the worker takes that older version -- only that one -- and runs the round with it.
TEST(ActorWorkerTest, AnEvalWorkerWaitsForAnOlderPinnedVersionAndTakesItWhenPublishedAgain) {
  RecordingSink sink;
  auto worker = MakeWorker(TestConfig(), &sink, ActorRole::kEval, /*actor_id=*/1);
  ASSERT_TRUE(worker->OfferWeights(MakeParams(5, 15)).ok());
  Control control = MakeControl(0);
  control.eval_request().round_id(3);
  control.eval_request().pinned_version(2);
  control.eval_request().episodes(2);
  ASSERT_TRUE(worker->OfferControl(control).ok());
  for (int i = 0; i < 5; ++i) EXPECT_EQ(worker->Tick(), TickOutcome::kWaitingForPinnedVersion);
  EXPECT_EQ(worker->stats().eval_rounds_waited_for_older_version, 1);
  EXPECT_EQ(worker->stats().eval_rounds_run, 0);

  EXPECT_FALSE(worker->OfferWeights(MakeParams(1, 11)).ok()) << "an older version the round does not pin";
  ASSERT_TRUE(worker->OfferWeights(MakeParams(2, 12)).ok());
  TickUntil(*worker, [&] { return worker->stats().eval_rounds_run >= 1; });
  ASSERT_EQ(sink.reports.size(), 2u);
  for (const EpisodeReport& r : sink.reports) {
    EXPECT_EQ(r.eval_round_id(), 3u);
    EXPECT_EQ(r.policy_version(), 2u);
  }
  EXPECT_EQ(worker->stats().pinned_versions_received_again, 1);
  EXPECT_EQ(worker->stats().weights_version, 5u) << "the newest version held is still 5";
  EXPECT_FALSE(worker->OfferWeights(MakeParams(4, 14)).ok()) << "newer than the pinned, older than the newest";
}

// A learner resumed from a checkpoint knows only the env steps of its checkpoint and publishes versions
// from the checkpoint's on: the worker counts its credit from what the new learner has received, and
// accepts the new learner's (lower) versions.
TEST(ActorWorkerTest, FollowsANewLearnerWithItsCreditCountAndItsLowerWeightsVersions) {
  RecordingSink sink;
  auto worker = MakeWorker(TestConfig(), &sink);
  ASSERT_TRUE(worker->OfferWeights(MakeParams(7, 11)).ok());
  ASSERT_TRUE(worker->OfferControl(MakeControl(60)).ok());
  TickUntil(*worker, [&] { return worker->stats().credit_pauses >= 1; });
  ASSERT_EQ(sink.steps(), 60);

  // The old learner's lower version is refused...
  EXPECT_FALSE(worker->OfferWeights(MakeParams(5, 12)).ok());
  // ... the new learner's is not. It has 40 of the 60 env steps, and grants 30 more: 70 allowed.
  worker->OnNewLearner();
  ASSERT_TRUE(worker->OfferWeights(MakeParams(5, 12)).ok());
  Control control = MakeControl(70);
  control.insert_credit()[0].env_steps_received(40);
  ASSERT_TRUE(worker->OfferControl(control).ok());
  const int64_t pauses = worker->stats().credit_pauses;
  TickUntil(*worker, [&] { return worker->stats().credit_pauses > pauses; });
  EXPECT_EQ(sink.steps(), 60 + 30) << "the credit counted from the new learner's 40, not the 60 sent";
  EXPECT_EQ(worker->stats().acting_version, 5u);
  EXPECT_EQ(worker->stats().learners_seen, 1);
  EXPECT_EQ(sink.batches.back().policy_version(), 5u);
}

TEST(ActorWorkerTest, EvalWorkerRunsARoundIdAgainForANewLearner) {
  RecordingSink sink;
  auto worker = MakeWorker(TestConfig(), &sink, ActorRole::kEval, /*actor_id=*/1);
  ASSERT_TRUE(worker->OfferWeights(MakeParams(4, 11)).ok());
  Control control = MakeControl(0);
  control.eval_request().round_id(2);
  control.eval_request().pinned_version(4);
  control.eval_request().episodes(3);
  ASSERT_TRUE(worker->OfferControl(control).ok());
  TickUntil(*worker, [&] { return worker->stats().eval_rounds_run >= 1; });
  ASSERT_EQ(sink.reports.size(), 3u);

  // The resumed learner issues round 2 again, pinned to its own version 4 (other weights than the old 4).
  worker->OnNewLearner();
  ASSERT_TRUE(worker->OfferControl(control).ok());
  for (int i = 0; i < 5; ++i) EXPECT_EQ(worker->Tick(), TickOutcome::kWaitingForWeights) << "old weights dropped";
  ASSERT_TRUE(worker->OfferWeights(MakeParams(4, 99)).ok());
  TickUntil(*worker, [&] { return worker->stats().eval_rounds_run >= 2; });
  ASSERT_EQ(sink.reports.size(), 6u);
  for (size_t i = 3; i < 6; ++i) EXPECT_EQ(sink.reports[i].eval_round_id(), 2u);
}

TEST(ActorWorkerTest, EvalWorkersSplitARoundsEpisodes) {
  const config::RunConfig config = TestConfig("actors { num_eval_actors: 2 }");
  RecordingSink sink0, sink1;
  ActorWorkerOptions options;
  options.role = ActorRole::kEval;
  options.run_id = kRunId;
  options.config_hash = kHash;
  options.actor_id = 1;
  options.eval_index = 0;
  auto first = ActorWorker::Create(config, options, &sink0);
  options.actor_id = 2;
  options.eval_index = 1;
  auto second = ActorWorker::Create(config, options, &sink1);
  ASSERT_TRUE(first.ok() && second.ok());
  Control control = MakeControl(0);
  control.eval_request().round_id(1);
  control.eval_request().pinned_version(1);
  control.eval_request().episodes(5);
  for (ActorWorker* w : {first.value().get(), second.value().get()}) {
    ASSERT_TRUE(w->OfferWeights(MakeParams(1, 11)).ok());
    ASSERT_TRUE(w->OfferControl(control).ok());
    TickUntil(*w, [&] { return w->stats().eval_rounds_run >= 1; });
  }
  EXPECT_EQ(sink0.reports.size(), 3u);
  EXPECT_EQ(sink1.reports.size(), 2u);
}

TEST(ActorWorkerTest, RetriesARefusedBatchAndKeepsTheOrder) {
  RecordingSink sink;
  sink.refusals = 4;
  auto worker = MakeWorker(TestConfig(), &sink);
  ASSERT_TRUE(worker->OfferWeights(MakeParams(1, 11)).ok());
  ASSERT_TRUE(worker->OfferControl(MakeControl(60)).ok());
  TickUntil(*worker, [&] { return worker->stats().credit_pauses >= 2; });
  EXPECT_EQ(worker->stats().back_pressure_refusals, 4);
  EXPECT_EQ(sink.steps(), 60);
  for (size_t i = 0; i < sink.batches.size(); ++i) EXPECT_EQ(sink.batches[i].sequence_number(), i);
}

TEST(ActorWorkerTest, StopsWhenTheControlSaysStop) {
  RecordingSink sink;
  auto worker = MakeWorker(TestConfig(), &sink);
  ASSERT_TRUE(worker->OfferWeights(MakeParams(1, 11)).ok());
  Control control = MakeControl(1000);
  control.stop(true);
  ASSERT_TRUE(worker->OfferControl(control).ok());
  std::atomic<bool> cancel{false};
  const auto start = std::chrono::steady_clock::now();
  worker->Run(cancel);  // returns at once: stop
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
  EXPECT_EQ(worker->stats().env_steps, 0);
}

// Waiting for credit, the worker sleeps until a control state wakes it, not until its idle wait (30 s here, so
// that a worker that is never woken still ends the test in bounded time, and fails it).
TEST(ActorWorkerTest, AWorkerWaitingForCreditActsAsSoonAsNewCreditArrives) {
  RecordingSink sink;
  auto worker = MakeWorker(TestConfig(), &sink);
  ASSERT_TRUE(worker->OfferWeights(MakeParams(1, 11)).ok());
  ASSERT_TRUE(worker->OfferControl(MakeControl(60)).ok());
  std::atomic<bool> cancel{false};
  constexpr auto kIdleWait = std::chrono::seconds(30);
  std::thread acting([&] { worker->Run(cancel, kIdleWait); });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  auto wait_for_steps = [&](int64_t steps) {
    while (worker->stats().env_steps < steps && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return worker->stats().env_steps;
  };
  EXPECT_EQ(wait_for_steps(60), 60);
  ASSERT_TRUE(worker->OfferControl(MakeControl(120)).ok());
  EXPECT_EQ(wait_for_steps(120), 120);
  Control stop = MakeControl(120);
  stop.stop(true);
  ASSERT_TRUE(worker->OfferControl(stop).ok());
  const auto stopped_at = std::chrono::steady_clock::now();
  acting.join();  // returns after at most one idle wait even if the stop did not wake it
  EXPECT_LT(std::chrono::steady_clock::now() - stopped_at, kIdleWait / 3);
  EXPECT_LT(stopped_at, deadline);
}

TEST(ActorWorkerTest, SameActorIdAndSeedGiveTheSameTransitions) {
  RecordingSink a, b;
  auto first = MakeWorker(TestConfig(), &a);
  auto second = MakeWorker(TestConfig(), &b);
  for (ActorWorker* w : {first.get(), second.get()}) {
    ASSERT_TRUE(w->OfferWeights(MakeParams(1, 11)).ok());
    ASSERT_TRUE(w->OfferControl(MakeControl(50)).ok());
    TickUntil(*w, [&] { return w->stats().credit_pauses >= 1; });
  }
  ASSERT_EQ(a.batches.size(), b.batches.size());
  for (size_t i = 0; i < a.batches.size(); ++i) {
    EXPECT_EQ(a.batches[i].obs(), b.batches[i].obs());
    EXPECT_EQ(a.batches[i].actions(), b.batches[i].actions());
  }
  RecordingSink c;
  auto other = MakeWorker(TestConfig(), &c, ActorRole::kTrain, /*actor_id=*/1);
  Control control = MakeControl(50);
  control.insert_credit()[0].actor_id(1);
  ASSERT_TRUE(other->OfferWeights(MakeParams(1, 11)).ok());
  ASSERT_TRUE(other->OfferControl(control).ok());
  TickUntil(*other, [&] { return other->stats().credit_pauses >= 1; });
  ASSERT_FALSE(c.batches.empty());
  EXPECT_NE(c.batches[0].obs(), a.batches[0].obs()) << "another actor id, other seeds";
}

}  // namespace
}  // namespace rqf
