// An operator's commands (rqf-ctl, idl/command.idl) as the learner takes them: each is checked against the run
// with a message the operator can act on, applied once however often it is repeated, and written to events.csv;
// a malfunction reaches the control state the actors read, a graph the update's c_j, a pause the insert credit.
#include "learner/operator_command.h"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "learner/learner_engine.h"
#include "tests/learner/learner_test_util.h"

namespace rqf {
namespace {

constexpr int kAgents = 4;

OperatorCommand Command(uint8_t kind, const std::string& id, int agent = -1) {
  OperatorCommand command;
  command.run_id(testing::kRunId);
  command.command_id(id);
  command.operator_name("tester@host");
  command.kind(kind);
  command.agent(agent);
  return command;
}

OperatorCommand Malfunction(const std::string& id, int agent, uint8_t mode, float sigma = 0) {
  OperatorCommand command = Command(kCommandMalfunction, id, agent);
  command.mode(mode);
  command.sigma(sigma);
  return command;
}

std::string ParseError(const OperatorCommand& command) {
  StatusOr<OperatorRequest> request = ParseOperatorCommand(command, testing::kRunId, kAgents);
  return request.ok() ? "" : request.status().message();
}

TEST(OperatorCommandTest, AMalfunctionNamesItsAgentModeAndSigma) {
  StatusOr<OperatorRequest> request =
      ParseOperatorCommand(Malfunction("c1", 2, kMalfunctionActionNoise, 0.3f), testing::kRunId, kAgents);
  ASSERT_TRUE(request.ok()) << request.status().ToString();
  EXPECT_EQ(request->kind, OperatorRequest::Kind::kMalfunction);
  EXPECT_EQ(request->malfunction.agent(), 2);
  EXPECT_EQ(request->malfunction.mode(), config::MalfunctionConfig::NOISY);
  EXPECT_FLOAT_EQ(float(request->malfunction.sigma()), 0.3f);
  EXPECT_TRUE(request->malfunction.active());
  EXPECT_EQ(request->Describe(), "malfunction agent 2 NOISY sigma 0.3");
}

TEST(OperatorCommandTest, InvalidCommandsAreRejectedWithWhatIsWrong) {
  EXPECT_NE(ParseError(Malfunction("c", 4, kMalfunctionZeroAction)).find("agent 4 is not an agent"), std::string::npos);
  EXPECT_NE(ParseError(Malfunction("c", -1, kMalfunctionZeroAction)).find("needs an agent"), std::string::npos);
  EXPECT_NE(ParseError(Malfunction("c", 1, kMalfunctionNone)).find("mode 0"), std::string::npos);
  EXPECT_NE(ParseError(Malfunction("c", 1, 9)).find("mode 9"), std::string::npos);
  EXPECT_NE(ParseError(Malfunction("c", 1, kMalfunctionActionNoise, 0)).find("sigma > 0"), std::string::npos);
  EXPECT_NE(ParseError(Command(kCommandPause, "c", 1)).find("pause takes no agent"), std::string::npos);
  EXPECT_NE(ParseError(Command(42, "c")).find("kind 42 is unknown"), std::string::npos);
  EXPECT_NE(ParseError(Command(kCommandStatus, "")).find("no command_id"), std::string::npos);

  OperatorCommand other_run = Command(kCommandStop, "c");
  other_run.run_id("another-run");
  EXPECT_NE(ParseError(other_run).find("for run 'another-run'"), std::string::npos);

  OperatorCommand heavy = Command(kCommandGraph, "c");
  CommandEdge edge;
  edge.i(0);
  edge.j(1);
  edge.w(1.5f);
  heavy.graph_edges().push_back(edge);
  EXPECT_NE(ParseError(heavy).find("weight 1.5"), std::string::npos);

  OperatorCommand outside = Command(kCommandGraph, "c");
  edge.w(0.5f);
  edge.j(7);
  outside.graph_edges().push_back(edge);
  EXPECT_NE(ParseError(outside).find("outside the team"), std::string::npos);

  OperatorCommand after_nobody = Command(kCommandGraph, "c");
  after_nobody.graph_preset(kGraphPresetPaperAfter);
  EXPECT_NE(ParseError(after_nobody).find("needs an agent"), std::string::npos);
}

TEST(OperatorCommandTest, TheLedgerKeepsTheNewestReplies) {
  CommandLedger ledger(/*capacity=*/2);
  for (const char* id : {"a", "b", "c"}) {
    CommandReply reply;
    reply.command_id(id);
    reply.message(std::string("reply ") + id);
    ledger.Remember(reply, /*request=*/"status");
  }
  EXPECT_EQ(ledger.Find("a"), nullptr);
  ASSERT_NE(ledger.Find("c"), nullptr);
  EXPECT_EQ(ledger.Find("c")->reply.message(), "reply c");
  EXPECT_EQ(ledger.Find("c")->request, "status");
}

class EngineCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    run_dir_ = std::filesystem::temp_directory_path() /
               ("rqf-operator-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(run_dir_);
    LearnerEngineOptions options;
    options.run_id = testing::kRunId;
    options.run_dir = run_dir_;
    auto engine = LearnerEngine::Create(testing::SmallConfig(), options);
    ASSERT_TRUE(engine.ok()) << engine.status().ToString();
    engine_ = std::move(engine).value();
  }
  void TearDown() override {
    engine_.reset();
    std::filesystem::remove_all(run_dir_);
  }

