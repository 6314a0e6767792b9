// rqf-ctl: live control of a running learner over DDS. It sends one OperatorCommand on rqf/command
// (idl/command.idl), repeats it under the same command id until the learner replies on rqf/command_reply (the
// learner applies each id once), and prints the reply as one JSON line on standard output:
//   {"event":"reply","command_id":...,"run_id":...,"result":"applied","message":...,"status":{...learner state...}}
//
//   rqf-ctl --run-dir runs/smoke status
//   rqf-ctl --run-dir runs/smoke malfunction --agent 1 --mode zero_action
//   rqf-ctl --run-dir runs/smoke graph --preset paper_after --agent 1
//   rqf-ctl --dds-domain 60 --dds-prefix rqfexp0/ pause
//
// The run: --run-dir DIR gives its run id (DIR/run_id) and where its learner is (DIR/dds-endpoint.txt, written by
// rqf-learner; the --dds-* flags override it). Without --run-dir, the --dds-* flags give the domain and the run id
// is --run-id or that of the learner's control state (rqf/control keeps its last sample for late joiners).
// Under DDS-Security pass the operator's profile (deploy/security/make-pki.sh writes operator.xml): the learner's
// permissions admit commands from that identity alone.
//
// Exit codes: 0 applied (or applied before: a repeat); 2 usage error or the learner rejected the command (an
// unknown agent, a bad weight, another run's id: nothing changed); 1 no learner replied within --timeout-s, the
// command failed in the learner (a checkpoint it could not write), or DDS failed.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include "common/config/config_flags.h"
#include "common/config/config_loader.h"
#include "common/process/command_line.h"
#include "common/process/json_line.h"
#include "common/process/log_level_flag.h"
#include "common/process/logging.h"
#include "common/transport/heartbeat.h"
#include "common/transport/participant_config.h"
#include "common/transport/participant_flags.h"
#include "common/transport/process_exit.h"
#include "common/transport/reader.h"
#include "common/transport/run_endpoint.h"
#include "common/transport/status_conversion.h"
#include "common/transport/writer.h"
#include "idl/command.h"
#include "idl/control.h"
#include "learner/operator_command.h"
#include "learner/run_identity.h"
#include "tools/ctl/command_builder.h"

namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

struct Flags {
  std::string run_dir;
  std::string run_id;
  rqf::transport::ParticipantOptions dds;
  double timeout_s = 10;
  int retry_ms = 1000;
  double rejoin_after_s = 5;
  std::string operator_name;
  std::string command_id;
  std::string log_level = "warn";
  rqf::ctl::CommandArgs command;
};

std::string DefaultOperator() {
  const char* user = std::getenv("USER");
  return std::string(user != nullptr && *user != '\0' ? user : "operator") + "@" + rqf::HostName();
}

// Unique enough across operators and hosts: host, pid, the wall clock and 32 random bits.
std::string NewCommandId() {
  std::random_device random;
  return fmt::format("{}-{}-{:x}-{:08x}", rqf::HostName(), getpid(), rqf::RealtimeNowNs(), random());
}

bool IsProfileFile(const std::string& profile) {
  return profile.size() > 4 && profile.compare(profile.size() - 4, 4, ".xml") == 0;
}

