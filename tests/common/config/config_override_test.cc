// `--set path.to.field=value` overrides of single RunConfig fields.
#include "common/config/config_override.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "idl/config.pb.h"

namespace rqf {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

config::RunConfig Apply(const std::vector<std::string>& assignments) {
  config::RunConfig config;
  const Status status = ApplyConfigOverrides(assignments, &config);
  EXPECT_TRUE(status.ok()) << status.ToString();
  return config;
}

Status ApplyOne(const std::string& assignment, config::RunConfig* config) {
  return ApplyConfigOverride(assignment, config);
}

TEST(ConfigOverrideTest, SetsScalarsOfEveryKind) {
  const config::RunConfig config = Apply({"learner.batch_size=256", "learner.tau=0.005",
                                          "learner.lockstep=true", "run.seed=18446744073709551615",
                                          "total_training_episodes=80", "transport.topic_prefix=\"a/b\""});
  EXPECT_EQ(config.learner().batch_size(), 256);
  EXPECT_EQ(config.learner().tau(), 0.005);
  EXPECT_TRUE(config.learner().lockstep());
  EXPECT_EQ(config.run().seed(), 18446744073709551615ULL);
  EXPECT_EQ(config.total_training_episodes(), 80);
  EXPECT_EQ(config.transport().topic_prefix(), "a/b");
}

TEST(ConfigOverrideTest, BareStringsNeedNoQuotes) {
  const config::RunConfig config = Apply({"run.name=exp-1", "run.root_dir=/tmp/runs dir"});
  EXPECT_EQ(config.run().name(), "exp-1");
  EXPECT_EQ(config.run().root_dir(), "/tmp/runs dir");
}

TEST(ConfigOverrideTest, EnumValuesAreAcceptedInAnyCase) {
  const config::RunConfig config =
      Apply({"learner.algorithm=iqf", "network.activation=Relu", "network.basis=FOURIER"});
  EXPECT_EQ(config.learner().algorithm(), config::LearnerConfig::IQF);
  EXPECT_EQ(config.network().activation(), config::RELU);
  EXPECT_EQ(config.network().basis(), config::FOURIER);
}

TEST(ConfigOverrideTest, ListReplacesTheWholeRepeatedField) {
  EXPECT_THAT(Apply({"network.hidden_sizes=[64, 32]"}).network().hidden_sizes(), ElementsAre(64, 32));
  EXPECT_THAT(Apply({"network.hidden_sizes=64,32,16"}).network().hidden_sizes(), ElementsAre(64, 32, 16));
  EXPECT_THAT(Apply({"network.hidden_sizes=[1,2]", "network.hidden_sizes=[8]"}).network().hidden_sizes(),
              ElementsAre(8));
  EXPECT_EQ(Apply({"initial_graph={edge {i: 0 j: 1}}", "initial_graph.edge=[]"}).initial_graph().edge_size(),
            0);
}

TEST(ConfigOverrideTest, AListWhoseEmptinessMeansItsDefaultCannotBeEmptied) {
  // An empty network.hidden_sizes is "not written" (the paper's [256, 256, 256]): `[]` would be ignored.
  config::RunConfig config = Apply({"network.hidden_sizes=[64]"});
  for (const std::string assignment :
       {"network.hidden_sizes=[]", "network.hidden_sizes=", "network.hidden_sizes=[ ]"}) {
    const Status status = ApplyOne(assignment, &config);
    EXPECT_EQ(status.code(), StatusCode::kInvalidArgument) << assignment;
    EXPECT_THAT(status.message(),
                HasSubstr("override '" + assignment +
                          "': network.hidden_sizes cannot be emptied: "
                          "an empty list means the default [256, 256, 256]; give at least one "
                          "layer width"));
    EXPECT_THAT(config.network().hidden_sizes(), ElementsAre(64));
  }
}

TEST(ConfigOverrideTest, AnOverrideOfAFieldTheChosenOptionDoesNotUseIsRefused) {
  config::RunConfig config;  // loss SQUARED, target MAX, epsilon LINEAR: the defaults
  const Status status = FindOverridesWithoutEffect(
      config,
      {"learner.huber_delta=2", "learner.top_fraction=0.1", "exploration.inverse_power=3", "run.seed=4"});
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(
      status.message(),
      "override 'learner.huber_delta=2' has no effect: learner.huber_delta is used only with learner.loss "
      "HUBER (add --set learner.loss=HUBER, or leave it out)\n"
      "override 'learner.top_fraction=0.1' has no effect: learner.top_fraction is used only with "
      "learner.target TOP_FRACTION_MEAN (add --set learner.target=TOP_FRACTION_MEAN, or leave it out)\n"
      "override 'exploration.inverse_power=3' has no effect: exploration.inverse_power is used only with "
      "exploration.epsilon_schedule INVERSE_POWER (add --set exploration.epsilon_schedule=INVERSE_POWER, or "
      "leave it out)");
  config.mutable_learner()->set_loss(config::LearnerConfig::HUBER);
  config.mutable_learner()->set_target(config::LearnerConfig::TOP_FRACTION_MEAN);
  config.mutable_exploration()->set_epsilon_schedule(config::ExplorationConfig::INVERSE_POWER);
  EXPECT_TRUE(FindOverridesWithoutEffect(config, {"learner.huber_delta=2", "learner.top_fraction=0.1",
                                                  "exploration.inverse_power=3"})
                  .ok());
}

TEST(ConfigOverrideTest, IndexSetsOneElementOfAList) {
  const config::RunConfig config =
      Apply({"network.hidden_sizes=[256,256,256]", "network.hidden_sizes[1]=128"});
  EXPECT_THAT(config.network().hidden_sizes(), ElementsAre(256, 128, 256));
}

TEST(ConfigOverrideTest, MessageValueReplacesTheWholeMessage) {
  const config::RunConfig config =
      Apply({"initial_graph={edge {i: 0 j: 1 w: 0.5}}", "initial_graph={preset: PAPER_AFTER agent: 2}"});
  EXPECT_EQ(config.initial_graph().preset(), config::GraphConfig::PAPER_AFTER);
  EXPECT_EQ(config.initial_graph().agent(), 2);
  EXPECT_EQ(config.initial_graph().edge_size(), 0);
}

TEST(ConfigOverrideTest, ScheduleCanBeReplacedAndItsEventsEditedByIndex) {
  const config::RunConfig config = Apply(
      {"schedule.event=[{at_episode: 30000 malfunction {agent: 0 mode: ZERO_ACTION}}]",
       "schedule.event[0].at_episode=40", "schedule.event[0].malfunction[0].agent=3",
       "schedule.event[0].malfunction[0].mode=locked_joint", "schedule.event[0].graph={preset: IDENTITY}"});
  ASSERT_EQ(config.schedule().event_size(), 1);
  const config::ScheduleEvent& event = config.schedule().event(0);
  EXPECT_EQ(event.at_episode(), 40);
  ASSERT_EQ(event.malfunction_size(), 1);
  EXPECT_EQ(event.malfunction(0).agent(), 3);
  EXPECT_EQ(event.malfunction(0).mode(), config::MalfunctionConfig::LOCKED_JOINT);
  EXPECT_EQ(event.graph().preset(), config::GraphConfig::IDENTITY);
}

TEST(ConfigOverrideTest, ChoosingTheOtherOneofMemberSwitchesTheMaximizer) {
  config::RunConfig config = Apply({"action_maximizer.random_search.num_samples=50"});
  EXPECT_EQ(config.action_maximizer().random_search().num_samples(), 50);
  ASSERT_TRUE(ApplyOne("action_maximizer.exact_quadratic={}", &config).ok());
  EXPECT_TRUE(config.action_maximizer().has_exact_quadratic());
  EXPECT_FALSE(config.action_maximizer().has_random_search());
}

TEST(ConfigOverrideTest, SpacesAroundPathAndValueAreIgnored) {
  EXPECT_EQ(Apply({"  learner.gamma = 0.9 "}).learner().gamma(), 0.9);
}

TEST(ConfigOverrideTest, AssignmentWithoutEqualsSignIsRejected) {
  config::RunConfig config;
  const Status status = ApplyOne("learner.batch_size", &config);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("override 'learner.batch_size'"));
  EXPECT_THAT(status.message(), HasSubstr("path.to.field=value"));
}

