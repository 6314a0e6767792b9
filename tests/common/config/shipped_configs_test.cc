// The configs in configs/ load, validate and say what their comments promise.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/config/config_hash.h"
#include "common/config/config_loader.h"

namespace rqf {
namespace {

const std::filesystem::path kConfigs = std::filesystem::path(RQF_SOURCE_DIR) / "configs";

config::RunConfig MustLoad(const std::string& name) {
  auto config = LoadRunConfig(kConfigs / name);
  EXPECT_TRUE(config.ok()) << config.status().ToString();
  return config.ok() ? *config : config::RunConfig();
}

TEST(ShippedConfigsTest, EveryConfigInTheFolderLoadsAndValidates) {
  int loaded = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kConfigs)) {
    if (entry.path().extension() != ".textproto") continue;
    auto config = LoadRunConfig(entry.path());
    EXPECT_TRUE(config.ok()) << entry.path() << ": " << config.status().ToString();
    ++loaded;
  }
  EXPECT_GE(loaded, 3);
}

TEST(ShippedConfigsTest, PaperRqfHasThePapersHyperparametersAndSchedule) {
  const config::RunConfig config = MustLoad("paper-rqf.textproto");
  EXPECT_EQ(config.learner().algorithm(), config::LearnerConfig::RQF);
  EXPECT_THAT(config.network().hidden_sizes(), ::testing::ElementsAre(256, 256, 256));
  EXPECT_EQ(config.network().activation(), config::TANH);
  EXPECT_EQ(config.network().basis(), config::POLYNOMIAL);
  EXPECT_EQ(config.network().basis_order(), 2);
  EXPECT_EQ(config.learner().replay_capacity(), 500000);
  EXPECT_EQ(config.learner().batch_size(), 512);
  EXPECT_EQ(config.learner().learning_rate(), 1e-4);
  EXPECT_EQ(config.learner().tau(), 0.01);
  EXPECT_EQ(config.learner().gamma(), 0.99);
  EXPECT_EQ(config.learner().env_steps_per_update(), 10);
  EXPECT_EQ(config.exploration().gaussian_sigma(), 0.1);
  EXPECT_EQ(config.env().episode_steps(), 100);
  EXPECT_EQ(config.env().stable_reward(), 0.01);
  EXPECT_EQ(config.env().flip_penalty(), 100);
  EXPECT_EQ(config.total_training_episodes(), 60000);
  EXPECT_EQ(config.evaluation().every_episodes(), 100);
  EXPECT_EQ(config.evaluation().episodes_per_round(), 100);
  EXPECT_EQ(config.evaluation().final_test_episodes(), 1000);
  EXPECT_EQ(config.initial_graph().preset(), config::GraphConfig::PAPER_BEFORE);
  ASSERT_EQ(config.schedule().event_size(), 1);
  const config::ScheduleEvent& event = config.schedule().event(0);
  EXPECT_EQ(event.at_episode(), 30000);
  ASSERT_EQ(event.malfunction_size(), 1);
  EXPECT_EQ(event.malfunction(0).agent(), 0);
  EXPECT_EQ(event.malfunction(0).mode(), config::MalfunctionConfig::ZERO_ACTION);
  EXPECT_EQ(event.graph().preset(), config::GraphConfig::PAPER_AFTER);
  EXPECT_EQ(event.graph().agent(), 0);
}

TEST(ShippedConfigsTest, ScaledConfigsKeepThePaperConfigsGraphs) {
  for (const std::string algorithm : {"rqf", "iqf"}) {
    const config::RunConfig paper = MustLoad("paper-" + algorithm + ".textproto");
    const config::RunConfig scaled = MustLoad("scaled-" + algorithm + ".textproto");
    EXPECT_EQ(scaled.initial_graph().SerializeAsString(), paper.initial_graph().SerializeAsString()) << algorithm;
    ASSERT_EQ(scaled.schedule().event_size(), 1);
    EXPECT_EQ(scaled.schedule().event(0).graph().SerializeAsString(),
              paper.schedule().event(0).graph().SerializeAsString())
        << algorithm;
  }
}

