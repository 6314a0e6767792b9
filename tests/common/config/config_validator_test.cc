// Range and cross-field checks of a resolved RunConfig; every complaint names its field.
#include "common/config/config_validator.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/config/config_defaults.h"
#include "common/config/config_override.h"

namespace rqf {
namespace {

using ::testing::HasSubstr;
using ::testing::IsEmpty;

// The default config with `assignments` applied, resolved.
config::RunConfig Resolved(const std::vector<std::string>& assignments = {}) {
  config::RunConfig config;
  const Status status = ApplyConfigOverrides(assignments, &config);
  EXPECT_TRUE(status.ok()) << status.ToString();
  ResolveDefaults(&config);
  return config;
}

// The issues of the default config with `assignments`, as "field message" lines.
std::vector<std::string> Issues(const std::vector<std::string>& assignments) {
  std::vector<std::string> lines;
  for (const ConfigIssue& issue : FindConfigIssues(Resolved(assignments))) {
    lines.push_back(issue.field + " " + issue.message);
  }
  return lines;
}

std::string OnlyIssue(const std::vector<std::string>& assignments) {
  const std::vector<std::string> issues = Issues(assignments);
  EXPECT_EQ(issues.size(), 1u) << ::testing::PrintToString(issues);
  return issues.empty() ? std::string() : issues.front();
}

TEST(ConfigValidatorTest, TheDefaultConfigIsValid) { EXPECT_THAT(Issues({}), IsEmpty()); }

TEST(ConfigValidatorTest, TheDetectorsOptionsAndItsGraphAreChecked) {
  EXPECT_THAT(Issues({"detection.enabled=true"}), IsEmpty());
  EXPECT_THAT(Issues({"detection={enabled: true graph_on_detection {preset: PAPER_AFTER}}"}), IsEmpty());
  EXPECT_EQ(OnlyIssue({"detection={graph_on_detection {preset: PAPER_AFTER agent: 1}}"}),
            "detection.graph_on_detection.agent must be left out: PAPER_AFTER takes the agent the detector names");
  EXPECT_EQ(OnlyIssue({"detection={graph_on_detection {edge {i: 0 j: 5}}}"}),
            "detection.graph_on_detection.edge[0].j must be in [0, 3], got 5");
  EXPECT_EQ(OnlyIssue({"detection.threshold=0"}), "detection.threshold must be in (0, inf), got 0");
  EXPECT_EQ(OnlyIssue({"detection.warmup_episodes=0"}), "detection.warmup_episodes must be >= 1, got 0");
  EXPECT_EQ(OnlyIssue({"detection.slow_samples=100"}),
            "detection.slow_samples must be > detection.fast_samples (2000.000000), got 100.000000");
  EXPECT_EQ(OnlyIssue({"detection.strong_evidence=1.5"}),
            "detection.strong_evidence must be >= detection.min_evidence (2.000000), got 1.500000");
  EXPECT_EQ(OnlyIssue({"detection.min_margin=0.5"}), "detection.min_margin must be in [1, inf), got 0.5");
  EXPECT_EQ(OnlyIssue({"detection.noise_rise=0"}), "detection.noise_rise must be in (0, inf), got 0");
}

TEST(ConfigValidatorTest, OutOfRangeValueNamesFieldRangeValueAndSource) {
  const Status status = ValidateRunConfig(Resolved({"learner.tau=2"}), "configs/x.textproto");
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(status.message(), "learner.tau must be in (0, 1], got 2 (configs/x.textproto)");
  EXPECT_EQ(ExitCodeFor(status), 2);
}

TEST(ConfigValidatorTest, RangesOfTheLearnersHyperparameters) {
  EXPECT_EQ(OnlyIssue({"learner.tau=0"}), "learner.tau must be in (0, 1], got 0");
  EXPECT_EQ(OnlyIssue({"learner.gamma=1"}), "learner.gamma must be in [0, 1), got 1");
  EXPECT_EQ(OnlyIssue({"learner.learning_rate=-0.001"}),
            "learner.learning_rate must be in (0, 1], got -0.001");
  EXPECT_EQ(OnlyIssue({"learner.learning_rate=nan"}), "learner.learning_rate must be in (0, 1], got nan");
  EXPECT_EQ(OnlyIssue({"learner.env_steps_per_update=0"}),
            "learner.env_steps_per_update must be >= 1, got 0");
  EXPECT_EQ(OnlyIssue({"learner.publish_every_updates=0"}),
            "learner.publish_every_updates must be >= 1, got 0");
  EXPECT_EQ(OnlyIssue({"learner.adam_beta2=1"}), "learner.adam_beta2 must be in [0, 1), got 1");
  EXPECT_THAT(Issues({"learner.checkpoint_every_updates=0"}), IsEmpty());  // 0 = only at exit
}

TEST(ConfigValidatorTest, WarmupMustCoverABatchAndFitInReplay) {
  EXPECT_EQ(OnlyIssue({"learner.warmup_env_steps=100"}),
            "learner.warmup_env_steps must be in [learner.batch_size, learner.replay_capacity] = [512, "
            "500000], got "
            "100");
  EXPECT_THAT(OnlyIssue({"learner.replay_capacity=256", "learner.warmup_env_steps=256"}),
              HasSubstr("learner.replay_capacity must be >= learner.batch_size (512), got 256"));
}

TEST(ConfigValidatorTest, LockstepAndAsynchronousExcludeEachOther) {
  EXPECT_THAT(OnlyIssue({"learner.lockstep=true", "learner.asynchronous=true"}),
              HasSubstr("learner.asynchronous cannot be true together with learner.lockstep"));
  EXPECT_THAT(Issues({"learner.lockstep=true"}), IsEmpty());
  EXPECT_THAT(Issues({"learner.asynchronous=true"}), IsEmpty());
}

TEST(ConfigValidatorTest, EnvironmentAndNetworkRanges) {
  EXPECT_THAT(Issues({"env.episode_steps=0"}), ::testing::Contains("env.episode_steps must be >= 1, got 0"));
  EXPECT_EQ(OnlyIssue({"env.ctrl_cost_weight=-1"}), "env.ctrl_cost_weight must be in [0, inf), got -1");
  EXPECT_EQ(OnlyIssue({"env.asset_dir="}),
            "env.asset_dir must not be empty when set (leave it out for the built-in model)");
  EXPECT_EQ(OnlyIssue({"network.hidden_sizes=[256, 0]"}),
            "network.hidden_sizes[1] must be in [1, 65536], got 0");
  EXPECT_EQ(OnlyIssue({"network.basis_order=0"}), "network.basis_order must be in [1, 8], got 0");
  EXPECT_EQ(OnlyIssue({"action_maximizer.random_search.num_samples=0"}),
            "action_maximizer.random_search.num_samples must be >= 1, got 0");
}

TEST(ConfigValidatorTest, ExactMaximizerNeedsTheQuadraticPolynomialBasis) {
  EXPECT_THAT(Issues({"action_maximizer.exact_quadratic={}"}), IsEmpty());
  EXPECT_THAT(OnlyIssue({"action_maximizer.exact_quadratic={}", "network.basis=legendre"}),
              HasSubstr("got LEGENDRE of order 2"));
  EXPECT_THAT(OnlyIssue({"action_maximizer.exact_quadratic={}", "network.basis=fourier"}),
              HasSubstr("action_maximizer.exact_quadratic needs the quadratic polynomial Q"));
  EXPECT_THAT(OnlyIssue({"action_maximizer.exact_quadratic={}", "network.basis_order=3"}),
              HasSubstr("got POLYNOMIAL of order 3"));
}

TEST(ConfigValidatorTest, ExplorationRanges) {
  EXPECT_EQ(OnlyIssue({"exploration.epsilon_start=1.5"}),
            "exploration.epsilon_start must be in [0, 1], got 1.5");
  EXPECT_EQ(OnlyIssue({"exploration.epsilon_start=0.1", "exploration.epsilon_end=0.2"}),
            "exploration.epsilon_end must be in [0, 0.1], got 0.2");
  EXPECT_EQ(OnlyIssue({"exploration.gaussian_sigma=-0.1"}),
            "exploration.gaussian_sigma must be in [0, inf), got -0.1");
}

TEST(ConfigValidatorTest, RangesOfTheStabilisers) {
  EXPECT_EQ(OnlyIssue({"learner.loss=HUBER", "learner.huber_delta=0"}),
            "learner.huber_delta must be in (0, inf), got 0");
  EXPECT_EQ(OnlyIssue({"learner.loss=HUBER", "learner.huber_delta=-1"}),
            "learner.huber_delta must be in (0, inf), got -1");
  EXPECT_EQ(OnlyIssue({"learner.target=TOP_FRACTION_MEAN", "learner.top_fraction=0"}),
            "learner.top_fraction must be in (0, 1], got 0");
  EXPECT_EQ(OnlyIssue({"learner.target=TOP_FRACTION_MEAN", "learner.top_fraction=1.5"}),
            "learner.top_fraction must be in (0, 1], got 1.5");
  EXPECT_THAT(Issues({"learner.target=TOP_FRACTION_MEAN", "learner.top_fraction=1"}), IsEmpty());
  EXPECT_EQ(OnlyIssue({"exploration.epsilon_schedule=INVERSE_POWER", "exploration.inverse_power=0"}),
            "exploration.inverse_power must be in (0, inf), got 0");
  EXPECT_EQ(OnlyIssue({"learner.max_gradient_norm=-1"}), "learner.max_gradient_norm must be in [0, inf), got -1");
  EXPECT_EQ(OnlyIssue({"learner.reward_clip=nan"}), "learner.reward_clip must be in [0, inf), got nan");
  EXPECT_EQ(OnlyIssue({"learner.reward_scale=0"}), "learner.reward_scale must be in (0, inf), got 0");
  EXPECT_EQ(OnlyIssue({"learner.n_step=0"}), "learner.n_step must be in [1, 100], got 0");
  EXPECT_EQ(OnlyIssue({"learner.team_weight_mean=-1"}), "learner.team_weight_mean must be in [0, inf), got -1");
  EXPECT_EQ(OnlyIssue({"learner.share_loss_weight=-0.5"}), "learner.share_loss_weight must be in [0, inf), got -0.5");
  EXPECT_THAT(Issues({"learner.reward_scale=0.01", "learner.n_step=3", "learner.team_weight_mean=0.25",
                      "learner.share_loss_weight=1"}),
              IsEmpty());
  // A qualifying field is checked whatever the choice it qualifies: a bad value is never kept unseen.
  EXPECT_THAT(Issues({"learner.huber_delta=-1", "learner.top_fraction=2", "exploration.inverse_power=-1"}),
              ::testing::ElementsAre("learner.huber_delta must be in (0, inf), got -1",
                                     "learner.top_fraction must be in (0, 1], got 2",
                                     "exploration.inverse_power must be in (0, inf), got -1"));
}

TEST(ConfigValidatorTest, TopFractionMeanNeedsTheRandomSearch) {
  config::RunConfig config = Resolved({"learner.target=TOP_FRACTION_MEAN"});
  config.mutable_action_maximizer()->mutable_exact_quadratic();
  std::vector<std::string> lines;
  for (const ConfigIssue& issue : FindConfigIssues(config)) lines.push_back(issue.field + " " + issue.message);
  ASSERT_EQ(lines.size(), 1u) << ::testing::PrintToString(lines);
  EXPECT_THAT(lines[0], HasSubstr("learner.target TOP_FRACTION_MEAN averages the random search's samples"));
}

TEST(ConfigValidatorTest, GraphNeedsExactlyOneOfPresetAndEdges) {
  EXPECT_THAT(OnlyIssue({"initial_graph={preset: IDENTITY edge {i: 0 j: 1}}"}),
              HasSubstr("initial_graph has both a preset and edges"));
  EXPECT_EQ(OnlyIssue({"initial_graph={preset: PAPER_AFTER}"}),
            "initial_graph.agent must be set (an agent index in [0, 3])");
  EXPECT_EQ(OnlyIssue({"initial_graph={preset: PAPER_AFTER agent: 4}"}),
            "initial_graph.agent must be in [0, 3], got 4");
  EXPECT_EQ(OnlyIssue({"initial_graph={preset: IDENTITY agent: 1}"}),
            "initial_graph.agent is only used with preset PAPER_AFTER");
}

TEST(ConfigValidatorTest, ExplicitEdgesAreCheckedOneByOne) {
  EXPECT_THAT(Issues({"initial_graph={edge {i: 0 j: 0} edge {i: 1 j: 0 w: 0.25}}"}), IsEmpty());
  EXPECT_EQ(OnlyIssue({"initial_graph={edge {i: 0 j: 1 w: 1.5}}"}),
            "initial_graph.edge[0].w must be in [0, 1], got 1.5");
  EXPECT_EQ(OnlyIssue({"initial_graph={edge {i: 0}}"}),
            "initial_graph.edge[0].j must be set (an agent index in [0, 3])");
  EXPECT_EQ(OnlyIssue({"initial_graph={edge {i: 0 j: 1} edge {i: 0 j: 1}}"}),
            "initial_graph.edge[1] repeats the edge (0, 1)");
}

TEST(ConfigValidatorTest, ScheduleEventsMustFallInsideTheRunInOrder) {
  EXPECT_THAT(Issues({"schedule.event=[{at_episode: 30000 malfunction {agent: 0 mode: ZERO_ACTION} "
                      "graph {preset: PAPER_AFTER agent: 0}}]"}),
              IsEmpty());
  EXPECT_EQ(OnlyIssue({"schedule.event=[{at_episode: 60000 graph {preset: IDENTITY}}]"}),
            "schedule.event[0].at_episode must be in [0, total_training_episodes) = [0, 60000), got 60000");
  EXPECT_EQ(OnlyIssue({"schedule.event=[{at_episode: 20 graph {preset: IDENTITY}}, "
                       "{at_episode: 10 graph {preset: IDENTITY}}]"}),
            "schedule.event[1].at_episode must not be before the previous event's (20), got 10");
  EXPECT_EQ(OnlyIssue({"schedule.event=[{graph {preset: IDENTITY}}]"}),
            "schedule.event[0].at_episode must be set (the global training episode of the event)");
  EXPECT_EQ(OnlyIssue({"schedule.event=[{at_episode: 5}]"}),
            "schedule.event[0] changes nothing: give a malfunction and/or a graph");
}

TEST(ConfigValidatorTest, MalfunctionsNeedAnAgentAndAModeWhenActive) {
  EXPECT_EQ(OnlyIssue({"schedule.event=[{at_episode: 5 malfunction {mode: INVERTED}}]"}),
            "schedule.event[0].malfunction[0].agent must be set (an agent index in [0, 3])");
  EXPECT_THAT(OnlyIssue({"schedule.event=[{at_episode: 5 malfunction {agent: 1}}]"}),
              HasSubstr("schedule.event[0].malfunction[0].mode must be set for an active malfunction"));
  EXPECT_THAT(Issues({"schedule.event=[{at_episode: 5 malfunction {agent: 1 active: false}}]"}), IsEmpty());
  EXPECT_EQ(OnlyIssue({"schedule.event=[{at_episode: 5 malfunction {agent: 1 mode: NOISY sigma: 0}}]"}),
            "schedule.event[0].malfunction[0].sigma must be in (0, inf), got 0");
  EXPECT_EQ(OnlyIssue({"schedule.event=[{at_episode: 5 malfunction {agent: 1 mode: NOISY} "
                       "malfunction {agent: 1 mode: INVERTED}}]"}),
            "schedule.event[0].malfunction[1].agent names agent 1 twice in one event");
  EXPECT_THAT(OnlyIssue({"schedule.event=[{at_episode: 5 graph {preset: PAPER_AFTER}}]"}),
              HasSubstr("schedule.event[0].graph.agent must be set"));
}

TEST(ConfigValidatorTest, EvaluationNeedsAnEvalActor) {
  EXPECT_THAT(OnlyIssue({"actors.num_eval_actors=0"}),
              HasSubstr("actors.num_eval_actors must be >= 1 while evaluation is on"));
  EXPECT_THAT(
      Issues({"actors.num_eval_actors=0", "evaluation.every_episodes=0", "evaluation.final_test_episodes=0"}),
      IsEmpty());
  EXPECT_EQ(
      OnlyIssue({"evaluation.trajectories_to_keep=101"}),
      "evaluation.trajectories_to_keep must be in [0, evaluation.episodes_per_round] = [0, 100], got 101");
  EXPECT_EQ(OnlyIssue({"actors.num_train_actors=0"}), "actors.num_train_actors must be in [1, 1024], got 0");
  EXPECT_EQ(OnlyIssue({"actors.steps_per_batch=101"}),
            "actors.steps_per_batch must be in [1, env.episode_steps] = [1, 100], got 101");
}

TEST(ConfigValidatorTest, TransportChecks) {
  EXPECT_EQ(OnlyIssue({"transport.domain_id=233"}), "transport.domain_id must be in [0, 232], got 233");
  EXPECT_THAT(OnlyIssue({"transport.topic_prefix=rqf/"}), HasSubstr("transport.topic_prefix must be"));
  EXPECT_THAT(OnlyIssue({"transport.topic_prefix=a b"}), HasSubstr("got 'a b'"));
  EXPECT_THAT(Issues({"transport.profile=multihost", "transport.discovery_server=10.0.0.2:11811"}),
              IsEmpty());
  EXPECT_EQ(OnlyIssue({"transport.discovery_server=10.0.0.2:11811"}),
            "transport.discovery_server is only used with transport.profile MULTIHOST");
  EXPECT_THAT(OnlyIssue({"transport.profile=multihost", "transport.discovery_server=10.0.0.2"}),
              HasSubstr("must be host:port"));
  EXPECT_THAT(OnlyIssue({"transport.profile=multihost", "transport.discovery_server=host:70000"}),
              HasSubstr("must be host:port"));
}

TEST(ConfigValidatorTest, RunNameMustBeUsableAsAFolderName) {
  EXPECT_THAT(OnlyIssue({"run.name=a/b"}), HasSubstr("run.name must be a non-empty name"));
  EXPECT_THAT(OnlyIssue({"run.name=.."}), HasSubstr("run.name"));
  EXPECT_THAT(OnlyIssue({"run.name="}), HasSubstr("run.name"));
  EXPECT_EQ(OnlyIssue({"total_training_episodes=0"}), "total_training_episodes must be >= 1, got 0");
}

TEST(ConfigValidatorTest, EveryIssueIsReportedOnItsOwnLine) {
  const Status status = ValidateRunConfig(Resolved({"learner.tau=2", "learner.gamma=-1"}), "f.textproto");
  EXPECT_EQ(status.message(),
            "learner.tau must be in (0, 1], got 2 (f.textproto)\nlearner.gamma must be in [0, 1), got -1 "
            "(f.textproto)");
}

}  // namespace
}  // namespace rqf
