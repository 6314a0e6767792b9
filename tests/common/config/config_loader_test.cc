// Parsing RunConfig text files: errors name file, line, column and field; the pipeline with overrides,
// defaults and validation; writing the resolved config into a run directory.
#include "common/config/config_loader.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/config/config_hash.h"

namespace rqf {
namespace {

using ::testing::HasSubstr;

// A fresh folder under the test's working directory, removed at the end.
class TempDir {
 public:
  TempDir() {
    path_ = std::filesystem::temp_directory_path() /
            ("rqf_config_loader_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path Write(const std::string& name, const std::string& contents) const {
    std::ofstream(path_ / name) << contents;
    return path_ / name;
  }

 private:
  static inline int counter_ = 0;
  std::filesystem::path path_;
};

std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream input(path);
  std::stringstream contents;
  contents << input.rdbuf();
  return contents.str();
}

TEST(ConfigLoaderTest, ParsesSectionsAndLeavesUnwrittenFieldsUnset) {
  auto config = ParseRunConfig(
      "learner { batch_size: 256 algorithm: IQF }\nnetwork { hidden_sizes: [32, 16] }\n", "inline");
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  EXPECT_EQ(config->learner().batch_size(), 256);
  EXPECT_EQ(config->learner().algorithm(), config::LearnerConfig::IQF);
  EXPECT_THAT(config->network().hidden_sizes(), ::testing::ElementsAre(32, 16));
  EXPECT_FALSE(config->learner().has_tau());
  EXPECT_FALSE(config->has_env());
}

TEST(ConfigLoaderTest, MisspeltFieldNamesFileLineColumnFieldAndSuggestion) {
  auto config =
      ParseRunConfig("run { name: \"x\" }\nlearner {\n  batch_sise: 256\n}\n", "configs/typo.textproto");
  ASSERT_FALSE(config.ok());
  EXPECT_EQ(config.status().code(), StatusCode::kInvalidArgument);
  const std::string& message = config.status().message();
  EXPECT_THAT(message, HasSubstr("configs/typo.textproto:3:3: error"));
  EXPECT_THAT(message, HasSubstr("field 'learner.batch_sise'"));
  EXPECT_THAT(message, HasSubstr("no field named \"batch_sise\""));
  EXPECT_THAT(message, HasSubstr("Did you mean 'batch_size'?"));
  EXPECT_THAT(message, HasSubstr("\n      batch_sise: 256\n      ^"));  // the source line and a caret
}

TEST(ConfigLoaderTest, MisspeltFieldDeepInsideAScheduleEventIsNamedByItsPath) {
  auto config = ParseRunConfig(
      "schedule {\n  event {\n    at_episode: 3\n    malfunction { agnt: 0 }\n  }\n}\n", "deep.textproto");
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr("deep.textproto:4:19:"));
  EXPECT_THAT(config.status().message(), HasSubstr("field 'schedule.event.malfunction.agnt'"));
  EXPECT_THAT(config.status().message(), HasSubstr("Did you mean 'agent'?"));
}

TEST(ConfigLoaderTest, UnknownTopLevelFieldIsAnError) {
  auto config = ParseRunConfig("total_episodes: 10\n", "top.textproto");
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr("top.textproto:1:1:"));
  EXPECT_THAT(config.status().message(), HasSubstr("\"total_episodes\""));
  EXPECT_THAT(config.status().message(), HasSubstr("Did you mean 'total_training_episodes'?"));
}

TEST(ConfigLoaderTest, WrongValueTypeNamesLineAndField) {
  auto config = ParseRunConfig("\nlearner {\n  batch_size: \"abc\"\n}\n", "type.textproto");
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr("type.textproto:3:15:"));
  EXPECT_THAT(config.status().message(), HasSubstr("field 'learner.batch_size'"));
  EXPECT_THAT(config.status().message(), HasSubstr("Expected integer"));
}

TEST(ConfigLoaderTest, FractionForAnIntegerFieldIsAnError) {
  auto config = ParseRunConfig("env { episode_steps: 100.5 }", "frac.textproto");
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr("frac.textproto:1:22:"));
  EXPECT_THAT(config.status().message(), HasSubstr("field 'env.episode_steps'"));
}

