// rqf-replay: plays a recording (rqf-record) back, so that a learner can be fed without actors.
//
//   --mode offline  feeds a LearnerEngine of the recording's config and run id directly from the file
//                   (tools/replay/offline_replay.h) and prints the hash of its final weights;
//   --mode dds      publishes the recorded transition batches and episode reports on the run's topics
//                   (the config's transport section, overridden by --dds-*), either keeping the recorded
//                   gaps (--pace original), as fast as the learner takes them (--pace fast: the topics'
//                   back-pressure paces the writes), or in lockstep with the learner (--pace lockstep, see
//                   below), and the recorded operator commands (rqf-ctl) on rqf/command. Control records are
//                   the learner's output and are not republished. A learner started afresh has a new run id: --retarget-run takes it from
//                   the learner's rqf/control and puts it into the samples that carried the recorded run's
//                   id (samples of other runs stay foreign, so the learner rejects them as it did).
//
// --pace lockstep: the learner sees the records in the file's order across the two topics, which DDS does
// not promise by itself (each topic is ordered, the two are not). Before an episode report that follows
// transition batches, the replay waits until the learner's control state shows the env steps those batches
// add up to (it runs the learner's own SampleValidator on them, so it knows which ones the learner accepts);
// after a training episode report, until the learner's episode count has moved past it; and before a batch that
// follows episode reports, until the learner has taken them all (Control.episode_reports) -- an eval report
// too, whose round may end a phase and apply a schedule event (a new graph) that the batch must see. Before an
// operator command, until the learner has taken everything before it; then the command is sent (again each
// second) until the learner replies, so that it applies between the same records as offline. With
// learner.lockstep (updates run inside Ingest, by insert count) the learner then does exactly what the
// offline replay does, and ends with the same weights hash.
//
// Exit codes: 0 replayed; 2 usage error, missing or foreign file; 1 corrupt recording or runtime failure.
//
// The last line of standard output is one JSON object: {"event":"final","mode":...,...}; in offline mode it
// carries "weights_hash" (WeightsHash, 16 hex digits); in dds mode "learner_done": with --pace lockstep whether
// the learner had finished its run when the recording ended (false: it waits for what the recording does not
// hold, e.g. the evaluation rounds of a recorded run that pinned other versions, and says so in its log), null
// otherwise.
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "common/blas_threads.h"
#include "common/config/config_hash.h"
#include "common/config/config_validator.h"
#include "common/process/command_line.h"
#include "common/process/json_line.h"
#include "common/process/log_level_flag.h"
#include "common/process/logging.h"
#include "common/process/stop_signal.h"
#include "common/status.h"
#include "common/transport/status_conversion.h"
#include "common/transport/participant.h"
#include "common/transport/participant_config.h"
#include "common/transport/participant_flags.h"
#include "common/transport/process_exit.h"
#include "common/transport/reader.h"
#include "common/transport/writer.h"
#include "idl/command.h"
#include "idl/episode_report.h"
#include "learner/learner_engine.h"
#include "learner/sample_validator.h"
#include "tools/record/recording_convert.h"
#include "tools/record/recording_reader.h"
#include "tools/replay/offline_replay.h"

namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;
using std::chrono::seconds;

struct Flags {
  std::string in;
  std::string mode = "offline";
  std::string pace = "fast";
  rqf::transport::ParticipantOptions dds;
  bool retarget_run = false;
  int wait_s = 60;
  int write_timeout_s = 60;
  std::string run_dir;
  int update_threads = 1;
  std::string log_level = "info";
};

// {"key": count, ...}
std::string JsonMap(const std::map<std::string, int64_t>& counts) {
  rqf::JsonLine object;
  for (const auto& [key, count] : counts) object.Add(key, count);
  return object.str();
}

