// TeamLearner, the update path alone: an update moves the team, a checkpoint's encoding restores a learner that
// continues bit for bit, a checkpoint of another shape is refused, and with observation normalisation the
// published weights are the checkpoint's raw-observation policy (the folding itself:
// observation_normalizer_test and tests/tools/export/export_normalized_test.py).
#include "learner/team_learner.h"

#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "common/rng.h"
#include "learner/replay_buffer.h"
#include "tests/learner/learner_test_util.h"

namespace rqf {
namespace {

using testing::SmallConfig;

constexpr ReplayShape kShape{.num_agents = 4, .observation_dim = 42, .action_dim = 2};

// A replay of `steps` random joint transitions, one episode chained step to step.
std::unique_ptr<ReplayBuffer> FilledReplay(int steps, uint64_t seed) {
  auto replay = std::make_unique<ReplayBuffer>(4000, kShape);
  Rng rng(seed);
  Matrix<float> obs(42, 4), actions(2, 4), next(42, 4);
  int64_t previous = -1;
  for (int t = 0; t < steps; ++t) {
    for (int i = 0; i < obs.size(); ++i) obs.data()[i] = float(rng.Uniform(-2, 3));
    for (int i = 0; i < next.size(); ++i) next.data()[i] = float(rng.Uniform(-2, 3));
    for (int i = 0; i < actions.size(); ++i) actions.data()[i] = float(rng.Uniform(-1, 1));
    previous = replay->Insert(obs, actions, float(rng.Uniform(-1, 1)), rng.Uniform() < 0.05, next, previous);
  }
  return replay;
}

std::vector<float> Parameters(const TeamLearner& learner, int agent) {
  const Vector<float>& p = learner.team()[size_t(agent)].prediction.network().parameters();
  return std::vector<float>(p.data(), p.data() + p.size());
}

TEST(TeamLearnerTest, TheConfigsOwnSettingsPassTheCheck) {
  EXPECT_EQ(TeamLearner::CheckConfig(SmallConfig(), kShape), "");
}

TEST(TeamLearnerTest, AnUpdateMovesEveryAgentsPredictionNetwork) {
  TeamLearner learner(SmallConfig(), kShape, nullptr);
  const auto replay = FilledReplay(200, 1);
  std::vector<std::vector<float>> before;
  for (int j = 0; j < 4; ++j) before.push_back(Parameters(learner, j));
  const UpdateDiagnostics diagnostics = learner.Update(*replay, RelationalGraph::Identity(4));
  EXPECT_TRUE(std::isfinite(diagnostics.loss));
  for (int j = 0; j < 4; ++j) EXPECT_NE(Parameters(learner, j), before[size_t(j)]) << "agent " << j;
}

TEST(TeamLearnerTest, ALearnerRestoredFromItsEncodingContinuesBitForBit) {
  for (const std::string extra : {"", "network { observation_normalization: true }",
                                  "learner { algorithm: IQF target: TWIN_MIN }"}) {
    SCOPED_TRACE(extra);
    const config::RunConfig config = SmallConfig(extra);
    const auto replay = FilledReplay(300, 2);
    TeamLearner original(config, kShape, nullptr);
    for (int u = 0; u < 3; ++u) original.Update(*replay, RelationalGraph::Identity(4));
    checkpoint::Checkpoint encoded;
    original.Encode(&encoded);

    TeamLearner restored(config, kShape, nullptr);
    auto state = restored.Decode(encoded, "test");
    ASSERT_TRUE(state.ok()) << state.status().ToString();
    restored.SetState(std::move(state).value());
    for (int u = 0; u < 2; ++u) {
      original.Update(*replay, RelationalGraph::Identity(4));
      restored.Update(*replay, RelationalGraph::Identity(4));
    }
    for (int j = 0; j < 4; ++j) EXPECT_EQ(Parameters(restored, j), Parameters(original, j)) << "agent " << j;
  }
}

TEST(TeamLearnerTest, ACheckpointWithoutTheTwinTeamIsRefusedAndChangesNothing) {
  TeamLearner plain(SmallConfig(), kShape, nullptr);
  checkpoint::Checkpoint encoded;
  plain.Encode(&encoded);
  TeamLearner twin(SmallConfig("learner { target: TWIN_MIN }"), kShape, nullptr);
  const std::vector<float> before = Parameters(twin, 0);
  const auto state = twin.Decode(encoded, "resuming from x");
  ASSERT_FALSE(state.ok());
  EXPECT_EQ(state.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(state.status().message().find("resuming from x: 4 agents and 0 twin agents, expected 4 and 4"),
            std::string::npos)
      << state.status().ToString();
  EXPECT_EQ(Parameters(twin, 0), before);
}

TEST(TeamLearnerTest, ACheckpointWithoutItsRandomStreamsIsDataLoss) {
  TeamLearner learner(SmallConfig(), kShape, nullptr);
  checkpoint::Checkpoint encoded;
  learner.Encode(&encoded);
  encoded.clear_rng();
  EXPECT_EQ(learner.Decode(encoded, "test").status().code(), StatusCode::kDataLoss);
}

TEST(TeamLearnerTest, WithNormalisationThePublishedWeightsAreTheCheckpointsRawObservationPolicy) {
  TeamLearner learner(SmallConfig("network { observation_normalization: true }"), kShape, nullptr);
  const auto replay = FilledReplay(200, 3);
  // The statistics come from what Observe saw: observations of mean ~0.5 and spread ~1.4 per input.
  Rng rng(4);
  Matrix<float> observed(42, 4);
  for (int n = 0; n < 500; ++n) {
    for (int i = 0; i < observed.size(); ++i) observed.data()[i] = float(rng.Uniform(-2, 3));
    learner.Observe(observed);
  }
  learner.Update(*replay, RelationalGraph::Identity(4));
  Params params;
  learner.FillWeights(&params);
  ASSERT_EQ(params.agents().size(), 4u);
  checkpoint::Checkpoint encoded;
  learner.Encode(&encoded);
  for (int j = 0; j < 4; ++j) {
    // The published values are the checkpoint's raw-observation policy; the trained network differs from it.
    const std::vector<float>& published = params.agents()[size_t(j)].values();
    EXPECT_EQ(published, std::vector<float>(encoded.agents(j).prediction().begin(),
                                            encoded.agents(j).prediction().end()));
    EXPECT_NE(published, Parameters(learner, j));
    const std::vector<uint32_t>& sizes = params.agents()[size_t(j)].layer_sizes();
    ASSERT_EQ(sizes.size(), 3u);  // input, the one hidden layer of 32, the basis coefficients
    EXPECT_EQ(sizes[0], 42u);
    EXPECT_EQ(sizes[1], 32u);
  }
}

}  // namespace
}  // namespace rqf
