// The learner's update step: RQF's relational team TD update and IQF's independent one.
//
// An update is a function of (networks, optimiser state, batch, graph): it reads a JointBatch, changes
// the prediction networks (one Adam step), the target networks (one soft update) and the optimiser
// state of every agent, and returns diagnostics. Nothing else is touched, so it is testable without
// DDS, and deterministic for a given Rng state whatever the number of threads: the agents run in
// parallel, each with its own workspace and its own RNG stream derived from one draw of `rng`.
//
// RQF (relational, team weights c_j = sum_i w_ij of the RelationalGraph):
//   y      = r + gamma (1 - terminal) sum_j c_j max_a' Q_j^target(s'_j, a')
//   Q_team = sum_j c_j Q_j(s_j, a_j)
//   loss   = mean_batch (y - Q_team)^2, gradients to every agent's prediction network.
// IQF (independent, each agent alone on the team reward):
//   y_j    = r + gamma (1 - terminal) max_a' Q_j^target(s'_j, a')
//   loss_j = mean_batch (y_j - Q_j(s_j, a_j))^2.
// "sum" (VDN / Mixed Q-Functionals) is RQF with RelationalGraph::Identity.
// A time-limit end is NOT terminal: the target still bootstraps; only a flip sets terminal = 1.
//
// Stabilisers (UpdateOptions; none is in the paper, every default is the paper's rule), for every rule alike:
//   loss       (y - Q)^2 or Huber (common/learning/td_loss.h) on the team's TD error (RQF, sum) or each agent's (IQF);
//   applied action  where a batch marks a sample of agent j as one whose action no longer reaches the ant
//              (JointBatch::applied_action_bootstrap), V_j(s'_j) = Q_j^target(s'_j, 0) in that sample,
//              whatever the target below: the motors of a zeroed or locked leg receive 0, and a max over
//              actions that change nothing is a max over extrapolation;
//   target     the bootstrap value V_j(s'_j) that replaces max_a' Q_j^target(s'_j, a') above:
//              kMax, kDouble (a'* = argmax of the prediction network at s'_j, valued by the target network),
//              kTopFractionMean (the mean of the best top_fraction of the random search's sampled values),
//              kTwinMin (two networks per agent, both trained towards one y whose bootstrap value is the
//              element-wise min of the two target networks' maxima: the Q-functionals code's `minq`; the
//              twin updates need the second team, and the first team is the one that acts);
//   reward_clip  r clipped to [-reward_clip, reward_clip] in y;
//   reward_scale r (after the clip) multiplied by reward_scale in y, so that y, Q and the loss are in scaled
//              units (a flip's -100 with 0.01 is a TD error of ~1, inside a Huber delta of 1);
//   team_weight_mean  > 0: RQF's c_j scaled so that their mean is this (the graph's relative weights kept, its
//              scale chosen: with 1, PAPER_BEFORE's c_j = 4 become 1 and RQF before a malfunction is exactly the
//              sum; with 1/n, Q_team is the agents' weighted mean and each Q_j is on the team value's scale, as
//              IQF's are); 0: the graph's c_j as they are;
//   n-step returns  a batch may carry each sample's bootstrap discount (learner/replay_buffer.h composes
//              r_t + gamma r_{t+1} + ... + gamma^{m-1} r_{t+m-1} with discount gamma^m and s' = s_{t+m});
//              without it every sample's discount is gamma.
//   max_gradient_norm  all trained agents' gradients scaled together so that their global L2 norm is at most it.
//   share_loss_weight  kRelational, > 0: + share_loss_weight * sum_j L(r / C + discount V_j(s'_j) - Q_j(s_j, a_j)),
//              C = sum_k c_k, beside the team loss: every agent's own TD loss on an even share of the team
//              return (a Q_j that fits it is 1/C of it, so sum_j c_j Q_j = Q_team: the two terms agree).
// An agent whose team weight is 0 is outside the loss: like a PyTorch parameter without a gradient,
// its optimiser does not step and its prediction weights stay unchanged (its target still soft-updates).
#pragma once