rqf::Status ReplayOffline(const Flags& flags, rqf::RecordingReader* reader) {
  const rqf::recording::RecordingHeader& header = reader->header();
  RQF_RETURN_IF_ERROR(rqf::ValidateRunConfig(header.config(), flags.in + " (recording header)"));
  if (rqf::ConfigHash(header.config()) != header.config_hash()) {
    spdlog::warn(
        "rqf-replay: the recorded config hashes to {} but the header says {}: the learner will reject "
        "the samples as of another config",
        rqf::ConfigHashHex(rqf::ConfigHash(header.config())), rqf::ConfigHashHex(header.config_hash()));
  }
  rqf::LearnerEngineOptions options;
  options.run_id = header.run_id();
  options.run_dir = flags.run_dir;
  options.update_threads = flags.update_threads;
  RQF_ASSIGN_OR_RETURN(std::unique_ptr<rqf::LearnerEngine> engine,
                       rqf::LearnerEngine::Create(header.config(), options));
  spdlog::info("rqf-replay: offline replay of run '{}' ({}lockstep) from {}", header.run_id(),
               header.config().learner().lockstep() ? "" : "not in ", flags.in);
  const auto start = Clock::now();
  RQF_ASSIGN_OR_RETURN(const rqf::OfflineReplayResult result, rqf::ReplayOffline(reader, engine.get()));
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  if (result.truncated_tail)
    spdlog::warn("rqf-replay: the recording ends in an incomplete frame at byte {} (left out)",
                 reader->tail_offset());
  if (!flags.run_dir.empty()) RQF_RETURN_IF_ERROR(engine->FlushMetrics());
  rqf::JsonLine line;
  line.Add("event", "final")
      .Add("mode", "offline")
      .Add("records", result.records)
      .Add("batches", result.batches)
      .Add("batches_rejected", result.batches_rejected)
      .Raw("rejected_by_reason", JsonMap(result.rejected_by_reason))
      .Add("episodes", result.episodes)
      .Add("episodes_rejected", result.episodes_rejected)
      .Add("updates", engine->Stats().updates)
      .Add("weights_taken", result.weights_taken)
      .Add("commands", result.commands)
      .Add("commands_applied", result.commands_applied)
      .Add("closed_cleanly", result.closed_cleanly)
      .Add("truncated_tail", result.truncated_tail)
      .Add("seconds", elapsed)
      .Add("weights_hash", rqf::ConfigHashHex(result.weights_hash))
      .Add("blas_kernel", rqf::BlasKernelName());
  line.Print();
  return rqf::Status::Ok();
}

// Writes `sample`, retrying while the learner's history is full, up to the write timeout.
template <typename T>
rqf::Status WriteWithBackPressure(rqf::transport::Writer<T>* writer, const T& sample, const Flags& flags) {
  const auto deadline = Clock::now() + seconds(flags.write_timeout_s);
  while (true) {
    const rqf::transport::TransportStatus status = writer->Write(sample, milliseconds(100));
    if (status.ok()) return rqf::Status::Ok();
    if (!status.IsTimeout()) return rqf::transport::ToStatus(status, "writing to " + writer->topic_name());
    if (rqf::StopSignal() != 0)
      return rqf::FailedPreconditionError("interrupted while writing to " + writer->topic_name());
    if (Clock::now() >= deadline) {
      return rqf::FailedPreconditionError("the learner took nothing from " + writer->topic_name() + " for " +
                                          std::to_string(flags.write_timeout_s) + " s");
    }
  }
}