TEST(ShippedConfigsTest, PaperIqfDiffersFromPaperRqfOnlyInAlgorithmAndName) {
  config::RunConfig rqf = MustLoad("paper-rqf.textproto");
  config::RunConfig iqf = MustLoad("paper-iqf.textproto");
  EXPECT_EQ(iqf.learner().algorithm(), config::LearnerConfig::IQF);
  EXPECT_NE(ConfigHash(rqf), ConfigHash(iqf));
  rqf.mutable_learner()->set_algorithm(config::LearnerConfig::IQF);
  rqf.mutable_run()->set_name(iqf.run().name());
  EXPECT_EQ(rqf.SerializeAsString(), iqf.SerializeAsString());
}

// The stable configs are the scaled ones with the chosen stabiliser, one learner for all four (a fair
// comparison): each differs from its scaled config only in the loss and gamma, its name and transport, SUM in its
// algorithm, and RQF_C0 in the graph after the malfunction, whose edges into the broken agent 0 are gone.
TEST(ShippedConfigsTest, StableConfigsAreTheScaledOnesWithOneLearnerForAll) {
  const config::LearnerConfig rqf_learner = MustLoad("stable-rqf.textproto").learner();
  EXPECT_EQ(rqf_learner.loss(), config::LearnerConfig::HUBER);
  EXPECT_DOUBLE_EQ(rqf_learner.gamma(), 0.95);
  for (const auto& [stable_name, scaled_name] :
       std::vector<std::pair<std::string, std::string>>{{"stable-rqf", "scaled-rqf"},
                                                        {"stable-iqf", "scaled-iqf"},
                                                        {"stable-sum", "scaled-rqf"},
                                                        {"stable-rqf-c0", "scaled-rqf"}}) {
    config::RunConfig stable = MustLoad(stable_name + ".textproto");
    config::RunConfig scaled = MustLoad(scaled_name + ".textproto");
    config::LearnerConfig learner = stable.learner();
    learner.set_algorithm(rqf_learner.algorithm());
    EXPECT_EQ(learner.SerializeAsString(), rqf_learner.SerializeAsString()) << stable_name;
    if (stable_name == "stable-sum") {
      EXPECT_EQ(stable.learner().algorithm(), config::LearnerConfig::SUM);
    }
    if (stable_name == "stable-rqf-c0") {
      const config::GraphConfig& after = stable.schedule().event(0).graph();
      EXPECT_EQ(after.edge_size(), 12);
      for (const config::GraphEdge& e : after.edge()) EXPECT_NE(e.j(), 0) << "an edge into the broken agent";
      stable.mutable_schedule()->mutable_event(0)->mutable_graph()->CopyFrom(scaled.schedule().event(0).graph());
    }
    *stable.mutable_learner() = scaled.learner();
    *stable.mutable_run() = scaled.run();
    *stable.mutable_transport() = scaled.transport();
    EXPECT_EQ(stable.SerializeAsString(), scaled.SerializeAsString()) << stable_name;
  }
}

// The strong configs are the scaled ones with the learner the learning-strength screening chose (docs/RESULTS.md),
// one for all three: Huber delta 10 and 3-step returns at the paper's gamma; SUM differs in its algorithm only.
TEST(ShippedConfigsTest, StrongConfigsAreTheScaledOnesWithOneLearnerForAll) {
  const config::LearnerConfig rqf_learner = MustLoad("strong-rqf.textproto").learner();
  EXPECT_EQ(rqf_learner.loss(), config::LearnerConfig::HUBER);
  EXPECT_DOUBLE_EQ(rqf_learner.huber_delta(), 10.0);
  EXPECT_EQ(rqf_learner.n_step(), 3);
  EXPECT_DOUBLE_EQ(rqf_learner.gamma(), 0.99);
  for (const auto& [strong_name, scaled_name] : std::vector<std::pair<std::string, std::string>>{
           {"strong-rqf", "scaled-rqf"}, {"strong-iqf", "scaled-iqf"}, {"strong-sum", "scaled-rqf"}}) {
    config::RunConfig strong = MustLoad(strong_name + ".textproto");
    config::RunConfig scaled = MustLoad(scaled_name + ".textproto");
    config::LearnerConfig learner = strong.learner();
    learner.set_algorithm(rqf_learner.algorithm());
    EXPECT_EQ(learner.SerializeAsString(), rqf_learner.SerializeAsString()) << strong_name;
    if (strong_name == "strong-sum") {
      EXPECT_EQ(strong.learner().algorithm(), config::LearnerConfig::SUM);
    }
    EXPECT_NE(strong.transport().domain_id(), scaled.transport().domain_id()) << strong_name;
    *strong.mutable_learner() = scaled.learner();
    *strong.mutable_run() = scaled.run();
    *strong.mutable_transport() = scaled.transport();
    EXPECT_EQ(strong.SerializeAsString(), scaled.SerializeAsString()) << strong_name;
  }
}

