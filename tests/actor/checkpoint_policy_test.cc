#include "actor/checkpoint_policy.h"

#include <gtest/gtest.h>

#include "common/config/config_defaults.h"
#include "common/config/config_loader.h"
#include "common/rng.h"

namespace rqf {
namespace {

// A checkpoint of a small network (42 -> 16 -> 6 per agent) with `agents` agents of `values` parameters each.
checkpoint::Checkpoint SmallCheckpoint(int agents, int values) {
  auto parsed = ParseRunConfig(R"pb(network { hidden_sizes: [ 16 ] }
                                   action_maximizer { random_search { num_samples: 16 } })pb",
                               "test_config");
  EXPECT_TRUE(parsed.ok()) << parsed.status().ToString();
  config::RunConfig config = parsed.value();
  ResolveDefaults(&config);
  checkpoint::Checkpoint ckpt;
  *ckpt.mutable_config() = config;
  Rng rng(3);
  for (int j = 0; j < agents; ++j) {
    auto* agent = ckpt.add_agents();
    for (int i = 0; i < values; ++i) agent->add_prediction(float(rng.Uniform(-0.3, 0.3)));
  }
  return ckpt;
}

constexpr int kSmallNetworkValues = 42 * 16 + 16 + 16 * 6 + 6;

TEST(CheckpointPolicyTest, TheCheckpointsPredictionNetworksActForEachAgent) {
  const auto policy = LoadActingPolicy(SmallCheckpoint(4, kSmallNetworkValues));
  ASSERT_TRUE(policy.ok()) << policy.status().ToString();
  EXPECT_EQ((*policy)->num_agents(), 4);
  EXPECT_EQ((*policy)->parameters_per_agent(), kSmallNetworkValues);
}

TEST(CheckpointPolicyTest, AnotherNumberOfAgentsOrAnAgentOfAnotherShapeIsRefusedByName) {
  const auto three = LoadActingPolicy(SmallCheckpoint(3, kSmallNetworkValues));
  ASSERT_FALSE(three.ok());
  EXPECT_EQ(three.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(three.status().message().find("3 agents"), std::string::npos) << three.status().ToString();
  const auto short_weights = LoadActingPolicy(SmallCheckpoint(4, kSmallNetworkValues - 1));
  ASSERT_FALSE(short_weights.ok());
  EXPECT_NE(short_weights.status().message().find("agent 0"), std::string::npos) << short_weights.status().ToString();
}

}  // namespace
}  // namespace rqf