TEST(ConfigOverrideTest, UnknownFieldIsRejectedWithASuggestion) {
  config::RunConfig config;
  const Status status = ApplyOne("learner.batch_sise=256", &config);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("override 'learner.batch_sise=256'"));
  EXPECT_THAT(status.message(), HasSubstr("learner has no field 'batch_sise' (did you mean 'batch_size'?)"));
  EXPECT_THAT(ApplyOne("lerner.tau=1", &config).message(), HasSubstr("did you mean 'learner'?"));
}

TEST(ConfigOverrideTest, ValueOfTheWrongTypeNamesTheFieldAndItsType) {
  config::RunConfig config;
  Status status = ApplyOne("learner.batch_size=abc", &config);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("learner.batch_size (int32) does not take 'abc'"));
  status = ApplyOne("learner.lockstep=maybe", &config);
  EXPECT_THAT(status.message(), HasSubstr("learner.lockstep (bool)"));
  status = ApplyOne("network.hidden_sizes=[64, x]", &config);
  EXPECT_THAT(status.message(), HasSubstr("network.hidden_sizes (repeated int32)"));
  status = ApplyOne("learner.batch_size=99999999999", &config);
  EXPECT_THAT(status.message(), HasSubstr("learner.batch_size (int32)"));
}

TEST(ConfigOverrideTest, UnknownEnumValueListsTheValidOnes) {
  config::RunConfig config;
  const Status status = ApplyOne("network.activation=sigmoid", &config);
  EXPECT_THAT(status.message(),
              HasSubstr("network.activation (enum Activation {TANH, RELU}) has no value 'sigmoid'"));
}

