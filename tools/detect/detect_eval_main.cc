// rqf-detect-eval: how well learner/malfunction_detector.h finds a broken leg, measured on real Ant episodes.
//
// The policy of a learner checkpoint (its config and prediction networks) acts in the run's environment as a
// train actor would (epsilon-greedy plus N(0, sigma) noise on the greedy action); its episodes' transitions and
// team returns go to a fresh detector. Per malfunction mode (zero_action, locked_joint, inverted, noisy:0.3) and
// per leg: --before healthy episodes, then the leg breaks and --after more; the detector's first detection gives
// the delay in episodes and whether it named the right leg. Then --healthy episodes with no malfunction count the
// false alarms. Prints a table and one JSON line. --transitions FILE.csv also writes every transition the
// detector was fed (every case to its end), for offline work on the detector's statistics
// (tools/detect/response_error.py).
//
//   rqf-detect-eval --checkpoint runs/X/checkpoints/ckpt-000000010000.binpb [--before 400] [--after 100]
//                   [--healthy 10000] [--epsilon 0.05] [--seed 1]
//   rqf-detect-eval --run-dir runs/X   (its newest checkpoint) [--modes noisy:0.3 ...] [--transitions FILE.csv]
//                   [--log-level warn]
//
// Exit codes: 0 measured (whatever the numbers); 2 usage or an unreadable checkpoint; 1 a runtime failure.
#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <iterator>
#include <cmath>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "actor/acting_policy.h"
#include "actor/checkpoint_policy.h"
#include "common/atomic_file.h"
#include "common/process/command_line.h"
#include "common/process/log_level_flag.h"
#include "common/process/logging.h"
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
  std::string transitions;  // CSV of every transition fed to the detectors; empty: none
};

// The transitions CSV: one row per agent and env step. Columns: case (mode/leg, or "healthy"), mode, broken
// agent (-1: none), episode, step, agent, broken (1 from the malfunction on, for the broken agent), the recorded
// actions (hip, ankle), the joints' velocities after the step (rad/s), then the agent's observation before it
// (obs_index in actor/ant_env.h: obs_0, obs_1 the joint angles, obs_2, obs_3 their velocities, ...).
class TransitionCsv {
 public:
  static StatusOr<TransitionCsv> Open(const std::filesystem::path& path) {
    RQF_ASSIGN_OR_RETURN(AtomicFileWriter writer, AtomicFileWriter::Open(path));
    std::string header = "case,mode,broken_agent,episode,step,agent,broken,action_hip,action_ankle,"
                         "next_hip_velocity,next_ankle_velocity";
    for (int i = 0; i < kObsDim; ++i) header += fmt::format(",obs_{}", i);
    RQF_RETURN_IF_ERROR(writer.Append(header + "\n"));
    return TransitionCsv(std::move(writer));
  }
  // The case the next rows belong to.
  void StartCase(std::string name, std::string mode, int broken_agent) {
    case_ = std::move(name);
    mode_ = std::move(mode);
    broken_agent_ = broken_agent;
  }
  void Row(int64_t episode, int step, int agent, bool broken, const std::array<float, 2>& action,
           const std::array<double, 2>& next_velocity, const Matrix<float>& observations) {
    auto out = std::back_inserter(buffer_);
    fmt::format_to(out, "{},{},{},{},{},{},{},{},{},{},{}", case_, mode_, broken_agent_, episode, step, agent,
                   broken ? 1 : 0, action[0], action[1], next_velocity[0], next_velocity[1]);
    for (int i = 0; i < kObsDim; ++i) fmt::format_to(out, ",{}", observations(i, agent));
    buffer_ += '\n';
  }
  // Appends the buffered rows; the first error is kept for Commit.
  void Flush() {
    if (status_.ok()) status_ = writer_.Append(buffer_);
    buffer_.clear();
  }
  Status Commit() {
    Flush();
    RQF_RETURN_IF_ERROR(status_);
    return writer_.Commit();
  }

 private:
  explicit TransitionCsv(AtomicFileWriter writer) : writer_(std::move(writer)) {}
  AtomicFileWriter writer_;
  std::string buffer_, case_, mode_;
  int broken_agent_ = -1;
  Status status_;
};

// The acting side of one evaluation: the checkpoint's policy in the run's environment.
class Episodes {
 public:
  Episodes(const checkpoint::Checkpoint& ckpt, std::shared_ptr<const AntModel> model, uint64_t seed)
      : config_(ckpt.config()),
        env_(std::move(model), AntEnvConfigFromRunConfig(config_, seed)),
        rng_(seed) {
    auto policy = LoadActingPolicy(ckpt);
    if (!policy.ok()) throw std::invalid_argument(policy.status().message());
    policy_ = std::move(policy).value();
    exploration_.epsilon = 0;
    exploration_.gaussian_sigma = config_.exploration().gaussian_sigma();
  }

  void set_epsilon(double epsilon) { exploration_.epsilon = epsilon; }
  void Break(int agent, const MalfunctionSpec& spec) { env_.SetMalfunction(agent, spec); }
  void Repair() { env_.ClearMalfunctions(); }
  // Every transition of the following episodes also goes to `csv`; `broken` is the agent broken from now on.
  void Log(TransitionCsv* csv) { csv_ = csv; }
  void set_broken(int agent) { broken_ = agent; }

