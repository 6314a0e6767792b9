#include "learner/experiment_schedule.h"

#include <gtest/gtest.h>

#include "tests/learner/learner_test_util.h"

namespace rqf {
namespace {

config::RunConfig ConfigWithMalfunctionAt(int64_t episode) {
  return testing::SmallConfig(R"pb(
                                schedule { event { at_episode:)pb" +
                              std::to_string(episode) + R"pb(
        malfunction { agent: 2 mode: ZERO_ACTION }
        graph { preset: PAPER_AFTER agent: 2 }
      }
            event { at_episode: 15 malfunction { agent: 2 active: false } }
    }
  )pb");
}

TEST(ExperimentScheduleTest, SwitchesMalfunctionAndGraphAtTheConfiguredEpisode) {
  auto schedule = ExperimentSchedule::Create(ConfigWithMalfunctionAt(10), 4);
  ASSERT_TRUE(schedule.ok()) << schedule.status().ToString();
  EXPECT_EQ(schedule->graph(), RelationalGraph::PaperBefore(4));
  EXPECT_TRUE(schedule->malfunctions().empty());
  EXPECT_FALSE(schedule->NextEventDue(9));
  ASSERT_TRUE(schedule->NextEventDue(10));
  EXPECT_TRUE(schedule->NextEventChangesMalfunctions());
  schedule->ApplyNextEvent();
  EXPECT_EQ(schedule->phase(), 1);
  EXPECT_EQ(schedule->graph(), RelationalGraph::PaperAfter(4, 2));
  EXPECT_NEAR(schedule->graph().team_weights()[2], 0.4, 1e-12);
  ASSERT_EQ(schedule->malfunctions().size(), 1u);
  EXPECT_EQ(schedule->malfunctions().at(2).mode(), config::MalfunctionConfig::ZERO_ACTION);
  // The repair at 15 clears the malfunction and keeps the graph.
  EXPECT_FALSE(schedule->NextEventDue(14));
  ASSERT_TRUE(schedule->NextEventDue(15));
  schedule->ApplyNextEvent();
  EXPECT_TRUE(schedule->malfunctions().empty());
  EXPECT_EQ(schedule->graph(), RelationalGraph::PaperAfter(4, 2));
  EXPECT_EQ(schedule->phase(), 2);
  EXPECT_FALSE(schedule->NextEventDue(1000));
}

TEST(ExperimentScheduleTest, BuildsExplicitEdgeGraphsAndRejectsBadOnes) {
  config::GraphConfig graph;
  auto* edge = graph.add_edge();
  edge->set_i(0);
  edge->set_j(1);
  edge->set_w(0.5);
  auto built = GraphFromConfig(graph, 4);
  ASSERT_TRUE(built.ok());
  EXPECT_DOUBLE_EQ(built->team_weights()[1], 0.5);
  EXPECT_DOUBLE_EQ(built->team_weights()[0], 0.0);
  edge->set_j(7);
  EXPECT_FALSE(GraphFromConfig(graph, 4).ok());
  EXPECT_FALSE(GraphFromConfig(config::GraphConfig(), 4).ok());
}

TEST(ExperimentScheduleTest, RestoresItsPosition) {
  auto schedule = ExperimentSchedule::Create(ConfigWithMalfunctionAt(10), 4);
  ASSERT_TRUE(schedule.ok());
  config::MalfunctionConfig m;
  m.set_agent(2);
  m.set_mode(config::MalfunctionConfig::LOCKED_JOINT);
  ASSERT_TRUE(schedule->Restore(1, 1, {m}, RelationalGraph::PaperAfter(4, 2)).ok());
  EXPECT_EQ(schedule->next_event(), 1);
  EXPECT_EQ(schedule->malfunctions().at(2).mode(), config::MalfunctionConfig::LOCKED_JOINT);
  EXPECT_FALSE(schedule->Restore(5, 0, {}, RelationalGraph::PaperBefore(4)).ok());
}

}  // namespace
}  // namespace rqf