#include <span>
#include <vector>

#include "common/learning/action_maximizer.h"
#include "common/learning/adam.h"
#include "common/eigen_types.h"
#include "common/learning/q_functional.h"
#include "common/learning/relational_graph.h"
#include "common/rng.h"
#include "common/learning/td_loss.h"
#include "common/thread_pool.h"

namespace rqf {

// One agent's learner state: prediction and target networks and the prediction's optimiser.
template <typename Scalar>
struct AgentNetworks {
  // The prediction network is initialised from `rng`; the target starts as its copy.
  AgentNetworks(const QFunctionalSpec& spec, const AdamOptions& adam, Rng& rng);

  QFunctional<Scalar> prediction;
  QFunctional<Scalar> target;
  Adam<Scalar> optimizer;
};

// num_agents agents with the same spec; agent j's network is initialised from rng.Derive(j).
template <typename Scalar>
std::vector<AgentNetworks<Scalar>> MakeTeam(int num_agents, const QFunctionalSpec& spec, const AdamOptions& adam,
                                            const Rng& rng);

// B joint transitions: all agents' data of one time step share a column index.
template <typename Scalar>
struct JointBatch {
  std::vector<Matrix<Scalar>> observations;       // per agent: (obs_dim x B)
  std::vector<Matrix<Scalar>> actions;            // per agent: (action_dim x B), in [-1, 1]
  std::vector<Matrix<Scalar>> next_observations;  // per agent: (obs_dim x B)
  Vector<Scalar> rewards;                         // (B) team reward
  Vector<Scalar> terminals;                       // (B) 1 if s' is terminal (a flip), else 0
  // (B) the discount of each sample's bootstrap value: gamma^m for an m-step return. Empty: gamma for
  // every sample (one-step transitions).
  Vector<Scalar> bootstrap_discounts;
  // Per agent, empty or (B): 1 where the agent's action no longer reaches the ant at s' (a malfunction that
  // zeroes or locks it, learner.malfunctioned_agent_target APPLIED), so that its bootstrap value is
  // Q_j^target(s'_j, 0), the value of the action the ant applies, instead of the target's max; else 0.
  // Empty (or an empty vector for an agent): every sample takes the target's max.
  std::vector<Vector<Scalar>> applied_action_bootstrap;

  int num_agents() const { return static_cast<int>(observations.size()); }
  int batch_size() const { return static_cast<int>(rewards.size()); }
  // Allocates zeroed storage of the given shape.
  void Resize(int num_agents, int obs_dim, int action_dim, int batch_size);
};

// The bootstrap value of an agent at s'.
enum class BootstrapTarget { kMax, kDouble, kTopFractionMean, kTwinMin };

const char* BootstrapTargetName(BootstrapTarget target);

struct UpdateOptions {
  double gamma = 0.99;  // discount
  double tau = 0.01;    // soft target update factor
  MaximizerSpec maximizer;  // how max_a' Q^target is found (1000 random actions by default)
  TdLossSpec loss;          // squared (paper) or Huber
  BootstrapTarget target = BootstrapTarget::kMax;
  double top_fraction = 0.01;    // kTopFractionMean: the mean of max(1, round(top_fraction * M)) samples
  double max_gradient_norm = 0;  // 0: no clip
  double reward_clip = 0;        // 0: no clip
  double reward_scale = 1;       // r multiplied by it in y (after the clip); 1: the paper's rewards
  double team_weight_mean = 0;   // kRelational: > 0 scales c_j to this mean; 0: the graph's c_j
  double share_loss_weight = 0;  // kRelational: > 0 adds the agents' share losses; 0: the team loss alone
  // kBf16 (TdUpdater<float> only, a CPU with AVX512_BF16): the hidden-to-hidden layers' products of the
  // prediction and target passes take bf16 operands (common/learning/mlp_bf16.h). The parameters, Adam's
  // state, the soft target update, the K-coefficient products with phi and their max, y and the loss stay fp32.
  MatmulPrecision matmul_precision = MatmulPrecision::kFp32;