// The DDS options and the run id, from --run-dir and the flags.
rqf::Status ResolveRun(const Flags& flags, const CLI::App& app, rqf::transport::ParticipantOptions* dds,
                       std::string* run_id) {
  *run_id = flags.run_id;
  if (flags.run_dir.empty()) {
    *dds = flags.dds;
    dds->name = "rqf-ctl";
    return rqf::Status::Ok();
  }
  const std::filesystem::path run_dir(flags.run_dir);
  if (run_id->empty()) {
    RQF_ASSIGN_OR_RETURN(*run_id, rqf::ReadRunId(run_dir));
  }
  rqf::StatusOr<rqf::transport::ParticipantOptions> endpoint = rqf::ReadRunEndpoint(run_dir);
  if (endpoint.ok()) {
    *dds = *endpoint;
  } else if (endpoint.status().code() == rqf::StatusCode::kNotFound) {
    // A run dir of a learner that has not started yet: its config is all there is.
    rqf::ConfigFlags config_flags;
    config_flags.config_path = (run_dir / rqf::kResolvedConfigFileName).string();
    RQF_ASSIGN_OR_RETURN(rqf::config::RunConfig config, rqf::LoadConfigFromFlags(config_flags));
    *dds = rqf::ParticipantOptionsFromConfig(config.transport(), "rqf-ctl");
    spdlog::warn("rqf-ctl: {}; using the transport of {}", endpoint.status().message(), config_flags.config_path);
  } else {
    return endpoint.status();
  }
  const bool profile_given = app.count("--dds-profile") > 0;
  if (IsProfileFile(dds->profile) && !profile_given) {
    return rqf::InvalidArgumentError("the learner of " + flags.run_dir + " runs with the secure profile " +
                                     dds->profile +
                                     ": pass --dds-profile with the operator's (make-pki.sh's OUTDIR/operator.xml)");
  }
  rqf::transport::OverrideFromGivenFlags(app, flags.dds, dds);
  dds->name = "rqf-ctl";
  return rqf::Status::Ok();
}

// The run id of the learner's control state (TRANSIENT_LOCAL: its last sample reaches a late reader).
rqf::StatusOr<std::string> DiscoverRunId(const rqf::transport::Participant& participant, Clock::time_point deadline) {
  std::unique_ptr<rqf::transport::Reader<rqf::Control>> control;
  RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(
      rqf::transport::Reader<rqf::Control>::Create(participant, &control), "creating the control reader"));
  std::vector<rqf::Control> samples;
  while (Clock::now() < deadline) {
    if (control->Take(1, milliseconds(100), &samples).ok() && !samples.empty() && !samples.back().run_id().empty()) {
      return samples.back().run_id();
    }
  }
  return rqf::Status(rqf::StatusCode::kFailedPrecondition,
                     "no learner's control state on " + participant.TopicName("control") +
                         " (domain " + std::to_string(participant.domain_id()) +
                         "): is the run going? Give --run-dir, or --run-id with the right --dds-domain/--dds-prefix");
}

void PrintReply(const rqf::CommandReply& reply) {
  rqf::JsonLine line;
  line.Add("event", "reply")
      .Add("command_id", reply.command_id())
      .Add("run_id", reply.run_id())
      .Add("result", rqf::ReplyResultName(reply.result()))
      .Add("message", reply.message())
      .Raw("status", reply.status_json().empty() ? "null" : reply.status_json());
  line.Print();
}