  std::vector<std::string> Events() const {
    std::ifstream in(run_dir_ / "events.csv");
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
  }

  std::filesystem::path run_dir_;
  std::unique_ptr<LearnerEngine> engine_;
};

TEST_F(EngineCommandTest, AMalfunctionReachesTheControlStateOnceAndARepairEndsIt) {
  const CommandReply first = engine_->ApplyCommand(Malfunction("m1", 1, kMalfunctionZeroAction));
  EXPECT_EQ(first.result(), kReplyApplied) << first.message();
  EXPECT_EQ(first.command_id(), "m1");
  Control control = engine_->ControlState();
  ASSERT_EQ(control.malfunctions().size(), 1u);
  EXPECT_EQ(control.malfunctions()[0].agent(), 1u);
  EXPECT_EQ(control.malfunctions()[0].mode(), kMalfunctionZeroAction);
  EXPECT_EQ(engine_->Stats().phase, 1);

  // A retransmission: the first reply again, nothing applied a second time.
  const CommandReply again = engine_->ApplyCommand(Malfunction("m1", 1, kMalfunctionZeroAction));
  EXPECT_EQ(again.result(), kReplyDuplicate);
  EXPECT_EQ(again.message(), first.message());
  EXPECT_EQ(engine_->Stats().phase, 1);

  EXPECT_EQ(engine_->ApplyCommand(Command(kCommandRepair, "r1", 1)).result(), kReplyApplied);
  EXPECT_TRUE(engine_->ControlState().malfunctions().empty());
  EXPECT_EQ(engine_->Stats().phase, 2);

  const std::vector<std::string> events = Events();
  ASSERT_EQ(events.size(), 4u) << "a header, the malfunction, its repeat, the repair";
  EXPECT_EQ(events[0], "global_episode,env_steps,updates,command_id,operator,kind,request,result,message");
  EXPECT_EQ(events[1].rfind("0,0,0,m1,tester@host,malfunction,malfunction agent 1 ZERO_ACTION,applied,", 0), 0u)
      << events[1];
  EXPECT_NE(events[2].find(",duplicate,"), std::string::npos) << events[2];
  EXPECT_NE(events[3].find("repair agent 1,applied"), std::string::npos) << events[3];
}

TEST_F(EngineCommandTest, ACommandIdReusedForAnotherCommandIsRejectedNotTakenForARepeat) {
  ASSERT_EQ(engine_->ApplyCommand(Command(kCommandPause, "same")).result(), kReplyApplied);
  const CommandReply resume = engine_->ApplyCommand(Command(kCommandResume, "same"));
  EXPECT_EQ(resume.result(), kReplyRejected);
  EXPECT_NE(resume.message().find("already used for another command ('pause')"), std::string::npos)
      << resume.message();
  EXPECT_TRUE(engine_->Stats().operator_paused);  // nothing applied: the operator must resend with a new id
  EXPECT_EQ(engine_->ApplyCommand(Command(kCommandResume, "other")).result(), kReplyApplied);
  EXPECT_FALSE(engine_->Stats().operator_paused);
}

TEST_F(EngineCommandTest, ARepairOfALegThatIsNotBrokenIsRejectedAndStartsNoPhase) {
  const CommandReply reply = engine_->ApplyCommand(Command(kCommandRepair, "r1", 2));
  EXPECT_EQ(reply.result(), kReplyRejected);
  EXPECT_NE(reply.message().find("agent 2 is not broken"), std::string::npos) << reply.message();
  EXPECT_EQ(engine_->Stats().phase, 0);
}

TEST_F(EngineCommandTest, AGraphCommandChangesTheTeamWeights) {
  OperatorCommand graph = Command(kCommandGraph, "g1", 3);
  graph.graph_preset(kGraphPresetPaperAfter);
  const CommandReply reply = engine_->ApplyCommand(graph);
  ASSERT_EQ(reply.result(), kReplyApplied) << reply.message();
  // PAPER_AFTER(3): every edge into agent 3 at 0.1.
  const Control control = engine_->ControlState();
  for (const GraphEdge& edge : control.graph_edges()) {
    EXPECT_FLOAT_EQ(edge.w(), edge.j() == 3 ? 0.1f : 1.0f) << edge.i() << " -> " << edge.j();
  }
  EXPECT_NE(reply.status_json().find("\"team_weights\":[4,4,4,0.4]"), std::string::npos) << reply.status_json();
}

TEST_F(EngineCommandTest, APauseWithholdsTheInsertCreditUntilResume) {
  auto allowed_beyond_received = [&] {
    int64_t credit = 0;
    const Control control = engine_->ControlState();
    for (const InsertCredit& c : control.insert_credit()) {
      credit += int64_t(c.env_steps_allowed()) - int64_t(c.env_steps_received());
    }
    return credit;
  };
  ASSERT_GT(allowed_beyond_received(), 0);
  EXPECT_EQ(engine_->ApplyCommand(Command(kCommandPause, "p1")).result(), kReplyApplied);
  EXPECT_EQ(allowed_beyond_received(), 0);
  EXPECT_TRUE(engine_->Stats().operator_paused);
  EXPECT_NE(engine_->StatusJson().find("\"operator_paused\":true"), std::string::npos);
  EXPECT_EQ(engine_->ApplyCommand(Command(kCommandResume, "p2")).result(), kReplyApplied);
  EXPECT_GT(allowed_beyond_received(), 0);
}

TEST_F(EngineCommandTest, ACheckpointCommandWritesOne) {
  const CommandReply reply = engine_->ApplyCommand(Command(kCommandCheckpoint, "k1"));
  ASSERT_EQ(reply.result(), kReplyApplied) << reply.message();
  const std::string prefix = "checkpoint ";
  ASSERT_EQ(reply.message().rfind(prefix, 0), 0u) << reply.message();
  EXPECT_TRUE(std::filesystem::exists(reply.message().substr(prefix.size())));
}

TEST_F(EngineCommandTest, ARejectedCommandChangesNothingAndIsRecorded) {
  const Control before = engine_->ControlState();
  const CommandReply reply = engine_->ApplyCommand(Malfunction("bad", 7, kMalfunctionZeroAction));
  EXPECT_EQ(reply.result(), kReplyRejected);
  EXPECT_NE(reply.message().find("agent 7"), std::string::npos) << reply.message();
  EXPECT_TRUE(engine_->ControlState() == before);
  EXPECT_EQ(engine_->Stats().phase, 0);
  const std::vector<std::string> events = Events();
  ASSERT_EQ(events.size(), 2u);
  EXPECT_NE(events[1].find(",bad,tester@host,malfunction,,rejected,"), std::string::npos) << events[1];
}

TEST_F(EngineCommandTest, StatusDescribesTheRun) {
  const CommandReply reply = engine_->ApplyCommand(Command(kCommandStatus, "s1"));
  EXPECT_EQ(reply.result(), kReplyApplied);
  for (const char* field : {"\"run_id\":\"test-run\"", "\"algorithm\":\"RQF\"", "\"control_phase\":\"warmup\"",
                            "\"phase\":0", "\"global_episodes\":0", "\"malfunctions\":[]",
                            "\"detection\":{\"enabled\":false,\"detections\":0,\"last_agent\":null}",
                            "\"last_eval\":null"}) {
    EXPECT_NE(reply.status_json().find(field), std::string::npos) << field << " in " << reply.status_json();
  }
}

}  // namespace
}  // namespace rqf
