// The TD update with learner.matmul_precision BF16 against the same update in FP32 (whose gradients the
// finite-difference checks of td_update_test verify), on the paper's network.
#include <cmath>

#include <gtest/gtest.h>

#include "common/learning/td_update.h"
#include "tests/common/learning/td_update_test_util.h"

namespace rqf {
namespace {

using testing_util::RandomBatch;

#define SKIP_WITHOUT_BF16()                                                       \
  do {                                                                            \
    if (const std::string reason = Bf16MatmulUnsupportedReason(); !reason.empty()) \
      GTEST_SKIP() << "no bf16 products on this CPU: " << reason;                 \
  } while (0)

QFunctionalSpec PaperSpec() { return QFunctionalSpec{}; }  // obs 42, 3 x 256 tanh, K = 6

std::vector<AgentNetworks<float>> PaperTeam(int agents, uint64_t seed) {
  return MakeTeam<float>(agents, PaperSpec(), AdamOptions{}, Rng(seed));
}

UpdateOptions Options(MatmulPrecision precision) {
  UpdateOptions options;
  options.matmul_precision = precision;
  return options;
}

double RelativeError(const Vector<float>& x, const Vector<float>& y) {
  return double((x - y).norm()) / double(y.norm());
}

void ExpectGradientsMatchFp32(UpdateRule rule, BootstrapTarget target) {
  SKIP_WITHOUT_BF16();
  const int agents = 4;
  const auto team = PaperTeam(agents, 1);
  const JointBatch<float> batch = RandomBatch<float>(agents, 42, 256, 2);
  const std::vector<double> weights = {1.7, 0.4, 2.5, 1.0};
  UpdateOptions fp32_options = Options(MatmulPrecision::kFp32), bf16_options = Options(MatmulPrecision::kBf16);
  fp32_options.target = bf16_options.target = target;
  TdUpdater<float> fp32(fp32_options, nullptr), bf16(bf16_options, nullptr);
  Rng fp32_rng(42), bf16_rng(42);  // the same candidate actions
  const UpdateDiagnostics a = fp32.ComputeLossAndGradients(rule, team, batch, weights, fp32_rng);
  const UpdateDiagnostics b = bf16.ComputeLossAndGradients(rule, team, batch, weights, bf16_rng);
  EXPECT_NEAR(b.loss, a.loss, 1e-2 * a.loss);
  EXPECT_NEAR(b.gradient_norm, a.gradient_norm, 1e-2 * a.gradient_norm);
  for (int j = 0; j < agents; ++j) {
    const double error = RelativeError(bf16.gradient(j), fp32.gradient(j));
    EXPECT_LT(error, 1e-2) << "agent " << j;
    EXPECT_GT(error, 0.0) << "agent " << j << ": the bf16 products did not run";
  }
}

TEST(TdUpdateBf16Test, RelationalGradientsMatchFp32WithinBf16Precision) {
  ExpectGradientsMatchFp32(UpdateRule::kRelational, BootstrapTarget::kMax);
}

TEST(TdUpdateBf16Test, IndependentGradientsMatchFp32WithinBf16Precision) {
  ExpectGradientsMatchFp32(UpdateRule::kIndependent, BootstrapTarget::kMax);
}

TEST(TdUpdateBf16Test, DoubleTargetGradientsMatchFp32WithinBf16Precision) {
  ExpectGradientsMatchFp32(UpdateRule::kRelational, BootstrapTarget::kDouble);
}

// Ten RQF updates from the same start: the losses and Q values stay within bf16's precision of fp32's, the
// networks move by nearly the same steps, and the parameters stay fp32 (not rounded to bf16).
TEST(TdUpdateBf16Test, TenRelationalUpdatesFollowTheFp32Updates) {
  SKIP_WITHOUT_BF16();
  const int agents = 4;
  auto fp32_team = PaperTeam(agents, 3), bf16_team = PaperTeam(agents, 3);
  std::vector<Vector<float>> start;
  for (const auto& agent : fp32_team) start.push_back(agent.prediction.network().parameters());
  const JointBatch<float> batch = RandomBatch<float>(agents, 42, 256, 4);
  const RelationalGraph graph = RelationalGraph::PaperAfter(agents, 1);
  ThreadPool pool(2);
  TdUpdater<float> fp32(Options(MatmulPrecision::kFp32), &pool), bf16(Options(MatmulPrecision::kBf16), &pool);
  Rng fp32_rng(5), bf16_rng(5);
  for (int i = 0; i < 10; ++i) {
    const UpdateDiagnostics a = fp32.RelationalUpdate(fp32_team, batch, graph, fp32_rng);
    const UpdateDiagnostics b = bf16.RelationalUpdate(bf16_team, batch, graph, bf16_rng);
    EXPECT_NEAR(b.loss, a.loss, 2e-2 * a.loss) << "update " << i;
    EXPECT_NEAR(b.mean_q, a.mean_q, 2e-2 * std::abs(a.mean_q) + 1e-3) << "update " << i;
  }
  for (int j = 0; j < agents; ++j) {
    const Vector<float> fp32_step = fp32_team[j].prediction.network().parameters() - start[j];
    const Vector<float> bf16_step = bf16_team[j].prediction.network().parameters() - start[j];
    // Adam's steps are nearly sign(g) * lr at first, so a gradient component that bf16 flips moves the other
    // way: the two steps agree closely, not to 1e-2.
    EXPECT_LT(RelativeError(bf16_step, fp32_step), 0.2) << "agent " << j;
    const Vector<float>& target = bf16_team[j].target.network().parameters();
    EXPECT_LT(RelativeError(target, fp32_team[j].target.network().parameters()), 1e-3) << "agent " << j;
  }
  // Master weights stay fp32: most of them are no bf16 numbers.
  const Vector<float>& p = bf16_team[0].prediction.network().parameters();
  Vector<float> rounded(p.size());
  std::vector<uint16_t> bits(p.size());
  RoundToBf16(p.data(), bits.data(), p.size());
  Bf16ToFloat(bits.data(), rounded.data(), p.size());
  EXPECT_GT((rounded - p).cwiseAbs().maxCoeff(), 0.f);
}

TEST(TdUpdateBf16Test, UpdatesAreBitIdenticalWhateverTheThreadCount) {
  SKIP_WITHOUT_BF16();
  const JointBatch<float> batch = RandomBatch<float>(4, 42, 128, 12);
  const RelationalGraph graph = RelationalGraph::PaperAfter(4, 1);
  auto run = [&](int threads) {
    auto team = PaperTeam(4, 13);
    ThreadPool pool(threads);
    TdUpdater<float> updater(Options(MatmulPrecision::kBf16), &pool);
    Rng rng(99);
    std::vector<double> losses;
    for (int i = 0; i < 3; ++i) losses.push_back(updater.RelationalUpdate(team, batch, graph, rng).loss);
    std::vector<Vector<float>> params;
    for (auto& a : team) params.push_back(a.prediction.network().parameters());
    return std::make_pair(losses, params);
  };
  const auto one = run(1);
  const auto two = run(2);
  EXPECT_EQ(one.first, two.first);
  EXPECT_EQ(one.second, two.second);
}

TEST(TdUpdateBf16Test, OptionsValidateOnThisCpuAndDoubleNetworksAreRefused) {
  SKIP_WITHOUT_BF16();
  EXPECT_EQ(Options(MatmulPrecision::kBf16).Validate(BasisSpec{}), "");
  EXPECT_DEATH(TdUpdater<double>(Options(MatmulPrecision::kBf16), nullptr), "");
}

}  // namespace
}  // namespace rqf
