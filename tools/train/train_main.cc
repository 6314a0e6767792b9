// rqf-train: runs a config in one process -- the learner and all its actors as threads, no DDS -- and
// leaves the run directory (config.textproto, train.csv, eval.csv, learner.csv, checkpoints/).
//
//   rqf-train --config configs/smoke.textproto [--set path.to.field=VALUE ...] [--run-dir DIR]
//             [--update-threads N] [--log-level info] [--time-limit SECONDS]
//
// Exit codes: 0 the run finished, 2 a config or command-line error, 1 a runtime failure (files, time limit,
// interrupted by a signal).
#include <atomic>
#include <csignal>
#include <cstdio>
#include <optional>
#include <string>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "common/config/config_flags.h"
#include "common/process/command_line.h"
#include "common/process/log_level_flag.h"
#include "common/thread_pool.h"
#include "common/status.h"
#include "tools/train/in_process_run.h"

namespace {

std::atomic<bool> g_interrupted{false};

void OnSignal(int) { g_interrupted.store(true); }

std::string FormatDuration(double seconds) {
  if (seconds < 0) return "?";
  const int s = int(seconds + 0.5);
  if (s < 60) return std::to_string(s) + "s";
  if (s < 3600) return std::to_string(s / 60) + "m" + std::to_string(s % 60) + "s";
  return std::to_string(s / 3600) + "h" + std::to_string((s % 3600) / 60) + "m";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rqf-train: a whole RQF run (learner and actors) in one process, without DDS"};
  app.option_defaults()->always_capture_default();  // --help shows every option's default
  rqf::ConfigFlags config_flags;
  rqf::AddConfigFlags(app, &config_flags);
  std::string run_dir;
  app.add_option("--run-dir", run_dir, "Run directory (default: run.root_dir/run.name)");
  int update_threads = rqf::DefaultUpdateThreads();
  app.add_option("--update-threads", update_threads,
                 "Threads of the learner's update (default: this machine's hardware threads)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  std::string log_level = "info";
  rqf::AddLogLevelFlag(app, &log_level);
  int time_limit = 0;
  app.add_option("--time-limit", time_limit,
                 "Fail if the run has not finished after this many seconds (0 = none)")
      ->check(CLI::NonNegativeNumber);
  bool quiet = false;
  app.add_flag("--no-progress", quiet, "No progress line");
  if (const std::optional<int> exit_code = rqf::ParseCommandLine(app, argc, argv)) return *exit_code;
  spdlog::set_level(spdlog::level::from_str(log_level));

  auto config = rqf::LoadConfigFromFlags(config_flags);
  if (!config.ok()) {
    spdlog::error("{}", config.status().ToString());
    return rqf::ExitCodeFor(config.status());
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);

  rqf::InProcessOptions options;
  options.run_dir = run_dir;
  options.update_threads = update_threads;
  options.time_limit = std::chrono::seconds(time_limit);
  const int64_t total = config.value().total_training_episodes();
  if (!quiet) {
    options.on_progress = [total](const rqf::InProcessProgress& p) {
      const std::string eval =
          p.learner.last_eval ? fmt::format("{:.1f}", p.learner.last_eval->mean_return) : std::string("-");
      spdlog::info("episodes {}/{}  env steps {} ({:.0f}/s)  updates {} ({:.1f}/s)  last eval {}  ETA {}",
                   p.learner.global_episodes, total, p.learner.env_steps, p.env_steps_per_second,
                   p.learner.updates, p.updates_per_second, eval, FormatDuration(p.eta_seconds));
    };
  }
  auto result = rqf::RunInProcess(config.value(), options, &g_interrupted);
  if (!result.ok()) {
    spdlog::error("{}", result.status().ToString());
    // A run cannot fail for its config once the config loaded, except by a value the engine refuses.
    return rqf::ExitCodeFor(result.status());
  }
  const rqf::InProcessResult& r = result.value();
  const auto& t = r.traffic;
  spdlog::info("run directory {}: {} training episodes, {} env steps, {} updates, {} eval rounds in {:.1f} s",
               r.run_dir.string(), r.learner.global_episodes, r.learner.env_steps, r.learner.updates,
               r.learner.eval_rounds_done + r.learner.final_tests_done, r.seconds);
  spdlog::info("transitions sent {} (batches {}), inserted {}, rejected {}; {} linked to their episode's previous step",
               t.steps_sent, t.batches_sent, t.steps_accepted, t.steps_rejected, r.learner.replay_linked_steps);
  if (r.learner.last_eval) {
    spdlog::info("last eval round {}: mean return {:.2f} +- {:.2f} over {} episodes",
                 r.learner.last_eval->request.round_id, r.learner.last_eval->mean_return,
                 r.learner.last_eval->ci95, r.learner.last_eval->episodes);
  }
  if (!r.learner.done) {
    spdlog::error("the run stopped before its end (interrupted); the run directory can be resumed");
    return 1;
  }
  return 0;
}