rqf::Status RunCtl(const Flags& flags, const CLI::App& app) {
  rqf::transport::ParticipantOptions dds;
  std::string run_id;
  RQF_RETURN_IF_ERROR(ResolveRun(flags, app, &dds, &run_id));
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(flags.timeout_s));
  // The syntax before joining, so that a typo exits 2 at once.
  const std::string command_id = flags.command_id.empty() ? NewCommandId() : flags.command_id;
  const std::string operator_name = flags.operator_name.empty() ? DefaultOperator() : flags.operator_name;
  RQF_ASSIGN_OR_RETURN(rqf::OperatorCommand command,
                       rqf::ctl::BuildCommand(flags.command, run_id, command_id, operator_name));

  std::unique_ptr<rqf::transport::Participant> participant;
  std::unique_ptr<rqf::transport::Reader<rqf::CommandReply>> replies;
  std::unique_ptr<rqf::transport::Writer<rqf::OperatorCommand>> commands;
  std::string where;
  auto remaining = [&] { return std::max(Clock::duration::zero(), deadline - Clock::now()); };
  // A command written before the learner's reader matched would not reach it (the topic is volatile), so the
  // learner's endpoints must match first. Under DDS-Security, Fast DDS 2.9 can leave the authentication of a
  // participant with the learner stalled for good (seen over TCP and UDP: no match for minutes, "No key
  // material yet" at the learner); a new participant starts a new handshake. So when nothing matched within
  // --rejoin-after-s, rqf-ctl starts over with a new participant, until --timeout-s is spent.
  const auto rejoin =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(flags.rejoin_after_s));
  // The participant given up on lives until its successor exists, so that the successor does not take its
  // participant id (and with it its locators) again.
  std::unique_ptr<rqf::transport::Participant> given_up;
  for (int participants = 1;; ++participants) {
    RQF_RETURN_IF_ERROR(
        rqf::transport::ToStatus(rqf::transport::Participant::Create(dds, &participant), "joining DDS"));
    given_up.reset();
    const auto join_deadline = std::min(deadline, Clock::now() + rejoin);
    auto before_rejoin = [&] { return std::max(Clock::duration::zero(), join_deadline - Clock::now()); };
    bool matched = false;
    if (run_id.empty()) {
      if (rqf::StatusOr<std::string> discovered = DiscoverRunId(*participant, join_deadline);
          discovered.ok()) {
        run_id = *discovered;
        command.run_id(run_id);
      } else if (discovered.status().code() != rqf::StatusCode::kFailedPrecondition ||
                 remaining() == Clock::duration::zero()) {
        return discovered.status();  // a reader DDS refused, or no control state within --timeout-s
      }
    }
    if (!run_id.empty()) {
      RQF_RETURN_IF_ERROR(
          rqf::transport::ToStatus(rqf::transport::Reader<rqf::CommandReply>::Create(*participant, &replies),
                                   "creating the reply reader"));
      RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(
          rqf::transport::Writer<rqf::OperatorCommand>::Create(*participant, &commands),
          "creating the command writer"));
      where = fmt::format("{} on DDS domain {} (profile {})", commands->topic_name(), dds.domain_id,
                          participant->profile());
      matched = commands->WaitForMatchedReaders(1, before_rejoin()).ok() &&
                replies->WaitForMatchedWriters(1, before_rejoin()).ok();
    }
    if (matched) break;
    if (remaining() == Clock::duration::zero()) {
      return rqf::Status(
          rqf::StatusCode::kFailedPrecondition,
          fmt::format("no learner matched {} within {:g} s ({} DDS participant(s); is the run going? "
                      "under DDS-Security, is this the operator's identity?)",
                      where, flags.timeout_s, participants));
    }
    spdlog::warn("rqf-ctl: no learner matched {} within {:g} s; a new DDS participant ({})",
                 where.empty() ? "the control topic" : where, flags.rejoin_after_s, participants + 1);
    commands.reset();
    replies.reset();
    given_up = std::move(participant);
  }
  spdlog::info("rqf-ctl: sending {} ({}) to run '{}' on {}", flags.command.kind, command_id, run_id, where);

  std::optional<rqf::CommandReply> foreign;  // a reply from another run's learner on the same topics
  std::optional<Clock::time_point> foreign_grace;
  auto next_send = Clock::now();
  std::vector<rqf::CommandReply> taken;
  while (Clock::now() < deadline) {
    if (Clock::now() >= next_send) {
      if (rqf::transport::TransportStatus status = commands->Write(command, milliseconds(500)); !status.ok()) {
        spdlog::warn("rqf-ctl: sending the command: {}", status.ToString());
      }
      next_send = Clock::now() + milliseconds(flags.retry_ms);
    }
    if (foreign_grace && Clock::now() >= *foreign_grace) break;
    if (!replies->Take(16, milliseconds(50), &taken).ok()) continue;
    for (rqf::CommandReply& reply : taken) {
      if (reply.command_id() != command_id) continue;  // another operator's
      if (reply.run_id() != run_id) {
        // Another run's learner shares the topics; give this run's learner a moment before reporting it.
        if (!foreign) {
          foreign = reply;
          foreign_grace = Clock::now() + milliseconds(500);
        }
        continue;
      }
      // A duplicate of an id this invocation made up answers a copy it sent again: the learner took the first
      // copy -- it remembers applied commands and failed checkpoints only -- and that reply did not arrive (a
      // reply written before the learner's writer has matched this reader is not delivered: the topic is
      // volatile). Its message is the first reply's. With --command-id an earlier rqf-ctl may have sent it.
      if (reply.result() == rqf::kReplyDuplicate && flags.command_id.empty()) {
        reply.result(reply.message().rfind("checkpoint failed", 0) == 0 ? rqf::kReplyFailed : rqf::kReplyApplied);
      }
      PrintReply(reply);
      switch (reply.result()) {
        case rqf::kReplyApplied:
        case rqf::kReplyDuplicate:
          return rqf::Status::Ok();
        case rqf::kReplyRejected:
          return rqf::InvalidArgumentError("the learner rejected the command: " + reply.message());
        default:
          return rqf::InternalError("the command failed in the learner: " + reply.message());
      }
    }
  }
  if (foreign) {
    PrintReply(*foreign);
    return rqf::InvalidArgumentError("only the learner of run '" + foreign->run_id() + "' replied: " + foreign->message());
  }
  return rqf::Status(rqf::StatusCode::kFailedPrecondition,
                     fmt::format("no reply from run '{}' on {} within {:g} s", run_id, where, flags.timeout_s));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rqf-ctl: live control of a running learner over DDS (status, malfunction, repair, graph, checkpoint, "
               "pause, resume, stop)"};
  Flags flags;
  rqf::transport::AddParticipantFlags(&app, &flags.dds, rqf::transport::DdsFlagDefaults::kRunDirEndpoint);
  app.add_option("--run-dir", flags.run_dir, "The run's directory (its run id and the learner's DDS endpoint)");
  app.add_option("--run-id", flags.run_id, "The run's id (default: --run-dir's, else the learner's control state's)");
  app.add_option("--timeout-s", flags.timeout_s, "How long to wait for the learner's reply")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  app.add_option("--retry-ms", flags.retry_ms, "The command is sent again this often until a reply comes")
      ->check(CLI::Range(50, 60000))
      ->capture_default_str();
  app.add_option("--rejoin-after-s", flags.rejoin_after_s,
                 "With no learner matched after this long, start over with a new DDS participant (a stalled "
                 "DDS-Security handshake gets a new one)")
      ->check(CLI::Range(0.5, 3600.0))
      ->capture_default_str();
  app.add_option("--operator", flags.operator_name, "Who sends it, for the learner's log (default: $USER@host)");
  app.add_option("--command-id", flags.command_id,
                 "The command's id (default: a new one); the learner applies an id once, so repeating a command with "
                 "its id is safe");
  rqf::AddLogLevelFlag(app, &flags.log_level);
  app.require_subcommand(1, 1);

  rqf::ctl::CommandArgs& args = flags.command;
  app.add_subcommand("status", "Print the learner's state (phase, counters, graph, malfunctions, detector)");
  CLI::App* malfunction =
      app.add_subcommand("malfunction", "Break an agent's leg; the actors apply it from their next episode");
  malfunction->add_option("--agent", args.agent, "The agent (leg), 0..3")->required();
  malfunction->add_option("--mode", args.mode, "zero_action, locked_joint, noisy or inverted")->required();
  malfunction->add_option("--sigma", args.sigma, "noisy: the noise's standard deviation (action units)");
  CLI::App* repair = app.add_subcommand("repair", "End an agent's malfunction");
  repair->add_option("--agent", args.agent, "The agent (leg), 0..3")->required();
  CLI::App* graph = app.add_subcommand("graph", "Replace the relational graph of the team update");
  graph->add_option("--preset", args.preset, "identity, paper_before or paper_after (with --agent)");
  graph->add_option("--agent", args.agent, "paper_after: the diminished agent");
  graph->add_option("--edges", args.edges, "Explicit edges i:j:w,... (w_ij in [0, 1]; a pair not listed has none)");
  app.add_subcommand("checkpoint", "Write a checkpoint now");
  app.add_subcommand("pause", "Hold the train actors (no insert credit); the learner keeps its state");
  app.add_subcommand("resume", "Let the train actors go on");
  app.add_subcommand("stop", "Stop the run as on a signal (a final checkpoint; resumable with rqf-launch --resume)");
  if (const std::optional<int> exit_code = rqf::ParseCommandLine(app, argc, argv)) return *exit_code;
  args.kind = app.get_subcommands().front()->get_name();
  rqf::SetUpProcessLogging("rqf-ctl", spdlog::level::from_str(flags.log_level));
  const rqf::Status status = RunCtl(flags, app);
  return rqf::transport::FinishProcess("rqf-ctl", status);
}