  // Empty if the options can be used with `basis` (and kBf16 on this CPU), else a message naming the field.
  std::string Validate(const BasisSpec& basis) const;
  // Samples averaged by kTopFractionMean.
  int TopCount() const;
};

struct UpdateDiagnostics {
  double loss = 0;           // RQF: mean (y - Q_team)^2 (+ share_loss); IQF: sum over agents of loss_j (each
                             // agent descends its own term): what the update descends
  double share_loss = 0;     // kRelational with share_loss_weight > 0: the weighted share term inside `loss`
  double mean_q = 0;         // mean over agents and batch of Q_j(s_j, a_j)
  double mean_abs_td = 0;    // RQF: mean |y - Q_team|; IQF: mean over agents and batch of |y_j - Q_j|
  double gradient_norm = 0;  // L2 norm of all agents' gradients together, before any clip
  bool gradient_clipped = false;  // the gradients were scaled down to options.max_gradient_norm
  double twin_loss = 0;           // kTwinMin: the twin networks' loss (`loss` is the first team's)
  std::vector<double> agent_mean_q;           // per agent
  std::vector<double> agent_mean_target_max;  // per agent: mean of the bootstrap value V_j(s'_j)
                                              // (max_a' Q_j^target(s'_j, a') with the paper's target; at the
                                              // applied action in the samples that mark it)
  std::vector<double> agent_applied_fraction;  // per agent: the fraction of samples bootstrapped at the
                                               // applied action (0 without applied_action_bootstrap)
  // Per agent, statistics of the maximising action a'* = argmax_a' Q_j^target(s'_j, a') (agent j's greedy
  // action by its target network at the replayed next states; by its prediction network with kDouble),
  // over batch and action dimensions (the max's argmax in every sample, also where the applied action's value
  // is used instead, so that they show where the max would go):
  // the mean of a'*^2 (1/3 for actions uniform in the box, 1 with every component at a bound) and the
  // fraction of components with |a'*| >= kSaturatedAction (0.1 for uniform actions).
  std::vector<double> agent_greedy_square;
  std::vector<double> agent_greedy_saturation;
  std::vector<double> agent_gradient_norm;    // per agent
};

// |a| at or above which an action component counts as saturated in UpdateDiagnostics.
inline constexpr double kSaturatedAction = 0.9;

enum class UpdateRule { kRelational, kIndependent };

// The team weights c_j that RQF's update uses: `graph_weights` as they are when `mean` <= 0, else scaled so that
// their mean is `mean` (UpdateOptions::team_weight_mean; all zero stays all zero).
std::vector<double> ScaledTeamWeights(std::span<const double> graph_weights, double mean);

// Holds the per-agent workspaces of the update so that steady-state updates do not allocate.
// Thread safety: one TdUpdater per learner thread.
template <typename Scalar>
class TdUpdater {
 public:
  // `pool` may be null (single-threaded); it must outlive the updater. REQUIRES: options.Validate is empty
  // for the basis; kBf16 only with Scalar = float (dies otherwise).
  TdUpdater(const UpdateOptions& options, ThreadPool* pool);

  const UpdateOptions& options() const { return options_; }

  // RQF update with the graph's team weights. REQUIRES: graph.num_agents() == team.size() == batch agents.
  // `twin`: the second networks of kTwinMin (required with it, and only with it), updated alongside.
  UpdateDiagnostics RelationalUpdate(std::vector<AgentNetworks<Scalar>>& team, const JointBatch<Scalar>& batch,
                                     const RelationalGraph& graph, Rng& rng,
                                     std::vector<AgentNetworks<Scalar>>* twin = nullptr);
  // IQF update.
  UpdateDiagnostics IndependentUpdate(std::vector<AgentNetworks<Scalar>>& team, const JointBatch<Scalar>& batch,
                                      Rng& rng, std::vector<AgentNetworks<Scalar>>* twin = nullptr);