// The paper-strong configs are the paper's with the strong learner's three fields (loss, its delta, n-step returns),
// the broken agent bootstrapped at its applied action in every transition (APPLIED_ALL), epsilon decayed as the
// authors' code does (INVERSE_POWER, p = 5), and evaluation rounds of 20 episodes (a departure issue 20 allows); the
// final tests keep 1,000 episodes.
TEST(ShippedConfigsTest, PaperStrongConfigsAreThePapersWithTheStrongLearner) {
  const config::LearnerConfig strong_learner = MustLoad("strong-rqf.textproto").learner();
  for (const std::string algo : {"rqf", "iqf"}) {
    config::RunConfig paper_strong = MustLoad("paper-strong-" + algo + ".textproto");
    const config::RunConfig paper = MustLoad("paper-" + algo + ".textproto");
    const config::LearnerConfig& learner = paper_strong.learner();
    EXPECT_EQ(learner.loss(), strong_learner.loss()) << algo;
    EXPECT_DOUBLE_EQ(learner.huber_delta(), strong_learner.huber_delta()) << algo;
    EXPECT_EQ(learner.n_step(), strong_learner.n_step()) << algo;
    EXPECT_EQ(learner.malfunctioned_agent_target(), config::LearnerConfig::MalfunctionedAgent::APPLIED_ALL) << algo;
    EXPECT_EQ(paper_strong.exploration().epsilon_schedule(), config::ExplorationConfig::INVERSE_POWER) << algo;
    EXPECT_DOUBLE_EQ(paper_strong.exploration().inverse_power(), 5) << algo;
    EXPECT_EQ(paper_strong.evaluation().episodes_per_round(), 20) << algo;
    EXPECT_EQ(paper_strong.evaluation().final_test_episodes(), 1000) << algo;
    EXPECT_EQ(paper_strong.total_training_episodes(), 60000) << algo;
    EXPECT_NE(paper_strong.transport().domain_id(), paper.transport().domain_id()) << algo;
    config::LearnerConfig back = learner;
    back.set_loss(paper.learner().loss());
    back.set_huber_delta(paper.learner().huber_delta());
    back.set_n_step(paper.learner().n_step());
    back.set_malfunctioned_agent_target(paper.learner().malfunctioned_agent_target());
    EXPECT_EQ(back.SerializeAsString(), paper.learner().SerializeAsString()) << algo;
    *paper_strong.mutable_learner() = paper.learner();
    paper_strong.mutable_evaluation()->set_episodes_per_round(paper.evaluation().episodes_per_round());
    *paper_strong.mutable_exploration() = paper.exploration();
    *paper_strong.mutable_run() = paper.run();
    *paper_strong.mutable_transport() = paper.transport();
    EXPECT_EQ(paper_strong.SerializeAsString(), paper.SerializeAsString()) << algo;
  }
}

