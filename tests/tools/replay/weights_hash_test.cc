// WeightsHash is FNV-1a 64 over the weights' float bytes in agent order, as its header specifies.
#include "learner/weights_hash.h"

#include <gtest/gtest.h>

namespace rqf {
namespace {

Params TwoAgents(float first, float second) {
  Params params;
  AgentWeights a, b;
  a.values().push_back(first);
  b.values().push_back(second);
  params.agents().push_back(a);
  params.agents().push_back(b);
  return params;
}

TEST(WeightsHashTest, NoWeightsHashToTheOffsetBasis) {
  EXPECT_EQ(WeightsHash(Params()), 0xcbf29ce484222325ull);
}

TEST(WeightsHashTest, MatchesFnv1aOverTheLittleEndianFloatBytes) {
  // Bytes 00 00 80 3f 00 00 20 c0 (1.0f, -2.5f), hashed independently of this code.
  EXPECT_EQ(WeightsHash(TwoAgents(1.0f, -2.5f)), 0x09e629ee2dfdb3f8ull);
}

TEST(WeightsHashTest, DependsOnAgentOrderAndOnEveryBit) {
  EXPECT_NE(WeightsHash(TwoAgents(1.0f, -2.5f)), WeightsHash(TwoAgents(-2.5f, 1.0f)));
  EXPECT_NE(WeightsHash(TwoAgents(0.0f, 1.0f)), WeightsHash(TwoAgents(-0.0f, 1.0f)));
  Params params = TwoAgents(1.0f, -2.5f);
  params.run_id("another");
  params.version(9);
  EXPECT_EQ(WeightsHash(params), WeightsHash(TwoAgents(1.0f, -2.5f)));
}

}  // namespace
}  // namespace rqf
