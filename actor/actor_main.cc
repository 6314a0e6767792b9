// rqf-actor: one actor process of a run (role train or eval, K environments). Joins the run's DDS domain,
// waits for the learner's control state and weights, plays Ant episodes with them and streams transitions
// and episode reports to the learner until the learner says stop or the process is stopped (SIGINT /
// SIGTERM); see actor/actor_process.h.
//
// Exit codes: 0 the run ended or the actor was stopped; 2 a usage or config error (the message names the
// file, line and field), or a learner whose config differs from this actor's; 1 a runtime failure.
//
// Standard output carries two machine-readable JSON lines for launchers and tests:
//   {"event":"joined",...}  once the learner is found (run id, actor id, role)
//   {"event":"final",...}   at exit (env steps, batches and episodes sent, weights applied, learners seen)
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "actor/actor_process.h"
#include "common/config/config_flags.h"
#include "common/config/config_loader.h"
#include "common/process/command_line.h"
#include "common/process/json_line.h"
#include "common/process/log_level_flag.h"
#include "common/process/logging.h"
#include "common/process/stop_signal.h"
#include "common/status.h"
#include "common/transport/participant.h"
#include "common/transport/participant_config.h"
#include "common/transport/participant_flags.h"
#include "common/transport/process_exit.h"