  // One episode into `detector` (every transition, then the team return).
  std::optional<Detection> Run(int64_t episode, MalfunctionDetector& detector) {
    env_.Reset();
    Matrix<float> observations(kObsDim, kNumAgents), actions;
    std::vector<JointTransition> joints(kNumAgents);
    double team_return = 0;
    for (int t = 0; !env_.episode_over(); ++t) {
      const JointObservation& before = env_.observations();
      for (int j = 0; j < kNumAgents; ++j) {
        for (int i = 0; i < kObsDim; ++i) observations(i, j) = before[j][i];
        joints[j].angle = {before[j][obs_index::kHipAngle], before[j][obs_index::kAnkleAngle]};
        joints[j].velocity = {before[j][obs_index::kHipVelocity], before[j][obs_index::kAnkleVelocity]};
      }
      policy_->Act(observations, exploration_, rng_, &actions);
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
      if (csv_ != nullptr) {
        for (int j = 0; j < kNumAgents; ++j) {
          csv_->Row(episode, t, j, j == broken_, step.recorded_action[j], joints[j].next_velocity, observations);
        }
      }
    }
    if (csv_ != nullptr) csv_->Flush();
    return detector.OnEpisode(episode, team_return);
  }

 private:
  config::RunConfig config_;
  AntEnv env_;
  std::unique_ptr<ActingPolicy> policy_;
  ExplorationOptions exploration_;
  Rng rng_;
  TransitionCsv* csv_ = nullptr;
  int broken_ = -1;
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
  std::optional<TransitionCsv> csv;
  if (!o.transitions.empty()) {
    RQF_ASSIGN_OR_RETURN(csv, TransitionCsv::Open(o.transitions));
  }
  TransitionCsv* log = csv ? &*csv : nullptr;
  std::vector<Case> cases;
  uint64_t case_seed = o.seed * 1000;
  for (const std::string& mode : modes) {
    for (int agent = 0; agent < kNumAgents; ++agent) {
      Episodes episodes(ckpt, model, ++case_seed);
      episodes.set_epsilon(o.epsilon);
      if (log != nullptr) {
        log->StartCase(fmt::format("{}/{}", mode, agent), mode, agent);
        episodes.Log(log);
      }
      MalfunctionDetector detector{MalfunctionDetectorOptions{}};
      Case c;
      c.mode = mode;
      c.agent = agent;
      // A case ends at its first detection; with --transitions it runs to its end, so that every case's file
      // holds the whole --after episodes (the first detection still decides the case).
      for (int64_t e = 0; e < o.before + o.after && (log != nullptr || (!c.delay && !c.early)); ++e) {
        if (e == o.before) {
          episodes.Break(agent, MalfunctionSpec::Parse(mode));
          episodes.set_broken(agent);
        }
        if (auto d = episodes.Run(e, detector); d && !c.delay && !c.early) {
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
    if (log != nullptr) {
      log->StartCase("healthy", "none", -1);
      episodes.Log(log);
    }
    MalfunctionDetector detector{MalfunctionDetectorOptions{}};
    for (int64_t e = 0; e < o.healthy; ++e) false_alarms += episodes.Run(e, detector).has_value();
  }
  for (const Case& c : cases) false_alarms += c.early;
  const double healthy_episodes = double(o.healthy) + double(cases.size()) * double(o.before);
  if (csv) {
    RQF_RETURN_IF_ERROR(csv->Commit().Annotate("--transitions"));
    spdlog::info("wrote every transition the detectors saw to {}", o.transitions);
  }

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
  std::string log_level = "info";
  auto* checkpoint =
      app.add_option("--checkpoint", o.checkpoint, "A learner checkpoint (checkpoints/ckpt-*.binpb, phase-*.binpb)");
  app.add_option("--run-dir", o.run_dir, "A run directory: its newest checkpoint")->excludes(checkpoint);
  app.add_option("--before", o.before, "Healthy episodes before each malfunction")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--after", o.after, "Episodes after it in which a detection counts")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--healthy", o.healthy, "Episodes of a healthy run, for the false alarms")
      ->check(CLI::Range(0, 10000000))
      ->capture_default_str();
  app.add_option("--epsilon", o.epsilon, "The actors' epsilon")->check(CLI::Range(0.0, 1.0))->capture_default_str();
  app.add_option("--seed", o.seed, "Seed of the environments and the exploration")->capture_default_str();
  app.add_option("--modes", o.modes, "The malfunction modes to measure (default: all four)")
      ->check(CLI::IsMember({"zero_action", "locked_joint", "inverted", "noisy:0.3"}));
  app.add_option("--transitions", o.transitions,
                 "Also write every transition fed to the detectors to this CSV (one row per agent and step; "
                 "each case then runs all its --after episodes)");
  rqf::AddLogLevelFlag(app, &log_level);
  if (const std::optional<int> exit_code = rqf::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (o.checkpoint.empty() && o.run_dir.empty()) {
    fmt::print(stderr, "rqf-detect-eval: give --checkpoint FILE or --run-dir DIR\n");
    return 2;
  }
  rqf::SetUpProcessLogging("rqf-detect-eval", spdlog::level::from_str(log_level));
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
