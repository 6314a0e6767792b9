// rqf-value-probe: does a trained team value a flip? The team's own Q estimate against the realised return in
// the steps before the ant ends upside down.
//
//   rqf-value-probe --checkpoint FILE [--episodes 200] [--epsilon 0] [--seed 1] [--steps-before 10] [--csv F]
//
// Plays episodes of the checkpoint's policy in the run's own environment (phase 0: every leg healthy), greedy
// unless --epsilon > 0 (then the config's Gaussian noise as well, as a train actor acts). For every step t of an
// episode that ends in a flip at step T, with k = T - t steps to the flip (1 = the flipping step itself):
//   predicted  the team value of (s_t, a_t) in the run's TD units: RQF and SUM sum_j c_j Q_j(s_j, a_j) with the
//              update's team weights (the phase-0 graph, learner.team_weight_mean applied; SUM: c_j = 1); IQF
//              the mean over agents of Q_j(s_j, a_j), each agent's own estimate of the team's value;
//   realised   sum_{i=t}^{T} gamma^(i-t) reward_scale r_i: exact, a flip is terminal (no bootstrap).
// A learner that values the flip predicts about the realised value; one that does not predicts far more.
// Prints, per k, the mean predicted and realised values over the flips, and each agent's share of the
// predicted value at k = 1; --csv writes every (episode, k, predicted, realised, q_0..q_3) row.
//
// Exit codes: 0 done; 2 usage or a checkpoint that cannot be read; 1 anything else.
#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <span>
#include <optional>
#include <string>
#include <vector>

#include "actor/acting_policy.h"
#include "actor/actor_worker.h"
#include "actor/ant_env.h"
#include "actor/checkpoint_policy.h"
#include "actor/episode_runner.h"
#include "actor/mujoco_handlers.h"
#include "common/config/learning_specs.h"
#include "common/learning/td_update.h"
#include "common/process/command_line.h"
#include "common/process/log_level_flag.h"
#include "common/process/logging.h"
#include "learner/experiment_schedule.h"
#include "learner/learner_checkpoint.h"