TEST(ConfigLoaderTest, UnknownEnumValuePointsAtTheValueAndListsTheValidOnes) {
  auto config = ParseRunConfig("network {\n  activation: TANHH\n}\n", "enum.textproto");
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr("enum.textproto:2:15:"));
  EXPECT_THAT(config.status().message(), HasSubstr("field 'network.activation'"));
  EXPECT_THAT(config.status().message(), HasSubstr("Valid values: TANH, RELU."));
}

TEST(ConfigLoaderTest, LowercaseEnumValueInAFileIsAnError) {
  // Files use the schema's spelling; only command-line overrides accept any case.
  auto config = ParseRunConfig("learner { algorithm: rqf }", "case.textproto");
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr("Valid values: RQF, IQF, SUM."));
}

TEST(ConfigLoaderTest, FieldWrittenTwiceIsAnError) {
  auto config = ParseRunConfig("learner { tau: 0.1 }\nlearner { gamma: 0.5 }\n", "twice.textproto");
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr("twice.textproto:2:1:"));
  EXPECT_THAT(config.status().message(), HasSubstr("specified multiple times"));
}

TEST(ConfigLoaderTest, MissingClosingBraceSaysTheInputEndedEarly) {
  auto config = ParseRunConfig("learner {\n  tau: 0.1\n", "brace.textproto");
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr("brace.textproto:3:1:"));
  EXPECT_THAT(config.status().message(), HasSubstr("end of input"));
}

TEST(ConfigLoaderTest, MisspeltNameOnAOneLineSectionPointsAtTheName) {
  auto config = ParseRunConfig("learner { tua: 1 }", "first.textproto");
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr("first.textproto:1:11:"));
}

TEST(ConfigLoaderTest, CommentsAndEmptyInputAreFine) {
  EXPECT_TRUE(ParseRunConfig("", "empty").ok());
  auto config = ParseRunConfig("# a comment\nlearner { # inline\n  tau: 0.5  # trailing\n}\n", "comments");
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  EXPECT_EQ(config->learner().tau(), 0.5);
}

TEST(ConfigLoaderTest, MissingFileIsNotFoundWithExitCodeTwo) {
  auto config = ReadRunConfigFile("/nonexistent/rqf/config.textproto");
  ASSERT_FALSE(config.ok());
  EXPECT_EQ(config.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(config.status().message(), HasSubstr("/nonexistent/rqf/config.textproto"));
  EXPECT_EQ(ExitCodeFor(config.status()), 2);
}

TEST(ConfigLoaderTest, FileErrorsNameTheFileAsGiven) {
  TempDir dir;
  const auto path = dir.Write("bad.textproto", "env {\n  frame_skp: 5\n}\n");
  auto config = ReadRunConfigFile(path);
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr(path.string() + ":2:3:"));
  EXPECT_EQ(ExitCodeFor(config.status()), 2);
}

TEST(ConfigLoaderTest, LoadResolvesDefaultsAndAppliesOverridesInOrder) {
  TempDir dir;
  const auto path = dir.Write("run.textproto", "run { name: \"t\" }\nlearner { batch_size: 256 }\n");
  auto config =
      LoadRunConfig(path, {"learner.batch_size=128", "learner.batch_size=64", "learner.algorithm=sum"});
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  EXPECT_EQ(config->learner().batch_size(), 64);
  EXPECT_EQ(config->learner().algorithm(), config::LearnerConfig::SUM);
  EXPECT_TRUE(config->learner().has_tau());  // resolved: explicit
  EXPECT_EQ(config->learner().tau(), 0.01);
}