TEST(ConfigOverrideTest, IndexOutOfRangeSaysHowManyElementsThereAre) {
  config::RunConfig config;
  const Status status = ApplyOne("schedule.event[2].at_episode=5", &config);
  EXPECT_THAT(status.message(), HasSubstr("schedule.event has 0 element(s); index 2 is out of range"));
}

TEST(ConfigOverrideTest, PathThroughAScalarOrAListWithoutIndexIsRejected) {
  config::RunConfig config;
  EXPECT_THAT(ApplyOne("learner.tau.x=1", &config).message(),
              HasSubstr("learner.tau is a double, not a message"));
  ASSERT_TRUE(ApplyOne("schedule.event=[{at_episode: 1}]", &config).ok());
  EXPECT_THAT(ApplyOne("schedule.event.at_episode=1", &config).message(),
              HasSubstr("schedule.event is a list; name an element, e.g. schedule.event[0]"));
  EXPECT_THAT(ApplyOne("learner.tau[0]=1", &config).message(), HasSubstr("learner.tau is not repeated"));
  EXPECT_THAT(ApplyOne("learner..tau=1", &config).message(), HasSubstr("is not a field path"));
  EXPECT_THAT(ApplyOne("schedule.event[x].at_episode=1", &config).message(), HasSubstr("bad index"));
}

TEST(ConfigOverrideTest, FailedOverrideLeavesTheConfigUnchanged) {
  config::RunConfig config = Apply({"learner.batch_size=64"});
  const std::string before = config.SerializeAsString();
  EXPECT_FALSE(ApplyOne("learner.batch_size=x", &config).ok());
  EXPECT_FALSE(ApplyOne("schedule.event[0].at_episode=1", &config).ok());
  EXPECT_EQ(config.SerializeAsString(), before);
}

TEST(ConfigOverrideTest, FieldPathDropsIndices) {
  EXPECT_EQ(OverrideFieldPath("schedule.event[0].at_episode=5"), "schedule.event.at_episode");
  EXPECT_EQ(OverrideFieldPath(" learner.tau =1"), "learner.tau");
  EXPECT_EQ(OverrideFieldPath("no_equals"), "");
}

}  // namespace
}  // namespace rqf
