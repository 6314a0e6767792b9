// Resolving defaults and the config hash: stable across load -> save -> load, blind to whether a default
// is written out, sensitive to every value.
#include "common/config/config_hash.h"

#include <gmock/gmock.h>
#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <gtest/gtest.h>

#include "common/config/config_defaults.h"
#include "common/config/config_loader.h"
#include "common/config/config_override.h"

namespace rqf {
namespace {

config::RunConfig Parse(const std::string& text) {
  auto config = ParseRunConfig(text, "inline");
  EXPECT_TRUE(config.ok()) << config.status().ToString();
  return config.ok() ? *config : config::RunConfig();
}

TEST(ConfigDefaultsTest, ResolvingMakesThePapersHyperparametersExplicit) {
  config::RunConfig config;
  ResolveDefaults(&config);
  EXPECT_TRUE(config.learner().has_batch_size());
  EXPECT_EQ(config.learner().batch_size(), 512);
  EXPECT_EQ(config.learner().replay_capacity(), 500000);
  EXPECT_EQ(config.learner().learning_rate(), 1e-4);
  EXPECT_EQ(config.learner().tau(), 0.01);
  EXPECT_EQ(config.learner().gamma(), 0.99);
  EXPECT_EQ(config.learner().env_steps_per_update(), 10);
  EXPECT_THAT(config.network().hidden_sizes(), ::testing::ElementsAre(256, 256, 256));
  EXPECT_EQ(config.network().activation(), config::TANH);
  EXPECT_EQ(config.network().basis(), config::POLYNOMIAL);
  EXPECT_EQ(config.network().basis_order(), 2);
  EXPECT_EQ(config.action_maximizer().random_search().num_samples(), 1000);
  EXPECT_EQ(config.exploration().gaussian_sigma(), 0.1);
  EXPECT_EQ(config.env().episode_steps(), 100);
  EXPECT_EQ(config.env().stable_reward(), 0.01);
  EXPECT_EQ(config.env().flip_penalty(), 100);
  EXPECT_EQ(config.evaluation().every_episodes(), 100);
  EXPECT_EQ(config.evaluation().episodes_per_round(), 100);
  EXPECT_EQ(config.evaluation().final_test_episodes(), 1000);
  EXPECT_EQ(config.total_training_episodes(), 60000);
  EXPECT_EQ(config.initial_graph().preset(), config::GraphConfig::PAPER_BEFORE);
  EXPECT_FALSE(config.env().has_asset_dir());  // "no default": stays unset
  EXPECT_FALSE(config.transport().has_discovery_server());
}

TEST(ConfigDefaultsTest, DefaultsReachIntoScheduleEventsButNotIntoRequiredFields) {
  config::RunConfig config =
      Parse("schedule { event { at_episode: 3 malfunction { agent: 2 mode: NOISY } } }");
  ResolveDefaults(&config);
  const config::MalfunctionConfig& malfunction = config.schedule().event(0).malfunction(0);
  EXPECT_TRUE(malfunction.has_sigma());
  EXPECT_EQ(malfunction.sigma(), 0.1);
  EXPECT_TRUE(malfunction.active());
  EXPECT_FALSE(config.schedule().event(0).has_graph());  // an optional part stays absent
}

TEST(ConfigDefaultsTest, WrittenChoicesAreKept) {
  config::RunConfig config = Parse(
      "network { hidden_sizes: [8] } action_maximizer { exact_quadratic {} } initial_graph { edge { i: 0 j: "
      "0 } }");
  ResolveDefaults(&config);
  EXPECT_THAT(config.network().hidden_sizes(), ::testing::ElementsAre(8));
  EXPECT_TRUE(config.action_maximizer().has_exact_quadratic());
  EXPECT_FALSE(config.initial_graph().has_preset());
  EXPECT_EQ(config.initial_graph().edge(0).w(), 1.0);
}

TEST(ConfigDefaultsTest, ResolvingTwiceChangesNothing) {
  config::RunConfig config = Parse("learner { tau: 0.5 }");
  ResolveDefaults(&config);
  const std::string once = config.SerializeAsString();
  ResolveDefaults(&config);
  EXPECT_EQ(config.SerializeAsString(), once);
}

TEST(ConfigHashTest, Fnv1aMatchesItsPublishedTestVectors) {
  EXPECT_EQ(Fnv1a64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(Fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(Fnv1a64("foobar"), 0x85944171f73967e8ULL);
}

TEST(ConfigHashTest, HexIsSixteenLowercaseDigits) {
  EXPECT_EQ(ConfigHashHex(0), "0000000000000000");
  EXPECT_EQ(ConfigHashHex(0xcbf29ce484222325ULL), "cbf29ce484222325");
}

TEST(ConfigHashTest, WritingADefaultExplicitlyDoesNotChangeTheHash) {
  EXPECT_EQ(ConfigHash(Parse("")), ConfigHash(Parse("learner { batch_size: 512 tau: 0.01 }")));
  EXPECT_EQ(ConfigHash(Parse("")), ConfigHash(Parse("network { hidden_sizes: [256, 256, 256] }")));
}

TEST(ConfigHashTest, AFieldAddedLaterLeavesTheHashOfAConfigThatKeepsItsDefault) {
  // What the hash of a config without the field was before the field existed: serialised without it.
  config::RunConfig resolved = Parse("");
  ResolveDefaults(&resolved);
  resolved.mutable_learner()->clear_malfunctioned_agent_target();
  std::string bytes;
  {
    google::protobuf::io::StringOutputStream output(&bytes);
    google::protobuf::io::CodedOutputStream coded(&output);
    coded.SetSerializationDeterministic(true);
    resolved.SerializeToCodedStream(&coded);
  }
  EXPECT_EQ(ConfigHash(Parse("")), Fnv1a64(bytes));
  EXPECT_EQ(ConfigHash(Parse("learner { malfunctioned_agent_target: MAX }")), Fnv1a64(bytes));
  EXPECT_NE(ConfigHash(Parse("learner { malfunctioned_agent_target: APPLIED }")), Fnv1a64(bytes));
}

TEST(ConfigHashTest, HashIsStableAcrossLoadSaveLoad) {
  config::RunConfig config = Parse(
      "run { name: \"h\" seed: 42 } learner { learning_rate: 0.00012345678901234 tau: 0.3 } "
      "exploration { epsilon_end: 0.1 } schedule { event { at_episode: 7 malfunction { agent: 1 mode: NOISY "
      "sigma: 0.123456789 } } }");
  ResolveDefaults(&config);
  const uint64_t hash = ConfigHash(config);
  for (int round = 0; round < 3; ++round) {
    config::RunConfig reread = Parse(FormatRunConfig(config));
    EXPECT_EQ(ConfigHash(reread), hash) << "round " << round;
    EXPECT_EQ(reread.SerializeAsString(), config.SerializeAsString());
    config = reread;
  }
}

TEST(ConfigHashTest, ChangingAnyFieldChangesTheHash) {
  const uint64_t base = ConfigHash(Parse(""));
  for (const char* assignment :
       {"learner.tau=0.02", "learner.algorithm=IQF", "run.seed=2", "run.name=other",
        "network.hidden_sizes=[256,256]", "env.ctrl_cost_weight=0.25", "transport.domain_id=3",
        "learner.lockstep=true", "schedule.event=[{at_episode: 1 graph {preset: IDENTITY}}]",
        "action_maximizer.exact_quadratic={}", "learner.malfunctioned_agent_target=APPLIED"}) {
    config::RunConfig changed;
    ASSERT_TRUE(ApplyConfigOverride(assignment, &changed).ok()) << assignment;
    EXPECT_NE(ConfigHash(changed), base) << assignment;
  }
}

}  // namespace
}  // namespace rqf
