// rqf-learner: the learner process of a run. Loads the config, joins the run's DDS domain, feeds the
// actors' transitions and episode reports to the LearnerEngine and publishes its weights and control
// state until the run is complete or it is stopped (SIGINT / SIGTERM); see learner/learner_process.h.
//
// Exit codes: 0 the run completed or was stopped cleanly (a checkpoint was written); 2 a usage or config
// error (the message names the file, line and field); 1 a runtime failure.
//
// Standard output carries two machine-readable JSON lines for launchers and tests:
//   {"event":"ready",...}  once the topics are up (run id, config hash, domain, topic prefix, run dir)
//   {"event":"final",...}  at exit (counters, rejections by reason); a learner that fails on a full disk
//                          before its run begins prints no ready line and a short final line (disk_full,
//                          error)
// Logs go to standard error and to <run dir>/learner.log.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "common/config/config_flags.h"
#include "common/process/command_line.h"
#include "common/process/log_level_flag.h"
#include "common/thread_pool.h"
#include "common/config/config_hash.h"
#include "common/config/config_loader.h"
#include "common/atomic_file.h"
#include "common/process/json_line.h"
#include "common/process/logging.h"
#include "common/process/stop_signal.h"
#include "common/status.h"
#include "common/transport/participant_flags.h"
#include "common/transport/process_exit.h"
#include "learner/another_run_check.h"
#include "learner/learner_checkpoint.h"
#include "learner/learner_engine.h"
#include "learner/learner_process.h"
#include "learner/run_identity.h"
#include "learner/weights_hash.h"
#include "common/transport/participant.h"
#include "common/transport/participant_config.h"
#include "common/transport/run_endpoint.h"