namespace rqf {
namespace {

struct Flags {
  std::string checkpoint, csv;
  int episodes = 200, steps_before = 10;
  double epsilon = 0;
  uint64_t seed = 1;
};

// The team weights of the update in phase 0 (what RQF's TD target sums), or 1 each for SUM and IQF.
StatusOr<std::vector<double>> TeamWeights(const config::RunConfig& config) {
  const auto algorithm = config.learner().algorithm();
  if (algorithm != config::LearnerConfig::RQF) return std::vector<double>(kNumAgents, 1.0);
  RQF_ASSIGN_OR_RETURN(ExperimentSchedule schedule, ExperimentSchedule::Create(config, kNumAgents));
  return ScaledTeamWeights(schedule.graph().team_weights(), config.learner().team_weight_mean());
}

Status Main(const Flags& flags) {
  InstallMujocoHandlers();
  checkpoint::Checkpoint ckpt;
  if (Status s = ReadProtoFile(flags.checkpoint, &ckpt); !s.ok()) {
    return InvalidArgumentError(flags.checkpoint + ": " + s.ToString());
  }
  const config::RunConfig& config = ckpt.config();
  RQF_ASSIGN_OR_RETURN(std::unique_ptr<ActingPolicy> acting, LoadActingPolicy(ckpt));
  ActingPolicy& policy = *acting;
  RQF_ASSIGN_OR_RETURN(std::vector<double> c, TeamWeights(config));
  const bool independent = config.learner().algorithm() == config::LearnerConfig::IQF;
  const double gamma = config.learner().gamma(), scale = config.learner().reward_scale();

  std::shared_ptr<const AntModel> model;
  try {
    model = AntModel::Load(config.env().asset_dir());
  } catch (const std::exception& e) {
    return InvalidArgumentError(std::string("the Ant model: ") + e.what());
  }
  AntEnv env(model, AntEnvConfigFromRunConfig(config, flags.seed));
  EpisodeRunner runner(&env, &policy, flags.seed);
  const ExplorationOptions exploration{flags.epsilon, flags.epsilon > 0 ? config.exploration().gaussian_sigma() : 0};

  std::unique_ptr<std::ofstream> csv;
  if (!flags.csv.empty()) {
    csv = std::make_unique<std::ofstream>(flags.csv);
    if (!*csv) return IoError("cannot write " + flags.csv);
    *csv << "episode,steps_to_flip,predicted,realised,q_0,q_1,q_2,q_3\n";
  }
  const int K = flags.steps_before;
  std::vector<double> predicted_sum(K + 1, 0.0), realised_sum(K + 1, 0.0);
  std::vector<int> count(K + 1, 0);
  std::array<double, kNumAgents> share_at_flip{};
  int flips = 0;
  Matrix<float> obs(kObsDim, 1), act(kActionDim, 1);
  MlpWorkspace<float> ws;
  Matrix<float> phi;
  Vector<float> q;
  for (int e = 0; e < flags.episodes; ++e) {
    std::vector<Transition> steps;
    const EpisodeSummary summary = runner.RunEpisode(exploration, /*greedy=*/flags.epsilon == 0, &steps);
    if (!summary.flipped || steps.empty()) continue;
    ++flips;
    const int T = int(steps.size());
    double realised = 0;  // from step t to the flip, in TD units
    for (int t = T - 1; t >= std::max(0, T - K); --t) {
      realised = scale * steps[size_t(t)].reward + gamma * realised;
      std::array<double, kNumAgents> qj{};
      double predicted = 0;
      for (int j = 0; j < kNumAgents; ++j) {
        for (int d = 0; d < kObsDim; ++d) obs(d, 0) = steps[size_t(t)].observations[size_t(j)][size_t(d)];
        for (int d = 0; d < kActionDim; ++d) act(d, 0) = steps[size_t(t)].actions[size_t(j)][size_t(d)];
        policy.agent(j).Values(obs, act, &ws, &phi, &q);
        qj[size_t(j)] = double(q[0]);
        predicted += independent ? qj[size_t(j)] / kNumAgents : c[size_t(j)] * qj[size_t(j)];
      }
      const int k = T - t;
      predicted_sum[size_t(k)] += predicted;
      realised_sum[size_t(k)] += realised;
      ++count[size_t(k)];
      if (k == 1) {
        for (int j = 0; j < kNumAgents; ++j) {
          share_at_flip[size_t(j)] += (independent ? 1.0 / kNumAgents : c[size_t(j)]) * qj[size_t(j)];
        }
      }
      if (csv) {
        *csv << fmt::format("{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n", e, k, predicted, realised, qj[0],
                            qj[1], qj[2], qj[3]);
      }
    }
  }
  fmt::print("rqf-value-probe: {} ({}, gamma {}, reward_scale {}): {} of {} episodes flipped ({})\n",
             flags.checkpoint, config::LearnerConfig::Algorithm_Name(config.learner().algorithm()), gamma, scale,
             flips, flags.episodes, flags.epsilon > 0 ? fmt::format("epsilon {}", flags.epsilon) : "greedy");
  if (flips == 0) return Status::Ok();
  fmt::print("steps_to_flip  predicted  realised  (means over the flips, TD units)\n");
  for (int k = 1; k <= K; ++k) {
    if (count[size_t(k)] == 0) continue;
    fmt::print("{:13d}  {:9.3f}  {:8.3f}\n", k, predicted_sum[size_t(k)] / count[size_t(k)],
               realised_sum[size_t(k)] / count[size_t(k)]);
  }
  fmt::print("agents' shares of the predicted value at the flipping step:");
  for (int j = 0; j < kNumAgents; ++j) fmt::print(" {:.3f}", share_at_flip[size_t(j)] / flips);
  fmt::print("\n");
  return Status::Ok();
}

}  // namespace
}  // namespace rqf

int main(int argc, char** argv) {
  CLI::App app{"rqf-value-probe: the team's Q estimate against the realised return in the steps before a flip"};
  rqf::Flags flags;
  std::string log_level = "warn";
  app.add_option("--checkpoint", flags.checkpoint, "A checkpoint (checkpoints/ckpt-*.binpb)")->required();
  app.add_option("--episodes", flags.episodes, "Episodes to play")->check(CLI::Range(1, 100000))->capture_default_str();
  app.add_option("--epsilon", flags.epsilon, "Exploration: 0 greedy, else epsilon-greedy with the config's noise")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--seed", flags.seed, "Seed of the resets and the random search")->capture_default_str();
  app.add_option("--steps-before", flags.steps_before, "Steps before each flip to compare")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--csv", flags.csv, "Write every compared step as CSV");
  rqf::AddLogLevelFlag(app, &log_level);
  if (const std::optional<int> exit_code = rqf::ParseCommandLine(app, argc, argv)) return *exit_code;
  rqf::SetUpProcessLogging("rqf-value-probe", spdlog::level::from_str(log_level));
  const rqf::Status status = rqf::Main(flags);
  if (!status.ok()) {
    fmt::print(stderr, "rqf-value-probe: {}\n", status.ToString());
    return status.code() == rqf::StatusCode::kInvalidArgument ? 2 : 1;
  }
  return 0;
}
