// rqf-launch: one run on this machine -- the learner, the config's train actors and its eval actors as
// supervised processes (see tools/launch/launcher.h), with a live progress line. Ctrl-C stops everything
// cleanly and leaves a run directory that `rqf-launch --resume --run-dir DIR` continues.
//
// Exit codes: 0 the run completed or was stopped; 2 a usage or config error (of the launcher or of a
// child); 1 a runtime failure (a process that kept dying, a binary that cannot be started).
//
// The last line on standard output is one JSON object: {"event":"final","run_id":...,"run_dir":...,
// "completed":...,"actor_restarts":...,"learner_restarts":...,"global_episodes":...,"last_eval_mean":...}.
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "common/config/config_flags.h"
#include "common/process/command_line.h"
#include "common/process/log_level_flag.h"
#include "common/thread_pool.h"
#include "common/config/config_loader.h"
#include "common/process/executable_dir.h"
#include "common/process/json_line.h"
#include "common/process/logging.h"
#include "common/process/stop_signal.h"
#include "common/status.h"
#include "common/transport/participant.h"
#include "common/transport/participant_config.h"
#include "common/transport/participant_flags.h"
#include "common/transport/process_exit.h"
#include "common/transport/run_endpoint.h"
#include "learner/run_identity.h"
#include "tools/launch/launcher.h"

#ifndef RQF_LEARNER_BINARY
#error "RQF_LEARNER_BINARY must name the rqf-learner executable"
#endif
#ifndef RQF_ACTOR_BINARY
#error "RQF_ACTOR_BINARY must name the rqf-actor executable"
#endif