namespace {

struct Flags {
  rqf::ConfigFlags config;
  rqf::transport::ParticipantOptions dds;
  std::string run_dir;
  std::string role = "train";
  int index = 0;
  std::string run_id;
  std::string log_level = "info";
  std::string log_file;
  double wait_for_learner_s = 0;
  double rejoin_after_s = 30;
  int heartbeat_ms = 500;
  int log_period_ms = 5000;
};

void PrintFinalLine(const rqf::ActorProcessSummary& s, const std::string& role, int participants) {
  rqf::JsonLine line;
  line.Add("event", "final")
      .Add("role", role)
      .Add("participants_created", participants)
      .Add("actor_id", s.actor_id)
      .Add("run_id", s.run_id)
      .Add("stopped_by_request", s.stopped_by_request)
      .Add("env_steps", s.worker.env_steps)
      .Add("steps_sent", s.worker.steps_sent)
      .Add("batches_sent", s.worker.batches_sent)
      .Add("episodes_finished", s.worker.episodes_finished)
      .Add("episodes_reported", s.worker.episodes_reported)
      .Add("diverged_steps", s.worker.diverged_steps)
      .Add("credit_pauses", s.worker.credit_pauses)
      .Add("weights_applied", s.worker.weights_applied)
      .Add("weights_rejected", s.worker.weights_rejected)
      .Add("controls_rejected", s.worker.controls_rejected)
      .Add("eval_rounds_run", s.worker.eval_rounds_run)
      .Add("eval_rounds_waited_for_older_version", s.worker.eval_rounds_waited_for_older_version)
      .Add("pinned_versions_received_again", s.worker.pinned_versions_received_again)
      .Add("weights_version", s.worker.weights_version)
      .Add("learners_seen", s.learners_seen)
      .Add("writes_refused", s.writes_refused)
      .Add("foreign_samples", s.foreign_samples)
      .Add("weights_latency_samples", s.weights_latency_samples)
      .Add("weights_latency_ms_p50", s.weights_latency_ms_p50)
      .Add("weights_latency_ms_p99", s.weights_latency_ms_p99)
      .Add("weights_latency_ms_max", s.weights_latency_ms_max)
      .Add("weights_gap_ms_max", s.weights_gap_ms_max)
      .Print();
}

rqf::Status RunActor(const Flags& flags, const CLI::App& app) {
  rqf::ConfigFlags config_flags = flags.config;
  if (config_flags.config_path.empty()) {
    if (flags.run_dir.empty()) return rqf::InvalidArgumentError("--config or --run-dir is required");
    config_flags.config_path = (std::filesystem::path(flags.run_dir) / rqf::kResolvedConfigFileName).string();
  }
  RQF_ASSIGN_OR_RETURN(const rqf::config::RunConfig config, rqf::LoadConfigFromFlags(config_flags));
  if (!flags.log_file.empty()) RQF_RETURN_IF_ERROR(rqf::AddLogFile(flags.log_file));

  rqf::ActorProcessOptions options;
  options.role = flags.role == "train" ? rqf::ActorRole::kTrain : rqf::ActorRole::kEval;
  options.index = flags.index;
  options.run_id = flags.run_id;
  options.wait_for_learner = std::chrono::milliseconds(int64_t(flags.wait_for_learner_s * 1000));
  options.heartbeat_period = std::chrono::milliseconds(flags.heartbeat_ms);
  options.log_period = std::chrono::milliseconds(flags.log_period_ms);

  const std::string name = "rqf-actor-" + flags.role + "-" + std::to_string(flags.index);
  rqf::transport::ParticipantOptions dds = rqf::ParticipantOptionsFromConfig(config.transport(), name);
  rqf::transport::OverrideFromGivenFlags(app, flags.dds, &dds);

  // Fast DDS 2.9's TCP transport does not recover from a failed first connection (a logical-port request left
  // unanswered: "add_logical_port_response, but the transaction id wasn't registered"): an actor that hears no
  // learner within --rejoin-after-s starts over with a new participant, until --wait-for-learner-s is spent.
  using Clock = std::chrono::steady_clock;
  const auto rejoin = std::chrono::milliseconds(int64_t(flags.rejoin_after_s * 1000));
  const auto give_up_at = flags.wait_for_learner_s > 0 ? Clock::now() + options.wait_for_learner : Clock::time_point::max();
  // The process given up on lives until its successor exists, so that the successor's participant does not
  // take its participant id (and with it its locators) again.
  std::unique_ptr<rqf::ActorProcess> given_up;
  for (int participants = 1;; ++participants) {
    if (rejoin.count() > 0) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(give_up_at - Clock::now());
      options.wait_for_learner = std::max(std::chrono::milliseconds(1), std::min(rejoin, left));
    }
    RQF_ASSIGN_OR_RETURN(std::unique_ptr<rqf::ActorProcess> process,
                         rqf::ActorProcess::Create(config, dds, options));
    given_up.reset();
    rqf::Status status;
    {
      const rqf::StopSignalWatcher watcher([&](int signal) {
        spdlog::info("{}: received signal {}", name, signal);
        process->RequestStop();
      });
      status = process->Run([&](const std::string& run_id, uint32_t actor_id) {
        rqf::JsonLine()
            .Add("event", "joined")
            .Add("run_id", run_id)
            .Add("actor_id", actor_id)
            .Add("role", flags.role)
            .Add("pid", int(getpid()))
            .Add("participants_created", participants)
            .Print();
      });
    }
    const bool again = process->heard_no_learner() && rejoin.count() > 0 && Clock::now() < give_up_at &&
                       rqf::StopSignal() == 0;
    if (!again) {
      PrintFinalLine(process->Summary(), flags.role, participants);
      return status;
    }
    spdlog::warn("{}: no learner heard within {:.1f} s; recreating the DDS participant (participant {})", name,
                 flags.rejoin_after_s, participants + 1);
    given_up = std::move(process);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "rqf-actor: one actor of an rqf run (plays Ant episodes with the learner's weights and streams them "
      "to the learner over DDS)"};
  Flags flags;
  rqf::AddConfigFlags(app, &flags.config, /*config_required=*/false);
  rqf::transport::AddParticipantFlags(&app, &flags.dds);
  app.add_option("--run-dir", flags.run_dir, "Read the config from this run directory's config.textproto");
  app.add_option("--role", flags.role, "train (explores, sends transitions) or eval (greedy rounds)")
      ->check(CLI::IsMember({"train", "eval"}))
      ->capture_default_str();
  app.add_option("--index", flags.index,
                 "Train: the actor id, 0 .. actors.num_train_actors - 1. Eval: the eval actor's index, 0 .. "
                 "actors.num_eval_actors - 1")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--run-id", flags.run_id, "Join only this run (default: the first learner heard)");
  app.add_option("--wait-for-learner-s", flags.wait_for_learner_s,
                 "Give up (exit 1) if no learner is heard within this many seconds; 0 = wait forever")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--rejoin-after-s", flags.rejoin_after_s,
                 "Recreate the DDS participant (discovery from scratch) if no learner is heard within this many "
                 "seconds, and again after as many: a TCP link that failed at the start is not retried by Fast DDS "
                 "2.9; 0 = never")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  rqf::AddLogLevelFlag(app, &flags.log_level);
  app.add_option("--log-file", flags.log_file, "Also log to this file (appended)");
  app.add_option("--heartbeat-ms", flags.heartbeat_ms, "A heartbeat on rqf/status this often")
      ->check(CLI::Range(50, 60000))
      ->capture_default_str();
  app.add_option("--log-period-ms", flags.log_period_ms, "A progress log line this often")
      ->check(CLI::Range(100, 3600000))
      ->capture_default_str();
  if (const std::optional<int> exit_code = rqf::ParseCommandLine(app, argc, argv)) return *exit_code;
  rqf::SetUpProcessLogging("rqf-actor", spdlog::level::from_str(flags.log_level));
  rqf::InstallStopSignalHandlers();

  const rqf::Status status = RunActor(flags, app);
  return rqf::transport::FinishProcess("rqf-actor", status);
}