rqf::Status ReplayDds(const Flags& flags, const CLI::App& app, rqf::RecordingReader* reader) {
  const rqf::recording::RecordingHeader& header = reader->header();
  rqf::transport::ParticipantOptions dds =
      rqf::ParticipantOptionsFromConfig(header.config().transport(), "rqf-replay");
  rqf::transport::OverrideFromGivenFlags(app, flags.dds, &dds);

  std::unique_ptr<rqf::transport::Participant> participant;
  RQF_RETURN_IF_ERROR(
      rqf::transport::ToStatus(rqf::transport::Participant::Create(dds, &participant), "joining the DDS domain"));
  std::unique_ptr<rqf::transport::Writer<rqf::TransitionBatch>> transitions;
  std::unique_ptr<rqf::transport::Writer<rqf::EpisodeReport>> episodes;
  RQF_RETURN_IF_ERROR(
      rqf::transport::ToStatus(rqf::transport::Writer<rqf::TransitionBatch>::Create(*participant, &transitions),
                    "creating the transitions writer"));
  RQF_RETURN_IF_ERROR(
      rqf::transport::ToStatus(rqf::transport::Writer<rqf::EpisodeReport>::Create(*participant, &episodes),
                    "creating the episodes writer"));
  spdlog::info("rqf-replay: waiting up to {} s for a learner on {}", flags.wait_s, transitions->topic_name());
  RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(transitions->WaitForMatchedReaders(1, seconds(flags.wait_s)),
                                    "waiting for a reader of " + transitions->topic_name()));
  RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(episodes->WaitForMatchedReaders(1, seconds(flags.wait_s)),
                                    "waiting for a reader of " + episodes->topic_name()));

  std::string target_run = header.run_id();
  if (flags.retarget_run) {
    std::unique_ptr<rqf::transport::Reader<rqf::Control>> control;
    RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(rqf::transport::Reader<rqf::Control>::Create(*participant, &control),
                                      "creating the control reader"));
    std::vector<rqf::Control> controls;
    RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(control->Take(1, seconds(flags.wait_s), &controls),
                                      "waiting for the learner's control state"));
    target_run = controls.front().run_id();
    spdlog::info("rqf-replay: samples of run '{}' are replayed as run '{}'", header.run_id(), target_run);
  }

  // Lockstep: the learner's counts as its control state shows them, and what they must reach.
  const bool lockstep = flags.pace == "lockstep";
  std::unique_ptr<rqf::transport::Reader<rqf::Control>> control_reader;
  std::optional<rqf::Control> latest;
  rqf::SampleExpectations expectations;  // the rest as the learner's defaults
  expectations.run_id = target_run;
  expectations.config_hash = rqf::ConfigHash(header.config());
  expectations.shape = rqf::LearnerEngineOptions().shape;
  rqf::SampleValidator validator(expectations);
  uint64_t expected_env_steps = 0, expected_episodes = 0;
  bool transitions_since_episode = false;
  uint64_t expected_reports = 0;     // episode reports published (and those the learner had taken before) ...
  bool reports_since_batch = false;  // ... which it must have taken before the next batch
  // Waits until the newest control state of the target run satisfies `done`.
  auto wait_for_learner = [&](const char* what, auto done) -> rqf::Status {
    const auto deadline = Clock::now() + seconds(flags.wait_s);
    std::vector<rqf::Control> controls;
    while (!latest || !done(*latest)) {
      if (rqf::StopSignal() != 0) return rqf::FailedPreconditionError(std::string("interrupted while waiting for ") + what);
      if (Clock::now() >= deadline) {
        return rqf::FailedPreconditionError(std::string("the learner's control state did not show ") + what +
                                            " within " + std::to_string(flags.wait_s) + " s");
      }
      if (!control_reader->Take(16, milliseconds(20), &controls).ok()) continue;
      for (rqf::Control& c : controls) {
        if (c.run_id() == target_run) latest = std::move(c);
      }
    }
    return rqf::Status::Ok();
  };
  if (lockstep) {
    RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(rqf::transport::Reader<rqf::Control>::Create(*participant, &control_reader),
                                      "creating the control reader"));
    RQF_RETURN_IF_ERROR(wait_for_learner("a control state", [](const rqf::Control&) { return true; }));
    // A fresh learner starts from 0, a resumed one from its checkpoint.
    expected_env_steps = latest->global_env_steps();
    expected_episodes = latest->global_episodes();
    expected_reports = latest->episode_reports();
  }

  // Operator commands (rqf-ctl) go to rqf/command; the writer and the reply reader are made at the first one, so
  // that a replay of a recording without commands needs no permission to command.
  std::unique_ptr<rqf::transport::Writer<rqf::OperatorCommand>> commands;
  std::unique_ptr<rqf::transport::Reader<rqf::CommandReply>> replies;
  auto replay_command = [&](const rqf::OperatorCommand& command) -> rqf::Status {
    if (commands == nullptr) {
      RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(
          rqf::transport::Reader<rqf::CommandReply>::Create(*participant, &replies), "creating the reply reader"));
      RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(
          rqf::transport::Writer<rqf::OperatorCommand>::Create(*participant, &commands), "creating the command writer"));
      RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(commands->WaitForMatchedReaders(1, seconds(flags.wait_s)),
                                                   "waiting for a reader of " + commands->topic_name()));
      RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(replies->WaitForMatchedWriters(1, seconds(flags.wait_s)),
                                                   "waiting for a writer of " + replies->topic_name()));
    }
    if (!lockstep) return WriteWithBackPressure(commands.get(), command, flags);
    // Lockstep: the learner applies it after what came before it in the file, and before what follows.
    RQF_RETURN_IF_ERROR(wait_for_learner("the samples before a command", [&](const rqf::Control& c) {
      return c.global_env_steps() >= expected_env_steps && c.episode_reports() >= expected_reports;
    }));
    transitions_since_episode = false;
    reports_since_batch = false;
    const auto deadline = Clock::now() + seconds(flags.wait_s);
    std::vector<rqf::CommandReply> taken;
    while (Clock::now() < deadline) {
      RQF_RETURN_IF_ERROR(WriteWithBackPressure(commands.get(), command, flags));
      const auto resend = Clock::now() + seconds(1);
      while (Clock::now() < resend) {
        if (!replies->Take(16, milliseconds(20), &taken).ok()) continue;
        for (const rqf::CommandReply& reply : taken) {
          if (reply.command_id() == command.command_id()) return rqf::Status::Ok();
        }
      }
    }
    return rqf::FailedPreconditionError("the learner did not reply to command " + command.command_id() + " within " +
                                        std::to_string(flags.wait_s) + " s");
  };

  const auto start = Clock::now();
  int64_t records = 0, batches = 0, reports = 0, controls_skipped = 0, commands_published = 0;
  rqf::recording::Record record;
  while (true) {
    if (rqf::StopSignal() != 0)
      return rqf::FailedPreconditionError("interrupted after " + std::to_string(records) + " records");
    RQF_ASSIGN_OR_RETURN(const bool more, reader->Next(&record));
    if (!more) break;
    ++records;
    if (record.has_control()) {
      ++controls_skipped;
      continue;
    }
    if (flags.pace == "original")
      std::this_thread::sleep_until(start + std::chrono::nanoseconds(record.receive_time_ns()));
    if (record.has_transitions()) {
      RQF_ASSIGN_OR_RETURN(rqf::TransitionBatch batch, rqf::FromRecording(record.transitions()));
      if (batch.run_id() == header.run_id()) batch.run_id(target_run);
      if (lockstep && reports_since_batch) {
        RQF_RETURN_IF_ERROR(wait_for_learner("the episode reports before a batch", [&](const rqf::Control& c) {
          return c.episode_reports() >= expected_reports;
        }));
        reports_since_batch = false;
      }
      if (lockstep && !validator.Check(batch)) {
        expected_env_steps += batch.num_steps();
        transitions_since_episode = true;
      }
      RQF_RETURN_IF_ERROR(WriteWithBackPressure(transitions.get(), batch, flags));
      ++batches;
    } else if (record.has_command()) {
      RQF_ASSIGN_OR_RETURN(rqf::OperatorCommand command, rqf::FromRecording(record.command()));
      if (command.run_id() == header.run_id()) command.run_id(target_run);
      RQF_RETURN_IF_ERROR(replay_command(command));
      ++commands_published;
    } else if (record.has_episode()) {
      RQF_ASSIGN_OR_RETURN(rqf::EpisodeReport report, rqf::FromRecording(record.episode()));
      if (report.run_id() == header.run_id()) report.run_id(target_run);
      if (lockstep && transitions_since_episode) {
        RQF_RETURN_IF_ERROR(wait_for_learner("the transitions before an episode report", [&](const rqf::Control& c) {
          return c.global_env_steps() >= expected_env_steps;
        }));
        transitions_since_episode = false;
      }
      RQF_RETURN_IF_ERROR(WriteWithBackPressure(episodes.get(), report, flags));
      ++reports;
      ++expected_reports;
      reports_since_batch = true;
      if (lockstep && report.role() == rqf::kRoleTrain && rqf::CheckEpisodeReport(report, target_run).empty()) {
        ++expected_episodes;
        RQF_RETURN_IF_ERROR(wait_for_learner("a training episode", [&](const rqf::Control& c) {
          return c.global_episodes() >= expected_episodes;
        }));
      }
    }
  }
  RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(transitions->WaitForAcknowledgments(seconds(flags.wait_s)),
                                    "waiting for the learner to acknowledge the transitions"));
  RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(episodes->WaitForAcknowledgments(seconds(flags.wait_s)),
                                    "waiting for the learner to acknowledge the episodes"));
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  spdlog::info("rqf-replay: published {} transition batches, {} episode reports and {} operator commands in {:.2f} s",
               batches, reports, commands_published, elapsed);
  // Lockstep: whether the learner is done now that the recording has ended, or waits for something the recording
  // does not hold (an evaluation round's episodes: those of a recorded run whose rounds pinned other versions).
  std::string learner_done = "null";
  if (lockstep) {
    const auto settle = Clock::now() + seconds(3);  // the learner publishes its control state every ~100 ms
    std::vector<rqf::Control> controls;
    while (Clock::now() < settle && !(latest && latest->phase() == rqf::kPhaseDone)) {
      if (!control_reader->Take(16, milliseconds(20), &controls).ok()) continue;
      for (rqf::Control& c : controls) {
        if (c.run_id() == target_run) latest = std::move(c);
      }
    }
    const bool done = latest && latest->phase() == rqf::kPhaseDone;
    learner_done = done ? "true" : "false";
    if (!done) {
      const rqf::EvalRequest& round = latest->eval_request();
      spdlog::warn("rqf-replay: the recording has ended and the learner is not done ({} training episodes{}): it waits "
                   "for what the recording does not hold; stop it with rqf-ctl stop",
                   latest->global_episodes(),
                   round.round_id() == 0 ? std::string()
                                         : ", evaluation round " + std::to_string(round.round_id()) +
                                               " of weights version " + std::to_string(round.pinned_version()) +
                                               " without its " + std::to_string(round.episodes()) + " episodes");
    }
  }
  rqf::JsonLine line;
  line.Add("event", "final")
      .Add("mode", "dds")
      .Add("records", records)
      .Add("batches_published", batches)
      .Add("episodes_published", reports)
      .Add("commands_published", commands_published)
      .Add("controls_skipped", controls_skipped)
      .Add("closed_cleanly", reader->closed_cleanly())
      .Add("truncated_tail", reader->truncated_tail())
      .Raw("learner_done", learner_done)
      .Add("run_id", target_run)
      .Add("seconds", elapsed);
  line.Print();
  std::fflush(stdout);
  return rqf::Status::Ok();
}