namespace {

struct Flags {
  rqf::ConfigFlags config;
  rqf::transport::ParticipantOptions dds;
  std::string run_dir;
  bool resume = false;
  // An installed rqf-launch starts the rqf-learner and rqf-actor installed beside it; in the build tree, the
  // ones this build made.
  std::string learner_binary = rqf::BesideExecutableOr("rqf-learner", RQF_LEARNER_BINARY);
  std::string actor_binary = rqf::BesideExecutableOr("rqf-actor", RQF_ACTOR_BINARY);
  std::string log_level = "info";
  int max_restarts = 5;
  int max_learner_restarts = 3;
  int update_threads = rqf::DefaultUpdateThreads();
  double progress_period_s = 2;
  bool no_progress = false;
  bool snapshot_replay = false;
  double stall_warning_s = 60;
  double stall_restart_s = 300;
};

// The DDS flags given on the command line, to pass on to every child unchanged.
std::vector<std::string> GivenDdsFlags(const CLI::App& app, const rqf::transport::ParticipantOptions& dds) {
  std::vector<std::string> flags;
  auto pass = [&](const char* name, const std::string& value) {
    if (app.count(name) > 0) {
      flags.push_back(name);
      flags.push_back(value);
    }
  };
  pass("--dds-domain", std::to_string(dds.domain_id));
  pass("--dds-prefix", dds.topic_prefix);
  pass("--dds-profile", dds.profile);
  pass("--dds-profiles-dir", dds.profiles_dir);
  pass("--discovery-server", dds.discovery_server);
  return flags;
}

rqf::Status RunLaunch(const Flags& flags, const CLI::App& app, rqf::LaunchSummary* summary) {
  rqf::ConfigFlags config_flags = flags.config;
  if (flags.resume) {
    if (flags.run_dir.empty()) return rqf::InvalidArgumentError("--resume needs --run-dir");
    RQF_RETURN_IF_ERROR(rqf::CheckHoldsARun(flags.run_dir));
    if (!config_flags.config_path.empty() || !config_flags.overrides.empty()) {
      return rqf::InvalidArgumentError("--resume continues the run directory's config: leave out --config and --set");
    }
    if (rqf::RunIsComplete(flags.run_dir)) {
      // Starting actors for a run that is over would only rewrite its final checkpoint.
      spdlog::info("rqf-launch: the run in {} is complete ({}): nothing to resume", flags.run_dir,
                   (std::filesystem::path(flags.run_dir) / rqf::kRunCompleteFileName).string());
      rqf::JsonLine line;
      line.Add("event", "final")
          .Add("run_dir", flags.run_dir)
          .Add("completed", true)
          .Add("already_complete", true);
      line.Print();
      return rqf::Status::Ok();
    }
    config_flags.config_path = (std::filesystem::path(flags.run_dir) / rqf::kResolvedConfigFileName).string();
  } else if (config_flags.config_path.empty()) {
    return rqf::InvalidArgumentError("--config is required (or --resume --run-dir DIR)");
  }
  RQF_ASSIGN_OR_RETURN(const rqf::config::RunConfig config, rqf::LoadConfigFromFlags(config_flags));

  rqf::LauncherOptions options;
  options.learner_binary = flags.learner_binary;
  options.actor_binary = flags.actor_binary;
  options.config_path = config_flags.config_path;
  options.config_overrides = config_flags.overrides;
  if (flags.resume) {
    options.run_dir = flags.run_dir;
  } else {
    const std::filesystem::path base = rqf::RunDirectory(config);
    RQF_ASSIGN_OR_RETURN(options.run_dir, rqf::NewRunDirectory(base, flags.run_dir));
    if (flags.run_dir.empty() && options.run_dir != base) {
      spdlog::info("rqf-launch: {} holds an earlier run; this one goes to {}", base.string(), options.run_dir.string());
    }
  }
  options.resume = flags.resume;
  options.dds_flags = GivenDdsFlags(app, flags.dds);
  options.log_level = flags.log_level;
  options.learner_flags = {"--update-threads", std::to_string(flags.update_threads)};
  if (flags.snapshot_replay) options.learner_flags.push_back("--snapshot-replay");
  options.max_restarts = flags.max_restarts;
  options.max_learner_restarts = flags.max_learner_restarts;
  options.progress_period = std::chrono::milliseconds(int64_t(flags.progress_period_s * 1000));
  options.progress_in_place = isatty(STDERR_FILENO) != 0;
  options.show_progress = !flags.no_progress;
  options.stall_warning = std::chrono::milliseconds(int64_t(flags.stall_warning_s * 1000));
  options.stall_restart = std::chrono::milliseconds(int64_t(flags.stall_restart_s * 1000));

  rqf::transport::ParticipantOptions monitor = rqf::ParticipantOptionsFromConfig(config.transport(), "rqf-launch");
  rqf::transport::OverrideFromGivenFlags(app, flags.dds, &monitor);
  if (flags.resume) {
    // A resumed run rejoins the domain and topics it ran on (its learner wrote them to dds-endpoint.txt), which
    // flags may have chosen rather than the config: the config's could be another live run's.
    rqf::StatusOr<rqf::transport::ParticipantOptions> where = rqf::ReadRunEndpoint(flags.run_dir);
    if (where.ok()) {
      auto keep = [&](const char* name, const std::string& value) {
        if (app.count(name) > 0 || value.empty()) return false;
        options.dds_flags.push_back(name);
        options.dds_flags.push_back(value);
        return true;
      };
      if (keep("--dds-domain", std::to_string(where->domain_id))) monitor.domain_id = where->domain_id;
      if (keep("--dds-prefix", where->topic_prefix)) monitor.topic_prefix = where->topic_prefix;
      if (keep("--discovery-server", where->discovery_server)) monitor.discovery_server = where->discovery_server;
      spdlog::info("rqf-launch: resuming on DDS domain {}, topic prefix '{}' (where the run was, {})",
                   monitor.domain_id, monitor.topic_prefix, rqf::kRunEndpointFile);
    } else if (where.status().code() != rqf::StatusCode::kNotFound) {
      return where.status();
    }
  }

  rqf::Launcher launcher(config, options, monitor);
  const rqf::StopSignalWatcher watcher([&](int signal) {
    spdlog::info("rqf-launch: received signal {}; stopping the run", signal);
    launcher.RequestStop();
  });
  const rqf::Status status = launcher.Run();
  *summary = launcher.summary();
  return status;
}

void PrintFinalLine(const rqf::LaunchSummary& s, const rqf::Status& status) {
  rqf::JsonLine line;
  line.Add("event", "final")
      .Add("run_id", s.run_id)
      .Add("run_dir", s.run_dir.string())
      .Add("ok", status.ok())
      .Add("completed", s.completed)
      .Add("stopped_by_request", s.stopped_by_request)
      .Add("disk_full", s.disk_full)
      .Add("actor_restarts", s.actor_restarts)
      .Add("learner_restarts", s.learner_restarts)
      .Add("global_episodes", s.last_progress.global_episodes)
      .Add("global_env_steps", s.last_progress.global_env_steps)
      .Add("seconds", s.seconds);
  if (s.last_progress.last_eval_mean) {
    line.Add("last_eval_round", s.last_progress.last_eval_round)
        .Add("last_eval_mean", *s.last_progress.last_eval_mean)
        .Add("last_eval_ci95", s.last_progress.last_eval_ci95.value_or(0));
  }
  line.Print();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "rqf-launch: runs an rqf run on this machine -- the learner, the train actors and the eval actors of the "
      "config -- restarts crashed actors, and shows progress. Ctrl-C stops it cleanly (resumable)."};
  Flags flags;
  rqf::AddConfigFlags(app, &flags.config, /*config_required=*/false);
  rqf::transport::AddParticipantFlags(&app, &flags.dds);
  app.add_option("--run-dir", flags.run_dir,
                 "Run directory (default: <run.root_dir>/<run.name>, or the first free <...>-N if it holds a run)");
  app.add_flag("--resume", flags.resume, "Continue the run in --run-dir from its newest checkpoint");
  app.add_option("--learner-bin", flags.learner_binary, "The rqf-learner executable")->capture_default_str();
  app.add_option("--actor-bin", flags.actor_binary, "The rqf-actor executable")->capture_default_str();
  rqf::AddLogLevelFlag(app, &flags.log_level, "trace, debug, info, warn, error, critical or off (all processes)");
  app.add_option("--max-restarts", flags.max_restarts, "Restarts of one actor before the run is given up")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  app.add_option("--max-learner-restarts", flags.max_learner_restarts,
                 "Times a dead learner is resumed from its checkpoint before the run is given up")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  app.add_option("--update-threads", flags.update_threads,
                 "The learner's update threads (default: this machine's hardware threads)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--progress-period-s", flags.progress_period_s, "A progress line this often")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  app.add_flag("--no-progress", flags.no_progress, "No progress line (logs only)");
  app.add_flag("--snapshot-replay", flags.snapshot_replay,
               "The learner's checkpoints also hold the replay, so that a resumed run continues with it instead of "
               "warming up again (large files)");
  app.add_option("--stall-warning-s", flags.stall_warning_s,
                 "Warn when the run makes no progress (env steps, episodes) this long while not paused (0 = never)")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  app.add_option("--stall-restart-s", flags.stall_restart_s,
                 "Restart the learner from its newest checkpoint when the run makes no progress this long while not "
                 "paused (0 = never; counts against --max-learner-restarts)")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  if (const std::optional<int> exit_code = rqf::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (flags.stall_restart_s > 0 && flags.stall_restart_s <= flags.stall_warning_s) {
    std::fprintf(stderr, "rqf-launch: --stall-restart-s (%g) must be 0 or more than --stall-warning-s (%g)\n",
                 flags.stall_restart_s, flags.stall_warning_s);
    return 2;
  }
  rqf::SetUpProcessLogging("rqf-launch", spdlog::level::from_str(flags.log_level));
  rqf::InstallStopSignalHandlers();

  rqf::LaunchSummary summary;
  const rqf::Status status = RunLaunch(flags, app, &summary);
  if (!summary.run_dir.empty()) {
    if (summary.completed) {
      spdlog::info("rqf-launch: run '{}' complete in {:.1f} s; results in {} (train.csv, eval.csv, learner.csv)",
                   summary.run_id, summary.seconds, summary.run_dir.string());
    } else if (summary.stopped_by_request) {
      spdlog::info("rqf-launch: stopped; continue with: rqf-launch --resume --run-dir {}", summary.run_dir.string());
    }
    PrintFinalLine(summary, status);
  }
  return rqf::transport::FinishProcess("rqf-launch", status);
}