TEST(ConfigLoaderTest, ValidationErrorNamesTheFileLineAndColumnWhenTheValueCameFromIt) {
  TempDir dir;
  const auto path = dir.Write("x.textproto", "learner { tau: 2 }\n");
  auto config = LoadRunConfig(path);
  ASSERT_FALSE(config.ok());
  EXPECT_EQ(config.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(config.status().message(),
              HasSubstr("learner.tau must be in (0, 1], got 2 (" + path.string() + ":1:11)"));
}

TEST(ConfigLoaderTest, ABadStabiliserValueNamesItsFileAndLine) {
  TempDir dir;
  const auto huber = dir.Write("huber.textproto", "learner {\n  loss: HUBER\n  huber_delta: -0.5\n}\n");
  auto config = LoadRunConfig(huber);
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(),
              HasSubstr("learner.huber_delta must be in (0, inf), got -0.5 (" + huber.string() + ":3:3)"));
  const auto top = dir.Write("top.textproto", "learner { target: TOP_FRACTION_MEAN top_fraction: 1.01 }\n");
  config = LoadRunConfig(top);
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr("learner.top_fraction must be in (0, 1], got 1.01 (" +
                                                   top.string() + ":1:37)"));
  const auto power =
      dir.Write("power.textproto", "exploration {\n  epsilon_schedule: INVERSE_POWER\n  inverse_power: 0\n}\n");
  config = LoadRunConfig(power);
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(),
              HasSubstr("exploration.inverse_power must be in (0, inf), got 0 (" + power.string() + ":3:3)"));
}

TEST(ConfigLoaderTest, AValueTheUserSetsTakesEffectOrIsRefused) {
  TempDir dir;
  const auto path = dir.Write("x.textproto", "learner { batch_size: 64 }\n");
  // A bad value of a field the chosen loss does not use is still refused, naming the override.
  auto config = LoadRunConfig(path, {"learner.huber_delta=-1"});
  ASSERT_FALSE(config.ok());
  EXPECT_EQ(config.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(config.status().message(),
              HasSubstr("learner.huber_delta must be in (0, inf), got -1 (--set learner.huber_delta=-1)"));
  // A good value of it has no effect with the loss SQUARED: refused, saying what would use it.
  config = LoadRunConfig(path, {"learner.huber_delta=2"});
  ASSERT_FALSE(config.ok());
  EXPECT_EQ(config.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(config.status().message(),
              HasSubstr("override 'learner.huber_delta=2' has no effect: learner.huber_delta is used only with "
                        "learner.loss HUBER"));
  config = LoadRunConfig(path, {"learner.loss=HUBER", "learner.huber_delta=2"});
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  EXPECT_EQ(config->learner().huber_delta(), 2);
  // An empty hidden_sizes would silently be the paper's [256, 256, 256].
  config = LoadRunConfig(path, {"network.hidden_sizes=[]"});
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr("network.hidden_sizes cannot be emptied"));
  config = LoadRunConfig(path, {"network.hidden_sizes=[32]"});
  ASSERT_TRUE(config.ok());
  EXPECT_EQ(config->network().hidden_sizes_size(), 1);
  // The resolved config of a run writes every field, used or not, and loads again as it is.
  ASSERT_TRUE(WriteResolvedConfig(*config, dir.path() / "run").ok());
  EXPECT_TRUE(LoadRunConfig(dir.path() / "run" / std::string(kResolvedConfigFileName)).ok());
}

TEST(ConfigLoaderTest, AnEmptyHiddenSizesInAFileIsRefusedAtItsLine) {
  TempDir dir;
  const auto path = dir.Write("x.textproto", "learner { batch_size: 64 }\nnetwork {\n  hidden_sizes: []\n}\n");
  auto config = LoadRunConfig(path);
  ASSERT_FALSE(config.ok());
  EXPECT_EQ(config.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(config.status().message(), path.string() +
                                           ":3:3: error: field 'network.hidden_sizes': an empty list means the "
                                           "default [256, 256, 256]; give at least one layer width, or leave the "
                                           "field out");
  EXPECT_TRUE(LoadRunConfig(dir.Write("y.textproto", "network { activation: TANH }\n")).ok());
}

TEST(ConfigLoaderTest, ValidationErrorOfARepeatedMessageNamesTheLineOfItsElement) {
  TempDir dir;
  const auto path = dir.Write("x.textproto",
                              "total_training_episodes: 100\n"
                              "schedule {\n"
                              "  event { at_episode: 50 graph { preset: IDENTITY } }\n"
                              "  event {\n"
                              "    at_episode: 20\n"
                              "    graph { preset: IDENTITY }\n"
                              "  }\n"
                              "}\n");
  auto config = LoadRunConfig(path);
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr("schedule.event[1].at_episode"));
  EXPECT_THAT(config.status().message(), HasSubstr("(" + path.string() + ":5:5)"));
}

TEST(ConfigLoaderTest, ValidationErrorOfAFieldTheFileLeftOutNamesItsEnclosingMessage) {
  TempDir dir;
  // An event needs at_episode (it has no default): the event's own line is named.
  const auto path = dir.Write("x.textproto", "schedule {\n  event { graph { preset: IDENTITY } }\n}\n");
  auto config = LoadRunConfig(path);
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(), HasSubstr("schedule.event[0].at_episode"));
  EXPECT_THAT(config.status().message(), HasSubstr("(" + path.string() + ":2:3)"));
}

