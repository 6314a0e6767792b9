#include "common/learning/relational_graph.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace rqf {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

TEST(RelationalGraphTest, TeamWeightIsTheWeightedInDegree) {
  std::string error;
  auto graph = RelationalGraph::Create(3, {{0, 1, 0.5}, {2, 1, 0.25}, {1, 0, 1.0}, {2, 2, 0.0}}, &error);
  ASSERT_TRUE(graph) << error;
  EXPECT_THAT(graph->team_weights(), ElementsAre(1.0, 0.75, 0.0));
}

TEST(RelationalGraphTest, IdentityHasUnitSelfLoopsOnly) {
  const RelationalGraph g = RelationalGraph::Identity(4);
  EXPECT_EQ(g.edges().size(), 4u);
  EXPECT_THAT(g.team_weights(), ElementsAre(1.0, 1.0, 1.0, 1.0));
}

TEST(RelationalGraphTest, PaperBeforeConnectsEveryAgentToEveryAgent) {
  const RelationalGraph g = RelationalGraph::PaperBefore(4);
  EXPECT_EQ(g.edges().size(), 16u);
  EXPECT_THAT(g.team_weights(), ElementsAre(4.0, 4.0, 4.0, 4.0));
}

TEST(RelationalGraphTest, PaperAfterDiminishesEveryEdgeIntoTheMalfunctioningAgent) {
  const RelationalGraph g = RelationalGraph::PaperAfter(4, /*malfunctioning=*/2);
  EXPECT_EQ(g.edges().size(), 16u);
  for (const RelationalEdge& e : g.edges()) EXPECT_DOUBLE_EQ(e.weight, e.to == 2 ? 0.1 : 1.0);
  EXPECT_DOUBLE_EQ(g.team_weights()[2], 0.4);
  EXPECT_DOUBLE_EQ(g.team_weights()[0], 4.0);
}

TEST(RelationalGraphTest, RejectsAnUnknownAgent) {
  std::string error;
  EXPECT_FALSE(RelationalGraph::Create(4, {{0, 4, 1.0}}, &error));
  EXPECT_THAT(error, HasSubstr("unknown agent"));
  EXPECT_FALSE(RelationalGraph::Create(4, {{-1, 0, 1.0}}, &error));
  EXPECT_THAT(error, HasSubstr("unknown agent"));
}

TEST(RelationalGraphTest, RejectsAWeightOutsideZeroToOne) {
  std::string error;
  EXPECT_FALSE(RelationalGraph::Create(2, {{0, 1, 1.5}}, &error));
  EXPECT_THAT(error, HasSubstr("not in [0, 1]"));
  EXPECT_FALSE(RelationalGraph::Create(2, {{0, 1, -0.1}}, &error));
  EXPECT_FALSE(RelationalGraph::Create(2, {{0, 1, std::nan("")}}, &error));
}

TEST(RelationalGraphTest, RejectsADuplicateEdge) {
  std::string error;
  EXPECT_FALSE(RelationalGraph::Create(2, {{0, 1, 0.5}, {1, 1, 1.0}, {0, 1, 0.2}}, &error));
  EXPECT_THAT(error, HasSubstr("edge 2 (0 -> 1) appears more than once"));
}

TEST(RelationalGraphTest, RejectsAGraphWhoseTeamWeightsAreAllZero) {
  std::string error;
  EXPECT_FALSE(RelationalGraph::Create(3, {{0, 1, 0.0}}, &error));
  EXPECT_THAT(error, HasSubstr("identically zero"));
  EXPECT_FALSE(RelationalGraph::Create(3, {}, &error));
}

TEST(RelationalGraphTest, AllowsAnAgentNobodyCaresAbout) {
  std::string error;
  auto g = RelationalGraph::Create(3, {{0, 0, 1.0}, {1, 1, 1.0}}, &error);
  ASSERT_TRUE(g) << error;
  EXPECT_DOUBLE_EQ(g->team_weights()[2], 0.0);
}

}  // namespace
}  // namespace rqf
