// --config and --set on a CLI11 command line, as every rqf process parses them.
#include "common/config/config_flags.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace rqf {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

const std::string kSmoke = std::string(RQF_SOURCE_DIR) + "/configs/smoke.textproto";

// Parses `args` (without the program name) as a process would.
void Parse(CLI::App& app, std::vector<std::string> args) {
  std::reverse(args.begin(), args.end());  // CLI11 takes them last-first
  app.parse(args);
}

TEST(ConfigFlagsTest, RepeatedSetFlagsKeepTheirOrder) {
  CLI::App app("test");
  ConfigFlags flags;
  AddConfigFlags(app, &flags);
  Parse(app, {"--config", kSmoke, "--set", "learner.batch_size=64", "--set=learner.tau=0.5", "--set",
              "network.hidden_sizes=[8,8]"});
  EXPECT_EQ(flags.config_path, kSmoke);
  EXPECT_THAT(flags.overrides,
              ElementsAre("learner.batch_size=64", "learner.tau=0.5", "network.hidden_sizes=[8,8]"));
  auto config = LoadConfigFromFlags(flags);
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  EXPECT_EQ(config->learner().batch_size(), 64);
  EXPECT_EQ(config->learner().tau(), 0.5);
  EXPECT_THAT(config->network().hidden_sizes(), ElementsAre(8, 8));
}

TEST(ConfigFlagsTest, HelpShowsNoEmptyListAsTheDefaultOfSetWhereEveryDefaultIsCaptured) {
  CLI::App app("test");
  app.option_defaults()->always_capture_default();  // as rqf-train does
  ConfigFlags flags;
  AddConfigFlags(app, &flags);
  const std::string help = app.help();
  EXPECT_THAT(help, HasSubstr("--set FIELD=VALUE"));
  EXPECT_THAT(help, ::testing::Not(HasSubstr("FIELD=VALUE=[]"))) << help;
}

TEST(ConfigFlagsTest, MissingConfigFlagIsAUsageError) {
  CLI::App app("test");
  ConfigFlags flags;
  AddConfigFlags(app, &flags);
  EXPECT_THROW(Parse(app, {"--set", "learner.tau=0.5"}), CLI::RequiredError);
}

TEST(ConfigFlagsTest, OptionalConfigFlagLeavesLoadingToTheCaller) {
  CLI::App app("test");
  ConfigFlags flags;
  AddConfigFlags(app, &flags, /*config_required=*/false);
  Parse(app, {});
  const auto config = LoadConfigFromFlags(flags);
  ASSERT_FALSE(config.ok());
  EXPECT_EQ(ExitCodeFor(config.status()), 2);
  EXPECT_THAT(config.status().message(), HasSubstr("--config"));
}

TEST(ConfigFlagsTest, BadOverrideOnTheCommandLineFailsWithExitCodeTwo) {
  CLI::App app("test");
  ConfigFlags flags;
  AddConfigFlags(app, &flags);
  Parse(app, {"--config", kSmoke, "--set", "learner.tau=2"});
  const auto config = LoadConfigFromFlags(flags);
  ASSERT_FALSE(config.ok());
  EXPECT_EQ(ExitCodeFor(config.status()), 2);
  EXPECT_THAT(config.status().message(),
              HasSubstr("learner.tau must be in (0, 1], got 2 (--set learner.tau=2)"));
}

}  // namespace
}  // namespace rqf