// paper-strong-rqf-c0 is paper-strong-rqf but for the graph after the malfunction: no edge into the broken agent.
TEST(ShippedConfigsTest, PaperStrongRqfC0IsPaperStrongRqfWithTheBrokenAgentOutOfTheTeamTarget) {
  config::RunConfig c0 = MustLoad("paper-strong-rqf-c0.textproto");
  const config::RunConfig rqf = MustLoad("paper-strong-rqf.textproto");
  ASSERT_EQ(c0.schedule().event_size(), 1);
  const config::GraphConfig& after = c0.schedule().event(0).graph();
  EXPECT_EQ(after.edge_size(), 12);
  for (const config::GraphEdge& e : after.edge()) EXPECT_NE(e.j(), 0) << "an edge into the broken agent";
  EXPECT_NE(c0.transport().domain_id(), rqf.transport().domain_id());
  *c0.mutable_schedule()->mutable_event(0)->mutable_graph() = rqf.schedule().event(0).graph();
  *c0.mutable_run() = rqf.run();
  *c0.mutable_transport() = rqf.transport();
  EXPECT_EQ(c0.SerializeAsString(), rqf.SerializeAsString());
}

// The detection config is stable-rqf whose schedule breaks the leg with no graph event, the detector switching.
TEST(ShippedConfigsTest, TheDetectConfigIsStableRqfWithTheGraphSwitchLeftToTheDetector) {
  config::RunConfig detect = MustLoad("scaled-rqf-detect.textproto");
  const config::RunConfig stable = MustLoad("stable-rqf.textproto");
  EXPECT_TRUE(detect.detection().enabled());
  EXPECT_EQ(detect.detection().graph_on_detection().preset(), config::GraphConfig::PAPER_AFTER);
  EXPECT_FALSE(detect.detection().graph_on_detection().has_agent());
  ASSERT_EQ(detect.schedule().event_size(), 1);
  EXPECT_FALSE(detect.schedule().event(0).has_graph()) << "the detector, not the schedule, switches the graph";
  EXPECT_EQ(detect.schedule().event(0).malfunction(0).SerializeAsString(),
            stable.schedule().event(0).malfunction(0).SerializeAsString());
  *detect.mutable_detection() = stable.detection();
  *detect.mutable_schedule()->mutable_event(0)->mutable_graph() = stable.schedule().event(0).graph();
  *detect.mutable_run() = stable.run();
  *detect.mutable_transport() = stable.transport();
  EXPECT_EQ(detect.SerializeAsString(), stable.SerializeAsString());
}

TEST(ShippedConfigsTest, SmokeIsSmallWithTheMalfunctionAndGraphSwitchMidway) {
  const config::RunConfig config = MustLoad("smoke.textproto");
  EXPECT_LE(config.total_training_episodes(), 100);
  EXPECT_GE(config.total_training_episodes(), 60);
  ASSERT_EQ(config.schedule().event_size(), 1);
  const config::ScheduleEvent& event = config.schedule().event(0);
  EXPECT_EQ(event.at_episode(), config.total_training_episodes() / 2);
  EXPECT_EQ(event.malfunction_size(), 1);
  EXPECT_TRUE(event.has_graph());
  EXPECT_GT(config.evaluation().every_episodes(), 0);
  EXPECT_LT(config.evaluation().every_episodes(), event.at_episode());  // a round before the malfunction
  EXPECT_EQ(config.actors().num_train_actors(), 2);
  EXPECT_EQ(config.actors().num_eval_actors(), 1);
  EXPECT_EQ(config.learner().env_steps_per_update(), 10);  // the paper's update-to-data ratio
  // Checkpoints happen during the run: updates = episodes * steps / env_steps_per_update.
  const int64_t updates = (config.total_training_episodes() * config.env().episode_steps() -
                           config.learner().warmup_env_steps()) /
                          config.learner().env_steps_per_update();
  EXPECT_GT(updates, 2 * config.learner().checkpoint_every_updates());
  EXPECT_NE(config.transport().domain_id(), MustLoad("paper-rqf.textproto").transport().domain_id());
}

TEST(ShippedConfigsTest, ShippedConfigsHashDifferently) {
  EXPECT_NE(ConfigHash(MustLoad("smoke.textproto")), ConfigHash(MustLoad("paper-rqf.textproto")));
}

}  // namespace
}  // namespace rqf