namespace {

struct Flags {
  rqf::ConfigFlags config;
  rqf::transport::ParticipantOptions dds;
  std::string run_dir;
  bool resume = false;
  std::string log_level = "info";
  int update_threads = rqf::DefaultUpdateThreads();
  int stats_every_updates = 100;
  bool snapshot_replay = false;
  int control_period_ms = 50;
  int log_period_ms = 5000;
  int lost_grace_ms = 5000;
  int wait_for_train_actors = 0;
  int another_run_check_ms = 2000;
  int64_t test_drop_every_nth_batch = 0;
};

// Whether the final line of the run is out (PrintFinalLine); a learner that fails before its run prints a
// short one.
bool final_line_printed = false;

// {"reason": count, ...}
std::string JsonCounts(const std::map<std::string, int64_t>& counts) {
  rqf::JsonLine object;
  for (const auto& [reason, count] : counts) object.Add(reason, count);
  return object.str();
}

void PrintFinalLine(const rqf::LearnerProcessSummary& s, uint64_t weights_hash) {
  final_line_printed = true;
  rqf::JsonLine line;
  line.Add("event", "final")
      .Add("done", s.stats.done)
      .Add("stopped_by_request", s.stopped_by_request)
      .Add("disk_full", s.disk_full)
      .Add("updates", s.stats.updates)
      .Add("env_steps", s.stats.env_steps)
      .Add("replay_size", s.stats.replay_size)
      .Add("global_episodes", s.stats.global_episodes)
      .Add("weights_version", s.stats.weights_version)
      .Add("weights_published", s.stats.weights_published)
      .Add("eval_rounds_done", s.stats.eval_rounds_done)
      .Add("final_tests_done", s.stats.final_tests_done)
      .Add("eval_rounds_missed", s.stats.eval_rounds_missed)
      .Add("eval_rounds_reissued", s.stats.eval_rounds_reissued)
      .Add("weights_republished", s.stats.weights_republished)
      .Add("batches_received", s.batches_received)
      .Add("episodes_received", s.episodes_received)
      .Add("episodes_rejected_total", s.episodes_rejected)
      .Add("rejected_total", s.stats.rejected_total)
      .Raw("rejected_by_reason", JsonCounts(s.stats.rejected_by_reason))
      .Raw("episodes_rejected", JsonCounts(s.stats.episodes_rejected))
      .Add("heartbeats_received", s.heartbeats_received)
      .Add("weights_ack_timeouts", s.weights_ack_timeouts)
      .Add("env_steps_lost", s.stats.env_steps_lost)
      .Add("first_batch_s", s.first_batch_s)
      .Add("streaming_s", s.streaming_s)
      .Add("weights_hash", fmt::format("{:016x}", weights_hash));
  line.Print();
}

// Everything after the command line; returns the status main turns into the exit code.
rqf::Status RunLearner(const Flags& flags, const CLI::App& app) {
  // The config: --config, or on --resume without it, the run directory's resolved config.
  rqf::ConfigFlags config_flags = flags.config;
  if (flags.resume && !flags.run_dir.empty()) RQF_RETURN_IF_ERROR(rqf::CheckHoldsARun(flags.run_dir));
  if (config_flags.config_path.empty()) {
    if (!flags.resume || flags.run_dir.empty()) {
      return rqf::InvalidArgumentError("--config is required (or --resume with --run-dir)");
    }
    config_flags.config_path = (std::filesystem::path(flags.run_dir) / rqf::kResolvedConfigFileName).string();
  }
  RQF_ASSIGN_OR_RETURN(const rqf::config::RunConfig config, rqf::LoadConfigFromFlags(config_flags));
  // A new run never goes over another (learner/run_identity.h: the same rule as rqf-launch's and rqf-train's).
  std::filesystem::path run_dir = flags.run_dir;
  if (flags.resume && run_dir.empty()) run_dir = rqf::RunDirectory(config);
  if (!flags.resume) {
    const std::filesystem::path base = rqf::RunDirectory(config);
    RQF_ASSIGN_OR_RETURN(run_dir, rqf::NewRunDirectory(base, flags.run_dir));
    if (flags.run_dir.empty() && run_dir != base) {
      spdlog::info("rqf-learner: {} holds an earlier run; this one goes to {}", base.string(), run_dir.string());
    }
  }

  if (flags.resume && rqf::RunIsComplete(run_dir)) {
    // Nothing to redo: the final checkpoint, the CSVs and the policies stay as the run left them.
    spdlog::info("rqf-learner: the run in {} is complete ({}): nothing to resume", run_dir.string(),
                 (run_dir / rqf::kRunCompleteFileName).string());
    return rqf::Status::Ok();
  }
  // The run id: new, or the resumed run's.
  std::string run_id;
  rqf::StatusOr<std::string> stored = rqf::ReadRunId(run_dir);
  if (flags.resume) {
    if (!stored.ok()) return stored.status().Annotate("--resume " + run_dir.string());
    run_id = *stored;
  } else {
    if (stored.ok()) {  // written since NewRunDirectory looked
      return rqf::InvalidArgumentError("run directory " + run_dir.string() + " already holds run '" +
                                       *stored + "': pass --resume to continue it, or another --run-dir");
    }
    if (stored.status().code() != rqf::StatusCode::kNotFound) return stored.status();
    run_id = rqf::NewRunId(config.run().name());
  }

  // The DDS options: the config's transport section, each flag given on the command line overriding it.
  rqf::transport::ParticipantOptions dds =
      rqf::ParticipantOptionsFromConfig(config.transport(), "rqf-learner");
  rqf::transport::OverrideFromGivenFlags(app, flags.dds, &dds);
  if (flags.resume) {
    // Rejoin where the run was (flags may have chosen it, not the config), unless flags say otherwise now.
    rqf::StatusOr<rqf::transport::ParticipantOptions> where = rqf::ReadRunEndpoint(run_dir);
    if (where.ok()) {
      if (app.count("--dds-domain") == 0) dds.domain_id = where->domain_id;
      if (app.count("--dds-prefix") == 0 && !where->topic_prefix.empty()) dds.topic_prefix = where->topic_prefix;
      if (app.count("--discovery-server") == 0 && !where->discovery_server.empty()) {
        dds.discovery_server = where->discovery_server;
      }
    } else if (where.status().code() != rqf::StatusCode::kNotFound) {
      return where.status();
    }
  }
  // Before anything is written: a run refused here leaves no run directory behind.
  RQF_RETURN_IF_ERROR(
      rqf::RefuseIfAnotherRunIsLive(dds, run_id, std::chrono::milliseconds(flags.another_run_check_ms)));

  std::error_code error;
  std::filesystem::create_directories(run_dir, error);
  if (error)
    return rqf::IoError("cannot create the run directory " + run_dir.string() + ": " + error.message());
  RQF_RETURN_IF_ERROR(rqf::AddLogFile(run_dir / "learner.log"));
  spdlog::info("rqf-learner: {} run '{}' in {} (config {}, hash {})", flags.resume ? "resuming" : "starting",
               run_id, run_dir.string(), config_flags.config_path,
               rqf::ConfigHashHex(rqf::ConfigHash(config)));
  if (!flags.resume) {
    RQF_RETURN_IF_ERROR(rqf::WriteResolvedConfig(config, run_dir));
    RQF_RETURN_IF_ERROR(rqf::WriteRunId(run_dir, run_id));
  }

  if (flags.resume) {
    // Before the engine opens the run's CSVs: a run with nothing to resume from is left as it was.
    const std::filesystem::path checkpoints = run_dir / "checkpoints";
    if (rqf::StatusOr<std::filesystem::path> latest = rqf::LatestCheckpoint(checkpoints); !latest.ok()) {
      return rqf::FailedPreconditionError("--resume " + run_dir.string() + ": no checkpoint in " +
                                          checkpoints.string() + " to resume from");
    }
  }
  rqf::LearnerEngineOptions engine_options;
  engine_options.run_id = run_id;
  engine_options.transport = "DDS domain " + std::to_string(dds.domain_id) + ", topic prefix '" + dds.topic_prefix + "'";
  engine_options.run_dir = run_dir;
  engine_options.update_threads = flags.update_threads;
  engine_options.stats_every_updates = flags.stats_every_updates;
  engine_options.snapshot_replay = flags.snapshot_replay;
  engine_options.lost_transitions_grace = std::chrono::milliseconds(flags.lost_grace_ms);
  engine_options.wait_for_train_actors = flags.wait_for_train_actors;
  RQF_ASSIGN_OR_RETURN(std::unique_ptr<rqf::LearnerEngine> engine,
                       rqf::LearnerEngine::Create(config, engine_options));
  if (!flags.resume) {
    // A checkpoint of the start, so that a learner killed before its first periodic one can be resumed.
    RQF_ASSIGN_OR_RETURN(const std::filesystem::path first, engine->WriteCheckpoint());
    spdlog::info("rqf-learner: checkpoint of the start {}", first.string());
  } else {
    RQF_RETURN_IF_ERROR(
        engine->RestoreLatest().Annotate("resuming from " + (run_dir / "checkpoints").string()));
    const rqf::LearnerStats stats = engine->Stats();
    spdlog::info("rqf-learner: resumed at {} updates, {} env steps, {} episodes, weights version {}",
                 stats.updates, stats.env_steps, stats.global_episodes, stats.weights_version);
  }

  rqf::LearnerProcessOptions process_options;
  process_options.control_period = std::chrono::milliseconds(flags.control_period_ms);
  process_options.log_period = std::chrono::milliseconds(flags.log_period_ms);
  process_options.test_drop_every_nth_batch = flags.test_drop_every_nth_batch;
  RQF_ASSIGN_OR_RETURN(std::unique_ptr<rqf::LearnerProcess> process,
                       rqf::LearnerProcess::Create(engine.get(), dds, process_options));
  // For rqf-ctl --run-dir: the domain and prefix may have come from flags, not from config.textproto.
  rqf::transport::ParticipantOptions endpoint = dds;
  endpoint.profile = process->participant().profile();
  RQF_RETURN_IF_ERROR(rqf::WriteRunEndpoint(run_dir, endpoint));
  rqf::JsonLine ready;
  ready.Add("event", "ready")
      .Add("run_id", run_id)
      .Add("config_hash", rqf::ConfigHashHex(engine->config_hash()))
      .Add("domain_id", dds.domain_id)
      .Add("topic_prefix", dds.topic_prefix)
      .Add("run_dir", run_dir.string())
      .Add("pid", int(getpid()));
  ready.Print();

  // The signal flag is forwarded to the process by a watcher thread (a handler may only set a flag).
  const rqf::StopSignalWatcher watcher([&](int signal) {
    spdlog::info("rqf-learner: received signal {}", signal);
    process->RequestStop();
  });
  rqf::Status status = process->Run();
  PrintFinalLine(process->Summary(), rqf::WeightsHash(engine->CurrentWeights()));
  if (status.ok() && engine->done()) {
    const rqf::LearnerStats stats = engine->Stats();
    RQF_RETURN_IF_ERROR(rqf::WriteFileAtomically(
        run_dir / rqf::kRunCompleteFileName,
        fmt::format("{{\"run_id\":\"{}\",\"global_episodes\":{},\"updates\":{},\"env_steps\":{},"
                    "\"weights_version\":{}}}\n",
                    rqf::JsonEscape(run_id), stats.global_episodes, stats.updates, stats.env_steps,
                    stats.weights_version)));
  }
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rqf-learner: the learner of an rqf run (replay, updates, weights and control over DDS)"};
  Flags flags;
  rqf::AddConfigFlags(app, &flags.config, /*config_required=*/false);
  rqf::transport::AddParticipantFlags(&app, &flags.dds);
  app.add_option("--run-dir", flags.run_dir,
                 "Run directory (default: <run.root_dir>/<run.name> of the config)");
  app.add_flag(
      "--resume", flags.resume,
      "Continue the run in the run directory from its latest checkpoint (same run id; --config may be "
      "left out, the run directory's config.textproto is used)");
  rqf::AddLogLevelFlag(app, &flags.log_level);
  app.add_option("--update-threads", flags.update_threads,
                 "Threads of the update, the agents in parallel (default: this machine's hardware threads)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--stats-every-updates", flags.stats_every_updates,
                 "A learner.csv row every this many updates")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_flag("--snapshot-replay", flags.snapshot_replay,
               "Checkpoints also hold the replay contents (exact resume; large files)");
  app.add_option("--control-period-ms", flags.control_period_ms,
                 "The control state goes out at least this often")
      ->check(CLI::Range(5, 10000))
      ->capture_default_str();
  app.add_option("--log-period-ms", flags.log_period_ms, "A progress log line this often")
      ->check(CLI::Range(100, 3600000))
      ->capture_default_str();
  app.add_option("--lost-transitions-grace-ms", flags.lost_grace_ms,
                 "Env steps an actor's heartbeat says it sent count as lost (spent insert credit) when they have "
                 "not arrived this long after")
      ->check(CLI::Range(100, 3600000))
      ->capture_default_str();
  app.add_option(
         "--wait-for-train-actors", flags.wait_for_train_actors,
         "Give no train actor insert credit until this many have joined (0 = start at once); across hosts, "
         "so that a short run is not over before a slow actor finds the learner. Met once, it stays met")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  app.add_option("--another-run-check-ms", flags.another_run_check_ms,
                 "At start, listen this long for a live learner of another run on the same DDS domain and topic "
                 "prefix, and refuse to start (exit 2) if there is one (0 = no check)")
      ->check(CLI::Range(0, 60000))
      ->capture_default_str();
  app.add_option("--test-drop-every-nth-batch", flags.test_drop_every_nth_batch,
                 "Testing: drop every n-th transition batch taken from DDS, as if lost on the wire (0 = none)")
      ->check(CLI::Range(int64_t(0), int64_t(1000000)))
      ->group("Testing");
  if (const std::optional<int> exit_code = rqf::ParseCommandLine(app, argc, argv)) return *exit_code;
  rqf::SetUpProcessLogging("rqf-learner", spdlog::level::from_str(flags.log_level));
  rqf::InstallStopSignalHandlers();

  const rqf::Status status = RunLearner(flags, app);
  if (!final_line_printed && rqf::IsDiskFull(status)) {
    // A full disk before the run began (the CSVs, the checkpoint of the start, a resume's CSVs cut back to
    // its checkpoint): rqf-launch reads disk_full here and does not restart the learner into the same error.
    rqf::JsonLine line;
    line.Add("event", "final").Add("done", false).Add("stopped_by_request", false).Add("disk_full", true);
    line.Add("error", status.ToString());
    line.Print();
  }
  return rqf::transport::FinishProcess("rqf-learner", status);
}
