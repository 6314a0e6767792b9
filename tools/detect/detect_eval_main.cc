// rqf-detect-eval: how well learner/malfunction_detector.h finds a broken leg, measured on real Ant episodes.
//
// The policy of a learner checkpoint (its config and prediction networks) acts in the run's environment as a
// train actor would (epsilon-greedy plus N(0, sigma) noise on the greedy action); its episodes' transitions and
// team returns go to a fresh detector. Per malfunction mode (zero_action, locked_joint, inverted, noisy:0.3) and
// per leg: --before healthy episodes, then the leg breaks and --after more; the detector's first detection gives
// the delay in episodes and whether it named the right leg. Then --healthy episodes with no malfunction count the
// false alarms. Prints a table and one JSON line.
//
//   rqf-detect-eval --checkpoint runs/X/checkpoints/ckpt-00010000.pb [--before 400] [--after 100]
//                   [--healthy 10000] [--epsilon 0.05] [--seed 1]
//   rqf-detect-eval --run-dir runs/X   (its newest checkpoint) [--modes noisy:0.3 ...]
//
// Exit codes: 0 measured (whatever the numbers); 2 usage or an unreadable checkpoint; 1 a runtime failure.
#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "actor/acting_policy.h"
#include "actor/actor_worker.h"
#include "actor/ant_env.h"
#include "actor/ant_model.h"
#include "actor/malfunction.h"
#include "common/config/learning_specs.h"
#include "common/status.h"
#include "idl/checkpoint.pb.h"
#include "learner/learner_checkpoint.h"
#include "learner/malfunction_detector.h"

namespace rqf {
namespace {

struct Options {
  std::string checkpoint;
  std::string run_dir;
  int64_t before = 400;
  int64_t after = 100;
  int64_t healthy = 10000;
  double epsilon = 0.05;
  uint64_t seed = 1;
  std::vector<std::string> modes = {"zero_action", "locked_joint", "inverted", "noisy:0.3"};
};

// The acting side of one evaluation: the checkpoint's policy in the run's environment.
class Episodes {
 public:
  Episodes(const checkpoint::Checkpoint& ckpt, std::shared_ptr<const AntModel> model, uint64_t seed)
      : config_(ckpt.config()),
        env_(std::move(model), AntEnvConfigFromRunConfig(config_, seed)),
        policy_(kNumAgents, QFunctionalSpecFromConfig(config_, kObsDim, kActionDim), MaximizerSpecFromConfig(config_)),
        rng_(seed) {
    for (int j = 0; j < kNumAgents; ++j) {
      const auto& p = ckpt.agents(j).prediction();
      if (!policy_.SetWeights(j, std::span<const float>(p.data(), size_t(p.size())))) {
        throw std::invalid_argument("agent " + std::to_string(j) + "'s weights do not fit the config's network");
      }
    }
    exploration_.epsilon = 0;
    exploration_.gaussian_sigma = config_.exploration().gaussian_sigma();
  }

  void set_epsilon(double epsilon) { exploration_.epsilon = epsilon; }
  void Break(int agent, const MalfunctionSpec& spec) { env_.SetMalfunction(agent, spec); }
  void Repair() { env_.ClearMalfunctions(); }

  // One episode into `detector` (every transition, then the team return).
  std::optional<Detection> Run(int64_t episode, MalfunctionDetector& detector) {
    env_.Reset();
    Matrix<float> observations(kObsDim, kNumAgents), actions;
    std::vector<JointTransition> joints(kNumAgents);
    double team_return = 0;
    while (!env_.episode_over()) {
      const JointObservation& before = env_.observations();
      for (int j = 0; j < kNumAgents; ++j) {
        for (int i = 0; i < kObsDim; ++i) observations(i, j) = before[j][i];
        joints[j].angle = {before[j][obs_index::kHipAngle], before[j][obs_index::kAnkleAngle]};
        joints[j].velocity = {before[j][obs_index::kHipVelocity], before[j][obs_index::kAnkleVelocity]};
      }
      policy_.Act(observations, exploration_, rng_, &actions);
      JointAction action{};
      for (int j = 0; j < kNumAgents; ++j) action[j] = {actions(0, j), actions(1, j)};
      const StepResult step = env_.Step(action);
      team_return += step.reward.total;
      if (step.diverged) continue;
      for (int j = 0; j < kNumAgents; ++j) {
        joints[j].next_velocity = {step.observations[j][obs_index::kHipVelocity],
                                   step.observations[j][obs_index::kAnkleVelocity]};
        joints[j].action = {step.recorded_action[j][0], step.recorded_action[j][1]};
      }
      detector.OnTransition(joints);
    }
    return detector.OnEpisode(episode, team_return);
  }