TEST(ConfigLoaderTest, ValidationErrorNamesTheOverrideWhenTheValueCameFromIt) {
  TempDir dir;
  const auto path = dir.Write("x.textproto", "learner { tau: 0.5 }\n");
  auto config = LoadRunConfig(path, {"learner.tau=2"});
  ASSERT_FALSE(config.ok());
  EXPECT_THAT(config.status().message(),
              HasSubstr("learner.tau must be in (0, 1], got 2 (--set learner.tau=2)"));
}

TEST(ConfigLoaderTest, BadOverrideFailsTheLoadWithItsName) {
  TempDir dir;
  const auto path = dir.Write("x.textproto", "");
  auto config = LoadRunConfig(path, {"learner.bach_size=2"});
  ASSERT_FALSE(config.ok());
  EXPECT_EQ(ExitCodeFor(config.status()), 2);
  EXPECT_THAT(config.status().message(), HasSubstr("override 'learner.bach_size=2'"));
  EXPECT_THAT(config.status().message(), HasSubstr("did you mean 'batch_size'?"));
}

TEST(ConfigLoaderTest, ResolvedConfigWrittenToARunDirectoryReadsBackEqual) {
  TempDir dir;
  const auto path = dir.Write("x.textproto", "run { name: \"resolved\" }\nlearner { algorithm: IQF }\n");
  auto config = LoadRunConfig(path, {"run.root_dir=" + dir.path().string()});
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  const std::filesystem::path run_dir = RunDirectory(*config);
  EXPECT_EQ(run_dir, dir.path() / "resolved");
  ASSERT_TRUE(WriteResolvedConfig(*config, run_dir).ok());

  const std::string text = ReadAll(run_dir / kResolvedConfigFileName);
  EXPECT_THAT(text, HasSubstr("# config_hash: " + ConfigHashHex(ConfigHash(*config))));
  auto reread = LoadRunConfig(run_dir / kResolvedConfigFileName);
  ASSERT_TRUE(reread.ok()) << reread.status().ToString();
  EXPECT_EQ(reread->SerializeAsString(), config->SerializeAsString());
  EXPECT_EQ(ConfigHash(*reread), ConfigHash(*config));
  // Nothing else is left in the run directory: no temporary file of the atomic write.
  int entries = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(run_dir)) ++entries;
  EXPECT_EQ(entries, 1);
}

TEST(ConfigLoaderTest, WritingIntoAnUnwritablePlaceIsAnIoError) {
  TempDir dir;
  const auto blocker = dir.Write("file", "not a folder");
  auto config = ParseRunConfig("", "empty");
  ASSERT_TRUE(config.ok());
  const Status status = WriteResolvedConfig(*config, blocker / "run");
  EXPECT_EQ(status.code(), StatusCode::kIoError);
  EXPECT_THAT(status.message(), HasSubstr((blocker / "run").string()));
  EXPECT_EQ(ExitCodeFor(status), 1);
}

}  // namespace
}  // namespace rqf
