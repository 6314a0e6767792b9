// rqf-ctl's command line as the OperatorCommand it sends: names become the wire's values, and a typo is refused
// before anything is sent.
#include "tools/ctl/command_builder.h"

#include <gtest/gtest.h>

namespace rqf::ctl {
namespace {

// CommandArgs field by field, as the flags fill it.
struct Args : CommandArgs {
  explicit Args(const char* name) { kind = name; }
  Args& Agent(int value) { agent = value; return *this; }
  Args& Mode(const char* value) { mode = value; return *this; }
  Args& Sigma(double value) { sigma = value; return *this; }
  Args& Preset(const char* value) { preset = value; return *this; }
  Args& Edges(const char* value) { edges = value; return *this; }
};

StatusOr<OperatorCommand> Build(const CommandArgs& args) { return BuildCommand(args, "run-1", "id-1", "me@host"); }

TEST(CommandBuilderTest, AMalfunctionCarriesItsAgentModeAndSigma) {
  const Args args = Args("malfunction").Agent(3).Mode("noisy").Sigma(0.3);
  StatusOr<OperatorCommand> command = Build(args);
  ASSERT_TRUE(command.ok()) << command.status().ToString();
  EXPECT_EQ(command->run_id(), "run-1");
  EXPECT_EQ(command->command_id(), "id-1");
  EXPECT_EQ(command->operator_name(), "me@host");
  EXPECT_EQ(command->kind(), kCommandMalfunction);
  EXPECT_EQ(command->agent(), 3);
  EXPECT_EQ(command->mode(), kMalfunctionActionNoise);
  EXPECT_FLOAT_EQ(command->sigma(), 0.3f);
}

TEST(CommandBuilderTest, AGraphIsAPresetOrAnEdgeList) {
  StatusOr<OperatorCommand> preset = Build(Args("graph").Agent(1).Preset("paper_after"));
  ASSERT_TRUE(preset.ok());
  EXPECT_EQ(preset->graph_preset(), kGraphPresetPaperAfter);
  EXPECT_EQ(preset->agent(), 1);

  StatusOr<OperatorCommand> edges = Build(Args("graph").Edges("0:0:1,0:1:0.5,3:2:0"));
  ASSERT_TRUE(edges.ok()) << edges.status().ToString();
  EXPECT_EQ(edges->graph_preset(), kGraphPresetEdges);
  ASSERT_EQ(edges->graph_edges().size(), 3u);
  EXPECT_EQ(edges->graph_edges()[1].i(), 0u);
  EXPECT_EQ(edges->graph_edges()[1].j(), 1u);
  EXPECT_FLOAT_EQ(edges->graph_edges()[1].w(), 0.5f);
  EXPECT_EQ(edges->graph_edges()[2].i(), 3u);
}

TEST(CommandBuilderTest, TyposAreRefusedNamingTheFlag) {
  auto error = [](const CommandArgs& args) {
    StatusOr<OperatorCommand> command = Build(args);
    return command.ok() ? std::string() : command.status().message();
  };
  EXPECT_NE(error(Args("explode")).find("unknown command 'explode'"), std::string::npos);
  EXPECT_NE(error(Args("malfunction").Agent(1).Mode("broken")).find("--mode 'broken'"), std::string::npos);
  EXPECT_NE(error(Args("malfunction").Agent(1).Mode("noisy")).find("--sigma > 0"), std::string::npos);
  EXPECT_NE(error(Args("malfunction").Agent(1).Mode("inverted").Sigma(0.2)).find("noisy only"),
            std::string::npos);
  EXPECT_NE(error(Args("graph")).find("--preset or --edges"), std::string::npos);
  EXPECT_NE(error(Args("graph").Preset("identity").Edges("0:1:1")).find("not both"), std::string::npos);
  EXPECT_NE(error(Args("graph").Preset("ring")).find("--preset 'ring'"), std::string::npos);
  EXPECT_NE(error(Args("graph").Edges("0:1")).find("'0:1' is not i:j:w"), std::string::npos);
  EXPECT_NE(error(Args("graph").Edges("0:1:heavy")).find("'0:1:heavy'"), std::string::npos);
  EXPECT_NE(error(Args("graph").Edges("-1:1:1")).find("'-1:1:1'"), std::string::npos);
}

TEST(CommandBuilderTest, CommandsWithoutArgumentsNeedNone) {
  for (const char* kind : {"status", "checkpoint", "pause", "resume", "stop"}) {
    StatusOr<OperatorCommand> command = Build(Args(kind));
    ASSERT_TRUE(command.ok()) << kind;
    EXPECT_EQ(command->agent(), -1) << kind;
  }
}

}  // namespace
}  // namespace rqf::ctl