 private:
  config::RunConfig config_;
  AntEnv env_;
  ActingPolicy policy_;
  ExplorationOptions exploration_;
  Rng rng_;
};

struct Case {
  std::string mode;
  int agent = 0;
  std::optional<int64_t> delay;  // episodes from the malfunction to the detection; nullopt: none
  int named = -1;                // the agent the detection named
  bool early = false;            // a detection before the malfunction (a false alarm)
};

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

Status Main(const Options& o) {
  std::filesystem::path path = o.checkpoint;
  if (path.empty()) {
    RQF_ASSIGN_OR_RETURN(path, LatestCheckpoint(std::filesystem::path(o.run_dir) / "checkpoints"));
  }
  checkpoint::Checkpoint ckpt;
  RQF_RETURN_IF_ERROR(ReadProtoFile(path, &ckpt).Annotate("the checkpoint"));
  if (ckpt.agents_size() != kNumAgents) {
    return InvalidArgumentError(path.string() + ": " + std::to_string(ckpt.agents_size()) + " agents, expected 4");
  }
  std::shared_ptr<const AntModel> model = AntModel::Load(ckpt.config().env().asset_dir());
  fmt::print("rqf-detect-eval: policy of {} ({} updates, {}), epsilon {}, {} + {} episodes per case, {} healthy\n",
             path.string(), ckpt.counters().updates(), config::LearnerConfig::Algorithm_Name(ckpt.config().learner().algorithm()),
             o.epsilon, o.before, o.after, o.healthy);

  const std::vector<std::string> modes = o.modes;
  std::vector<Case> cases;
  uint64_t case_seed = o.seed * 1000;
  for (const std::string& mode : modes) {
    for (int agent = 0; agent < kNumAgents; ++agent) {
      Episodes episodes(ckpt, model, ++case_seed);
      episodes.set_epsilon(o.epsilon);
      MalfunctionDetector detector{MalfunctionDetectorOptions{}};
      Case c{mode, agent};
      for (int64_t e = 0; e < o.before + o.after && !c.delay && !c.early; ++e) {
        if (e == o.before) episodes.Break(agent, MalfunctionSpec::Parse(mode));
        if (auto d = episodes.Run(e, detector)) {
          if (e < o.before) {
            c.early = true;
          } else {
            c.delay = e - o.before;
          }
          c.named = d->agent;
        }
      }
      std::string evidence;
      for (double v : detector.evidence()) evidence += fmt::format("{}{:.2f}", evidence.empty() ? "" : " ", v);
      spdlog::info("{} of agent {}: {} (evidence per agent at the end: {}; return statistic {:.1f})", mode, agent,
                   c.early ? "a false alarm before it"
                           : c.delay ? fmt::format("agent {} named after {} episodes", c.named, *c.delay)
                                     : std::string("not detected"),
                   evidence, detector.statistic());
      cases.push_back(c);
    }
  }
  int64_t false_alarms = 0;
  {
    Episodes episodes(ckpt, model, o.seed * 1000 + 999);
    episodes.set_epsilon(o.epsilon);
    MalfunctionDetector detector{MalfunctionDetectorOptions{}};
    for (int64_t e = 0; e < o.healthy; ++e) false_alarms += episodes.Run(e, detector).has_value();
  }
  for (const Case& c : cases) false_alarms += c.early;
  const double healthy_episodes = double(o.healthy) + double(cases.size()) * double(o.before);

  fmt::print("\n{:<14} {:>9} {:>11} {:>13} {:>13}\n", "mode", "detected", "right leg", "median delay", "max delay");
  std::string json_modes;
  for (const std::string& mode : modes) {
    int detected = 0, right = 0;
    std::vector<double> delays;
    for (const Case& c : cases) {
      if (c.mode != mode || !c.delay) continue;
      ++detected;
      right += c.named == c.agent;
      delays.push_back(double(*c.delay));
    }
    const double max_delay = delays.empty() ? NAN : *std::max_element(delays.begin(), delays.end());
    fmt::print("{:<14} {:>6}/{} {:>8}/{} {:>13.0f} {:>13.0f}\n", mode, detected, kNumAgents, right, kNumAgents,
               Median(delays), max_delay);
    json_modes += fmt::format("{}\"{}\": {{\"detected\": {}, \"right_leg\": {}, \"cases\": {}, "
                              "\"median_delay\": {}, \"max_delay\": {}}}",
                              json_modes.empty() ? "" : ", ", mode, detected, right, kNumAgents,
                              delays.empty() ? "null" : fmt::format("{:.0f}", Median(delays)),
                              delays.empty() ? "null" : fmt::format("{:.0f}", max_delay));
  }
  const double per_10k = healthy_episodes > 0 ? 1e4 * double(false_alarms) / healthy_episodes : 0;
  fmt::print("false alarms: {} in {:.0f} healthy episodes ({:.2f} per 10,000)\n", false_alarms, healthy_episodes,
             per_10k);
  fmt::print("{{\"tool\": \"detect-eval\", \"checkpoint\": \"{}\", \"epsilon\": {}, \"before\": {}, \"after\": {}, "
             "\"modes\": {{{}}}, \"false_alarms\": {}, \"healthy_episodes\": {:.0f}, "
             "\"false_alarms_per_10000\": {:.3f}}}\n",
             path.string(), o.epsilon, o.before, o.after, json_modes, false_alarms, healthy_episodes, per_10k);
  return Status::Ok();
}

}  // namespace
}  // namespace rqf

