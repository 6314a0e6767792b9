#include "common/learning/td_update.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <type_traits>

#include <spdlog/spdlog.h>

namespace rqf {

const char* BootstrapTargetName(BootstrapTarget target) {
  switch (target) {
    case BootstrapTarget::kMax:
      return "max";
    case BootstrapTarget::kDouble:
      return "double";
    case BootstrapTarget::kTopFractionMean:
      return "top_fraction_mean";
    case BootstrapTarget::kTwinMin:
      return "twin_min";
  }
  return "unknown";
}

int UpdateOptions::TopCount() const {
  return std::max(1, int(std::lround(top_fraction * maximizer.num_samples)));
}

std::string UpdateOptions::Validate(const BasisSpec& basis) const {
  if (std::string error = maximizer.Validate(basis); !error.empty()) return error;
  if (loss.kind == TdLoss::kHuber && !(loss.huber_delta > 0)) {
    return "loss.huber_delta must be > 0, got " + std::to_string(loss.huber_delta);
  }
  if (target == BootstrapTarget::kTopFractionMean) {
    if (maximizer.method != MaximizerMethod::kRandomSearch) {
      return "target top_fraction_mean needs the random-search maximizer";
    }
    if (!(top_fraction > 0 && top_fraction <= 1)) {
      return "top_fraction must be in (0, 1], got " + std::to_string(top_fraction);
    }
  }
  if (!(max_gradient_norm >= 0)) return "max_gradient_norm must be >= 0, got " + std::to_string(max_gradient_norm);
  if (!(reward_clip >= 0)) return "reward_clip must be >= 0, got " + std::to_string(reward_clip);
  if (!(team_weight_mean >= 0) || !std::isfinite(team_weight_mean)) {
    return "team_weight_mean must be >= 0 and finite, got " + std::to_string(team_weight_mean);
  }
  if (!(share_loss_weight >= 0) || !std::isfinite(share_loss_weight)) {
    return "share_loss_weight must be >= 0 and finite, got " + std::to_string(share_loss_weight);
  }
  if (!(reward_scale > 0) || !std::isfinite(reward_scale)) {
    return "reward_scale must be > 0 and finite, got " + std::to_string(reward_scale);
  }
  if (matmul_precision == MatmulPrecision::kBf16) {
    if (std::string reason = Bf16MatmulUnsupportedReason(); !reason.empty()) return "matmul_precision BF16: " + reason;
  }
  return "";
}

template <typename Scalar>
AgentNetworks<Scalar>::AgentNetworks(const QFunctionalSpec& spec, const AdamOptions& adam, Rng& rng)
    : prediction(spec), target(spec), optimizer(prediction.network().num_parameters(), adam) {
  prediction.network().Initialize(rng);
  target.network().parameters() = prediction.network().parameters();
}

template <typename Scalar>
std::vector<AgentNetworks<Scalar>> MakeTeam(int num_agents, const QFunctionalSpec& spec, const AdamOptions& adam,
                                            const Rng& rng) {
  std::vector<AgentNetworks<Scalar>> team;
  team.reserve(num_agents);
  for (int j = 0; j < num_agents; ++j) {
    Rng agent_rng = rng.Derive(j);
    team.emplace_back(spec, adam, agent_rng);
  }
  return team;
}

template <typename Scalar>
void JointBatch<Scalar>::Resize(int num_agents, int obs_dim, int action_dim, int batch_size) {
  observations.assign(num_agents, Matrix<Scalar>::Zero(obs_dim, batch_size));
  actions.assign(num_agents, Matrix<Scalar>::Zero(action_dim, batch_size));
  next_observations.assign(num_agents, Matrix<Scalar>::Zero(obs_dim, batch_size));
  rewards = Vector<Scalar>::Zero(batch_size);
  terminals = Vector<Scalar>::Zero(batch_size);
  bootstrap_discounts.resize(0);
}

template <typename Scalar>
TdUpdater<Scalar>::TdUpdater(const UpdateOptions& options, ThreadPool* pool) : options_(options), pool_(pool) {
  if (options_.matmul_precision == MatmulPrecision::kBf16) {
    if (!std::is_same_v<Scalar, float>) {
      spdlog::critical("TdUpdater: matmul_precision BF16 needs float networks");
      std::abort();
    }
    if (const std::string reason = Bf16MatmulUnsupportedReason(); !reason.empty()) {
      spdlog::critical("TdUpdater: {}", reason);
      std::abort();
    }
  }
}

template <typename Scalar>
void TdUpdater<Scalar>::ParallelForAgents(int n, const std::function<void(int)>& fn) {
  if (pool_) {
    pool_->ParallelFor(n, fn);
  } else {
    for (int i = 0; i < n; ++i) fn(i);
  }
}

template <typename Scalar>
void TdUpdater<Scalar>::CheckShapes(UpdateRule rule, const std::vector<AgentNetworks<Scalar>>& team,
                                    const JointBatch<Scalar>& batch, std::span<const double> team_weights) const {
  const int n = static_cast<int>(team.size());
  const int b = batch.batch_size();
  if (batch.num_agents() != n || (rule == UpdateRule::kRelational && int(team_weights.size()) != n) || b < 1) {
    spdlog::critical("TdUpdater: team of {} agents, batch of {} agents x {} samples, {} team weights", n,
                     batch.num_agents(), b, team_weights.size());
    std::abort();
  }
  const auto& applied = batch.applied_action_bootstrap;
  bool applied_ok = applied.empty() || int(applied.size()) == n;
  for (const Vector<Scalar>& marks : applied) {
    applied_ok = applied_ok && (marks.size() == 0 || marks.size() == b);
  }
  if (!applied_ok) {
    spdlog::critical("TdUpdater: applied_action_bootstrap for {} agents does not fit {} agents x {} samples",
                     applied.size(), n, b);
    std::abort();
  }
}

template <typename Scalar>
void TdUpdater<Scalar>::Bootstrap(UpdateRule rule, const std::vector<AgentNetworks<Scalar>>& team,
                                  const JointBatch<Scalar>& batch, std::span<const double> team_weights,
                                  const Rng& update_rng, std::vector<AgentWorkspace>* workspaces) {
  const int n = static_cast<int>(team.size());
  workspaces->resize(n);
  // Per agent: the bootstrap value at s' (the target's max over actions with the paper's rule), and the
  // prediction's Q(s, a).
  ParallelForAgents(n, [&](int j) {
    AgentWorkspace& w = (*workspaces)[j];
    const AgentNetworks<Scalar>& agent = team[j];
    w.prediction.precision = w.target.precision = w.next_prediction.precision = options_.matmul_precision;
    w.in_loss = rule == UpdateRule::kIndependent || team_weights[j] != 0.0;
    agent.target.Coefficients(batch.next_observations[j], &w.target);
    Rng agent_rng = update_rng.Derive(j);
    ActionMaximizer<Scalar> maximizer(agent.target.basis(), options_.maximizer);
    switch (options_.target) {
      case BootstrapTarget::kMax:
      case BootstrapTarget::kTwinMin:  // each network's max; the caller takes the min of the two
        maximizer.Maximize(w.target.output(), agent_rng, &w.target_max, &w.target_argmax);
        break;
      case BootstrapTarget::kDouble: {
        // a'* by the prediction network, its value by the target network: c^target(s') . phi(a'*).
        agent.prediction.Coefficients(batch.next_observations[j], &w.next_prediction);
        maximizer.Maximize(w.next_prediction.output(), agent_rng, &w.double_max, &w.target_argmax);
        agent.target.basis().Evaluate(w.target_argmax, &w.phi_argmax);
        w.target_max = w.phi_argmax.cwiseProduct(w.target.output()).colwise().sum().transpose();
        break;
      }
      case BootstrapTarget::kTopFractionMean:
        maximizer.TopMean(w.target.output(), options_.TopCount(), agent_rng, &w.target_max, &w.target_argmax);
        break;
    }
    w.applied_fraction = 0;
    if (j < int(batch.applied_action_bootstrap.size()) && batch.applied_action_bootstrap[j].size() > 0) {
      // The applied action's value c^target(s') . phi(0) in the samples that mark it.
      const Vector<Scalar>& applied = batch.applied_action_bootstrap[j];
      agent.target.basis().Evaluate(Matrix<Scalar>::Zero(agent.target.basis().action_dim(), 1), &w.phi_zero);
      const Vector<Scalar> at_zero = (w.phi_zero.transpose() * w.target.output()).transpose();  // (B)
      int marked = 0;
      for (int b = 0; b < int(applied.size()); ++b) {
        if (applied[b] == Scalar(0)) continue;
        w.target_max[b] = at_zero[b];
        ++marked;
      }
      w.applied_fraction = double(marked) / double(applied.size());
    }
    agent.prediction.Values(batch.observations[j], batch.actions[j], &w.prediction, &w.phi, &w.q);
  });
}

template <typename Scalar>
UpdateDiagnostics TdUpdater<Scalar>::LossAndGradients(UpdateRule rule, const std::vector<AgentNetworks<Scalar>>& team,
                                                      const JointBatch<Scalar>& batch,
                                                      std::span<const double> team_weights,
                                                      std::vector<AgentWorkspace>* workspaces) {
  std::vector<AgentWorkspace>& agents = *workspaces;
  const int n = static_cast<int>(team.size());
  const int b = batch.batch_size();
  // TD errors and dLoss/dQ_j (cheap, serial, in a fixed order).
  UpdateDiagnostics diag;
  diag.agent_mean_q.resize(n);
  diag.agent_mean_target_max.resize(n);
  diag.agent_applied_fraction.resize(n);
  diag.agent_greedy_square.resize(n);
  diag.agent_greedy_saturation.resize(n);
  diag.agent_gradient_norm.resize(n);
  const Vector<Scalar> not_terminal = Vector<Scalar>::Ones(b) - batch.terminals;  // (B)
  const Vector<Scalar> discount = batch.bootstrap_discounts.size() == b
                                      ? Vector<Scalar>(batch.bootstrap_discounts.cwiseProduct(not_terminal))
                                      : Vector<Scalar>(Scalar(options_.gamma) * not_terminal);  // (B)
  const Scalar clip = Scalar(options_.reward_clip);
  const Vector<Scalar> rewards =
      Scalar(options_.reward_scale) *
      (clip > 0 ? Vector<Scalar>(batch.rewards.array().max(-clip).min(clip).matrix()) : batch.rewards);  // (B)
  Vector<Scalar> d_loss;  // (B) dLoss/d(y - Q)
  double q_sum = 0.0;
  for (int j = 0; j < n; ++j) {
    diag.agent_mean_q[j] = double(agents[j].q.mean());
    diag.agent_mean_target_max[j] = double(agents[j].target_max.mean());
    diag.agent_applied_fraction[j] = agents[j].applied_fraction;
    const Matrix<Scalar>& greedy = agents[j].target_argmax;
    diag.agent_greedy_square[j] = double(greedy.squaredNorm()) / double(greedy.size());
    diag.agent_greedy_saturation[j] =
        double((greedy.array().abs() >= Scalar(kSaturatedAction)).count()) / double(greedy.size());
    q_sum += diag.agent_mean_q[j];
  }
  diag.mean_q = q_sum / n;
  if (rule == UpdateRule::kRelational) {
    Vector<Scalar> bootstrap = Vector<Scalar>::Zero(b);
    Vector<Scalar> q_team = Vector<Scalar>::Zero(b);
    for (int j = 0; j < n; ++j) {
      const Scalar c = Scalar(team_weights[j]);
      bootstrap += c * agents[j].target_max;
      q_team += c * agents[j].q;
    }
    const Vector<Scalar> td = rewards + discount.cwiseProduct(bootstrap) - q_team;  // y - Q_team
    diag.loss = TdLossAndGradient(options_.loss, td, &d_loss);
    diag.mean_abs_td = double(td.cwiseAbs().mean());
    // dQ_team/dQ_j = c_j, and y is a constant (no gradient through the target).
    for (int j = 0; j < n; ++j) agents[j].d_q = -Scalar(team_weights[j]) * d_loss;
    double weight_sum = 0.0;
    for (int j = 0; j < n; ++j) weight_sum += team_weights[j];
    if (options_.share_loss_weight > 0 && weight_sum > 0) {
      // Each agent in the loss fits Q_j to an even share of the team's return: r / C + discount V_j(s'_j).
      const Scalar lambda = Scalar(options_.share_loss_weight);
      const Vector<Scalar> share_rewards = rewards / Scalar(weight_sum);  // (B)
      double share_loss = 0.0;
      for (int j = 0; j < n; ++j) {
        if (!agents[j].in_loss) continue;
        const Vector<Scalar> td = share_rewards + discount.cwiseProduct(agents[j].target_max) - agents[j].q;
        share_loss += double(lambda) * TdLossAndGradient(options_.loss, td, &d_loss);
        agents[j].d_q -= lambda * d_loss;
      }
      diag.share_loss = share_loss;
      diag.loss += share_loss;
    }
  } else {
    double loss = 0.0, abs_td = 0.0;
    for (int j = 0; j < n; ++j) {
      const Vector<Scalar> td = rewards + discount.cwiseProduct(agents[j].target_max) - agents[j].q;
      loss += TdLossAndGradient(options_.loss, td, &d_loss);
      abs_td += double(td.cwiseAbs().mean());
      agents[j].d_q = -d_loss;
    }
    diag.loss = loss;
    diag.mean_abs_td = abs_td / n;
  }

  // Per agent: backpropagate dLoss/dQ_j = phi(a_j) . dLoss/dc_j into the prediction network.
  ParallelForAgents(n, [&](int j) {
    AgentWorkspace& w = agents[j];
    const Mlp<Scalar>& network = team[j].prediction.network();
    if (!w.in_loss) {
      w.gradient = Vector<Scalar>::Zero(network.num_parameters());
      return;
    }
    w.d_coefficients = w.phi.array().rowwise() * w.d_q.transpose().array();
    network.Backward(batch.observations[j], w.d_coefficients, &w.prediction, &w.gradient);
  });
  double total2 = 0.0;
  for (int j = 0; j < n; ++j) {
    const double norm2 = double(agents[j].gradient.squaredNorm());
    diag.agent_gradient_norm[j] = std::sqrt(norm2);
    total2 += norm2;
  }
  diag.gradient_norm = std::sqrt(total2);
  if (options_.max_gradient_norm > 0 && diag.gradient_norm > options_.max_gradient_norm) {
    const Scalar scale = Scalar(options_.max_gradient_norm / diag.gradient_norm);
    for (int j = 0; j < n; ++j) agents[j].gradient *= scale;
    diag.gradient_clipped = true;
  }
  return diag;
}

template <typename Scalar>
UpdateDiagnostics TdUpdater<Scalar>::ComputeLossAndGradients(UpdateRule rule,
                                                             const std::vector<AgentNetworks<Scalar>>& team,
                                                             const JointBatch<Scalar>& batch,
                                                             std::span<const double> team_weights, Rng& rng) {
  CheckShapes(rule, team, batch, team_weights);
  if (options_.target == BootstrapTarget::kTwinMin) {
    spdlog::critical("TdUpdater: the twin-min target needs the twin networks (ComputeTwinLossAndGradients)");
    std::abort();
  }
  const Rng update_rng(rng.Next());  // one draw per update; agent streams derive from it
  Bootstrap(rule, team, batch, team_weights, update_rng, &agents_);
  return LossAndGradients(rule, team, batch, team_weights, &agents_);
}

template <typename Scalar>
UpdateDiagnostics TdUpdater<Scalar>::ComputeTwinLossAndGradients(UpdateRule rule,
                                                                 const std::vector<AgentNetworks<Scalar>>& team,
                                                                 const std::vector<AgentNetworks<Scalar>>& twin,
                                                                 const JointBatch<Scalar>& batch,
                                                                 std::span<const double> team_weights, Rng& rng) {
  CheckShapes(rule, team, batch, team_weights);
  CheckShapes(rule, twin, batch, team_weights);
  if (options_.target != BootstrapTarget::kTwinMin) {
    spdlog::critical("TdUpdater: twin networks given to the {} target", BootstrapTargetName(options_.target));
    std::abort();
  }
  const Rng update_rng(rng.Next());
  // The same candidate actions for both networks (the same agent streams), then the element-wise min of the
  // two bootstrap values: both networks are trained towards the one target y.
  Bootstrap(rule, team, batch, team_weights, update_rng, &agents_);
  Bootstrap(rule, twin, batch, team_weights, update_rng, &twin_agents_);
  for (size_t j = 0; j < agents_.size(); ++j) {
    agents_[j].target_max = agents_[j].target_max.cwiseMin(twin_agents_[j].target_max);
    twin_agents_[j].target_max = agents_[j].target_max;
  }
  UpdateDiagnostics diag = LossAndGradients(rule, team, batch, team_weights, &agents_);
  const UpdateDiagnostics twin_diag = LossAndGradients(rule, twin, batch, team_weights, &twin_agents_);
  diag.twin_loss = twin_diag.loss;
  diag.gradient_clipped = diag.gradient_clipped || twin_diag.gradient_clipped;
  return diag;
}

template <typename Scalar>
void TdUpdater<Scalar>::Step(std::vector<AgentNetworks<Scalar>>& team, const std::vector<AgentWorkspace>& workspaces) {
  const Scalar tau = Scalar(options_.tau);
  ParallelForAgents(static_cast<int>(team.size()), [&](int j) {
    AgentNetworks<Scalar>& agent = team[j];
    auto& prediction = agent.prediction.network().parameters();
    if (workspaces[j].in_loss) agent.optimizer.Step(workspaces[j].gradient, &prediction);
    auto& target = agent.target.network().parameters();
    target = tau * prediction + (Scalar(1) - tau) * target;
  });
}

template <typename Scalar>
UpdateDiagnostics TdUpdater<Scalar>::Update(UpdateRule rule, std::vector<AgentNetworks<Scalar>>& team,
                                            std::vector<AgentNetworks<Scalar>>* twin, const JointBatch<Scalar>& batch,
                                            std::span<const double> team_weights, Rng& rng) {
  if (twin) {
    UpdateDiagnostics diag = ComputeTwinLossAndGradients(rule, team, *twin, batch, team_weights, rng);
    Step(team, agents_);
    Step(*twin, twin_agents_);
    return diag;
  }
  UpdateDiagnostics diag = ComputeLossAndGradients(rule, team, batch, team_weights, rng);
  Step(team, agents_);
  return diag;
}

std::vector<double> ScaledTeamWeights(std::span<const double> graph_weights, double mean) {
  std::vector<double> weights(graph_weights.begin(), graph_weights.end());
  if (!(mean > 0)) return weights;
  double sum = 0;
  for (double c : weights) sum += c;
  if (sum > 0) {
    for (double& c : weights) c *= mean * double(weights.size()) / sum;
  }
  return weights;
}

template <typename Scalar>
UpdateDiagnostics TdUpdater<Scalar>::RelationalUpdate(std::vector<AgentNetworks<Scalar>>& team,
                                                      const JointBatch<Scalar>& batch, const RelationalGraph& graph,
                                                      Rng& rng, std::vector<AgentNetworks<Scalar>>* twin) {
  if (!(options_.team_weight_mean > 0)) {
    return Update(UpdateRule::kRelational, team, twin, batch, graph.team_weights(), rng);
  }
  return Update(UpdateRule::kRelational, team, twin, batch,
                ScaledTeamWeights(graph.team_weights(), options_.team_weight_mean), rng);
}

template <typename Scalar>
UpdateDiagnostics TdUpdater<Scalar>::IndependentUpdate(std::vector<AgentNetworks<Scalar>>& team,
                                                       const JointBatch<Scalar>& batch, Rng& rng,
                                                       std::vector<AgentNetworks<Scalar>>* twin) {
  return Update(UpdateRule::kIndependent, team, twin, batch, {}, rng);
}

template struct AgentNetworks<float>;
template struct AgentNetworks<double>;
template struct JointBatch<float>;
template struct JointBatch<double>;
template std::vector<AgentNetworks<float>> MakeTeam(int, const QFunctionalSpec&, const AdamOptions&, const Rng&);
template std::vector<AgentNetworks<double>> MakeTeam(int, const QFunctionalSpec&, const AdamOptions&, const Rng&);
template class TdUpdater<float>;
template class TdUpdater<double>;

}  // namespace rqf
