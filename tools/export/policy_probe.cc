#include "tools/export/policy_probe.h"

#include <fmt/core.h>

#include <span>
#include <string>

#include "actor/acting_policy.h"
#include "actor/actor_worker.h"
#include "actor/ant_env.h"
#include "actor/ant_model.h"
#include "actor/checkpoint_policy.h"
#include "common/atomic_file.h"
#include "common/config/learning_specs.h"

namespace rqf {

Status WritePolicyProbe(const checkpoint::Checkpoint& checkpoint, const ProbeOptions& options,
                        const std::filesystem::path& path) {
  const config::RunConfig& config = checkpoint.config();
  const QFunctionalSpec spec = QFunctionalSpecFromConfig(config, kObsDim, kActionDim);
  RQF_ASSIGN_OR_RETURN(std::unique_ptr<ActingPolicy> acting, LoadActingPolicy(checkpoint));
  ActingPolicy& policy = *acting;
  std::shared_ptr<const AntModel> model;
  try {
    model = AntModel::Load(config.env().asset_dir());
  } catch (const std::exception& e) {
    return InvalidArgumentError(std::string("the Ant model: ") + e.what());
  }
  AntEnv env(model, AntEnvConfigFromRunConfig(config, options.seed));
  ExplorationOptions exploration;
  exploration.epsilon = options.epsilon;
  exploration.gaussian_sigma = config.exploration().gaussian_sigma();
  Rng rng(options.seed);

  const bool exact = spec.basis.family == BasisFamily::kPolynomial && spec.basis.order == 2;
  const int k = BasisSize(spec.basis.order, spec.basis.action_dim);
  std::string csv = "agent";
  for (int i = 0; i < kObsDim; ++i) csv += fmt::format(",obs_{}", i);
  for (int i = 0; i < k; ++i) csv += fmt::format(",coef_{}", i);
  if (exact) csv += ",greedy_0,greedy_1,greedy_q";
  csv += "\n";

  Matrix<float> observations(kObsDim, kNumAgents), actions, greedy_action;
  Vector<float> greedy_value;
  MlpWorkspace<float> ws;
  env.Reset();
  for (int64_t step = 0; step < options.steps; ++step) {
    if (env.episode_over()) env.Reset();
    const JointObservation& now = env.observations();
    for (int j = 0; j < kNumAgents; ++j) {
      for (int i = 0; i < kObsDim; ++i) observations(i, j) = now[j][i];
    }
    for (int j = 0; j < kNumAgents; ++j) {
      const QFunctional<float>& agent = policy.agent(j);
      agent.Coefficients(observations.col(j), &ws);
      const Matrix<float> coefficients = ws.output();  // (K x 1)
      csv += std::to_string(j);
      for (int i = 0; i < kObsDim; ++i) csv += fmt::format(",{:.9g}", observations(i, j));
      for (int i = 0; i < k; ++i) csv += fmt::format(",{:.9g}", coefficients(i, 0));
      if (exact) {
        const ActionMaximizer<float> maximizer(agent.basis(), {MaximizerMethod::kExactQuadratic});
        maximizer.Maximize(coefficients, rng, &greedy_value, &greedy_action);
        csv += fmt::format(",{:.9g},{:.9g},{:.9g}", greedy_action(0, 0), greedy_action(1, 0), greedy_value[0]);
      }
      csv += "\n";
    }
    policy.Act(observations, exploration, rng, &actions);
    JointAction action{};
    for (int j = 0; j < kNumAgents; ++j) action[j] = {actions(0, j), actions(1, j)};
    env.Step(action);
  }
  return WriteFileAtomically(path, csv);
}

}  // namespace rqf