int main(int argc, char** argv) {
  rqf::Options o;
  CLI::App app{"rqf-detect-eval: the malfunction detector on Ant episodes of a checkpoint's policy"};
  auto* checkpoint = app.add_option("--checkpoint", o.checkpoint, "A learner checkpoint (checkpoints/*.pb)");
  app.add_option("--run-dir", o.run_dir, "A run directory: its newest checkpoint")->excludes(checkpoint);
  app.add_option("--before", o.before, "Healthy episodes before each malfunction")->check(CLI::Range(1, 1000000));
  app.add_option("--after", o.after, "Episodes after it in which a detection counts")->check(CLI::Range(1, 1000000));
  app.add_option("--healthy", o.healthy, "Episodes of a healthy run, for the false alarms")
      ->check(CLI::Range(0, 10000000));
  app.add_option("--epsilon", o.epsilon, "The actors' epsilon")->check(CLI::Range(0.0, 1.0));
  app.add_option("--seed", o.seed, "Seed of the environments and the exploration");
  app.add_option("--modes", o.modes, "The malfunction modes to measure (default: all four)")
      ->check(CLI::IsMember({"zero_action", "locked_joint", "inverted", "noisy:0.3"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (o.checkpoint.empty() && o.run_dir.empty()) {
    fmt::print(stderr, "rqf-detect-eval: give --checkpoint FILE or --run-dir DIR\n");
    return 2;
  }
  try {
    const rqf::Status status = rqf::Main(o);
    if (!status.ok()) {
      spdlog::error("rqf-detect-eval: {}", status.ToString());
      return rqf::ExitCodeFor(status);
    }
  } catch (const std::exception& e) {
    spdlog::error("rqf-detect-eval: {}", e.what());
    return 1;
  }
  return 0;
}