rqf::Status RunReplay(const Flags& flags, const CLI::App& app) {
  RQF_ASSIGN_OR_RETURN(std::unique_ptr<rqf::RecordingReader> reader, rqf::RecordingReader::Open(flags.in));
  if (flags.mode == "offline") return ReplayOffline(flags, reader.get());
  return ReplayDds(flags, app, reader.get());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rqf-replay: plays a recording back into DDS or straight into a learner"};
  Flags flags;
  app.add_option("--in", flags.in, "Recording file (rqf-record)")->required();
  app.add_option("--mode", flags.mode, "dds: publish the samples; offline: feed a learner engine in-process")
      ->check(CLI::IsMember({"dds", "offline"}))
      ->capture_default_str();
  app.add_option("--pace", flags.pace,
                 "dds: original (the recorded gaps), fast (as fast as the learner takes), or lockstep (the "
                 "learner sees the file's order across topics: bit-identical to offline with learner.lockstep)")
      ->check(CLI::IsMember({"original", "fast", "lockstep"}))
      ->capture_default_str();
  rqf::transport::AddParticipantFlags(&app, &flags.dds);
  app.add_flag("--retarget-run", flags.retarget_run,
               "dds: replay the recorded run's samples under the run id of the learner's control state");
  app.add_option("--wait-s", flags.wait_s, "dds: how long to wait for the learner (and its acknowledgments)")
      ->check(CLI::Range(1, 3600))
      ->capture_default_str();
  app.add_option("--write-timeout-s", flags.write_timeout_s,
                 "dds: longest wait for room in the learner's history")
      ->check(CLI::Range(1, 3600))
      ->capture_default_str();
  app.add_option("--run-dir", flags.run_dir,
                 "offline: where the learner writes its CSVs (default: no files)");
  app.add_option("--update-threads", flags.update_threads, "offline: threads of the update")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  rqf::AddLogLevelFlag(app, &flags.log_level);
  if (const std::optional<int> exit_code = rqf::ParseCommandLine(app, argc, argv)) return *exit_code;
  rqf::SetUpProcessLogging("rqf-replay", spdlog::level::from_str(flags.log_level));
  rqf::InstallStopSignalHandlers();

  const rqf::Status status = RunReplay(flags, app);
  return rqf::transport::FinishProcess("rqf-replay", status);
}