  // The loss and dLoss/dPrediction-parameters of every agent (left in gradient(j)) without changing any
  // state: what one update would descend. team_weights is used by kRelational only.
  UpdateDiagnostics ComputeLossAndGradients(UpdateRule rule, const std::vector<AgentNetworks<Scalar>>& team,
                                            const JointBatch<Scalar>& batch, std::span<const double> team_weights,
                                            Rng& rng);
  const Vector<Scalar>& gradient(int agent) const { return agents_[agent].gradient; }
  // kTwinMin: the same for both teams; the twin's gradients are in twin_gradient(j).
  UpdateDiagnostics ComputeTwinLossAndGradients(UpdateRule rule, const std::vector<AgentNetworks<Scalar>>& team,
                                                const std::vector<AgentNetworks<Scalar>>& twin,
                                                const JointBatch<Scalar>& batch,
                                                std::span<const double> team_weights, Rng& rng);
  const Vector<Scalar>& twin_gradient(int agent) const { return twin_agents_[agent].gradient; }

 private:
  struct AgentWorkspace {
    MlpWorkspace<Scalar> prediction;
    MlpWorkspace<Scalar> target;
    Matrix<Scalar> phi;             // (K x B) phi(a_j)
    Vector<Scalar> q;               // (B) Q_j(s_j, a_j)
    Vector<Scalar> target_max;      // (B) max_a' Q_j^target(s'_j, a')
    Matrix<Scalar> target_argmax;   // (action_dim x B) the maximising a'
    MlpWorkspace<Scalar> next_prediction;  // kDouble: the prediction network at s'
    Vector<Scalar> double_max;             // kDouble: (B) the prediction's max, not used further
    Matrix<Scalar> phi_argmax;             // kDouble: (K x B) phi(a'*)
    Matrix<Scalar> phi_zero;               // (K x 1) phi(0): the value of the applied action
    double applied_fraction = 0;           // the fraction of samples bootstrapped at the applied action
    Vector<Scalar> d_q;             // (B) dLoss/dQ_j
    Matrix<Scalar> d_coefficients;  // (K x B)
    Vector<Scalar> gradient;        // (num_parameters)
    bool in_loss = true;            // false when the agent's team weight is 0
  };

  void CheckShapes(UpdateRule rule, const std::vector<AgentNetworks<Scalar>>& team, const JointBatch<Scalar>& batch,
                   std::span<const double> team_weights) const;
  // Per agent: the bootstrap value V_j(s'_j) (target_max) and Q_j(s_j, a_j) of `team` into `workspaces`.
  void Bootstrap(UpdateRule rule, const std::vector<AgentNetworks<Scalar>>& team, const JointBatch<Scalar>& batch,
                 std::span<const double> team_weights, const Rng& update_rng, std::vector<AgentWorkspace>* workspaces);
  // The TD errors from the workspaces' bootstrap values and Q, the loss, and each agent's gradient (clipped).
  UpdateDiagnostics LossAndGradients(UpdateRule rule, const std::vector<AgentNetworks<Scalar>>& team,
                                     const JointBatch<Scalar>& batch, std::span<const double> team_weights,
                                     std::vector<AgentWorkspace>* workspaces);
  // One Adam step of the agents in the loss, and every target's soft update.
  void Step(std::vector<AgentNetworks<Scalar>>& team, const std::vector<AgentWorkspace>& workspaces);
  UpdateDiagnostics Update(UpdateRule rule, std::vector<AgentNetworks<Scalar>>& team,
                           std::vector<AgentNetworks<Scalar>>* twin, const JointBatch<Scalar>& batch,
                           std::span<const double> team_weights, Rng& rng);
  void ParallelForAgents(int n, const std::function<void(int)>& fn);

  UpdateOptions options_;
  ThreadPool* pool_;
  std::vector<AgentWorkspace> agents_;
  std::vector<AgentWorkspace> twin_agents_;  // kTwinMin: the second networks
};

extern template struct AgentNetworks<float>;
extern template struct AgentNetworks<double>;
extern template class TdUpdater<float>;
extern template class TdUpdater<double>;

}  // namespace rqf
