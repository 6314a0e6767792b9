// rqf-record: records a run's DDS streams (rqf/transitions, rqf/episodes, rqf/control, and the operators'
// rqf/command) into a recording
// file (tools/record/recording_format.h), every sample as received, those the learner rejects included.
//
// The run is found like rqf-learner finds it: --config FILE (with --set overrides), or --run-dir DIR
// (its config.textproto); the config's transport section gives the DDS domain and topic prefix, and the
// --dds-* flags override it. The run id is the first rqf/control sample's (or --run-id); the recording's
// header holds it with the resolved config and its hash. A control sample that carries another config hash
// than the config's is refused (exit 2): the header would describe another run.
//
// Until the header is written (the run id is known) transitions and episodes wait in DDS (back-pressure on
// the actors, which also wait for the learner's control). The file is <out>.partial while recording and is
// renamed to <out> when it closes cleanly: on SIGINT / SIGTERM, or, with --exit-on-stop, once the control
// state says stop and the streams have gone quiet.
//
// Memory is bounded: samples wait in the DDS readers' histories (the topics' QoS bounds them: 256 batches,
// 1024 episode reports) and in the writer's buffer (RecordingWriterOptions::flush_bytes, 1 MiB, or
// --flush-interval-ms, whichever comes first). Within a topic the file keeps the order of arrival; across
// topics the order is the order in which this process took them (DDS orders no samples across topics).
//
// Start the recorder before the run's actors: an actor sends as soon as the learner's reader matches its
// writer, and a sample written before the recorder's reader matched that writer is not in the recording
// (seen: the first batch and episode of a run when the recorder and the actors started together).
//
// Exit codes: 0 recorded and closed; 2 usage or config error; 1 runtime failure (DDS, disk, nothing
// received before a stop).
//
// Standard output carries two JSON lines for launchers and tests:
//   {"event":"ready",...}  once subscribed (domain, topic prefix, output path, pid)
//   {"event":"final",...}  at exit (records by type, bytes, seconds, path, and missed_batches / missed_env_steps:
//                          what the actors' sequence numbers say never arrived, tools/record/stream_gaps.h)
// Size and rate are logged (stderr) every --report-period-ms and at the end.
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "common/config/config_flags.h"
#include "common/config/config_hash.h"
#include "common/config/config_loader.h"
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
#include "idl/control.h"
#include "idl/episode_report.h"
#include "idl/command.h"
#include "idl/recording.pb.h"
#include "idl/transition_batch.h"
#include "tools/record/recording_convert.h"
#include "tools/record/recording_writer.h"
#include "tools/record/stream_gaps.h"

namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

// A recorded topic in the recording's header: its DDS name and type, from the wire table.
template <typename T>
void AddRecordedTopic(const rqf::transport::Participant& participant,
                      rqf::recording::RecordingHeader* header) {
  rqf::recording::TopicInfo* topic = header->add_topics();
  topic->set_topic_name(participant.TopicName(rqf::transport::TopicOf<T>::kSuffix));
  topic->set_type_name(std::string(rqf::transport::TopicOf<T>::kDdsTypeName));
}

struct Flags {
  rqf::ConfigFlags config;
  rqf::transport::ParticipantOptions dds;
  std::string run_dir;
  std::string run_id;
  std::string out;
  bool overwrite = false;
  bool exit_on_stop = false;
  int quiet_ms = 500;
  int report_period_ms = 5000;
  int flush_interval_ms = 1000;
  std::string log_level = "info";
};

// What was recorded, for the progress lines and the final line.
struct Counts {
  int64_t transitions = 0;
  int64_t env_steps = 0;
  int64_t episodes = 0;
  int64_t controls = 0;
  int64_t commands = 0;
  int64_t records() const { return transitions + episodes + controls + commands; }
};

class Recorder {
 public:
  Recorder(const Flags& flags, rqf::config::RunConfig config, rqf::transport::ParticipantOptions dds)
      : flags_(flags),
        config_(std::move(config)),
        config_hash_(rqf::ConfigHash(config_)),
        dds_(std::move(dds)) {}

  rqf::Status Subscribe() {
    RQF_RETURN_IF_ERROR(
        rqf::transport::ToStatus(rqf::transport::Participant::Create(dds_, &participant_), "joining the DDS domain"));
    RQF_RETURN_IF_ERROR(
        rqf::transport::ToStatus(rqf::transport::Reader<rqf::TransitionBatch>::Create(*participant_, &transitions_),
                      "creating the transitions reader"));
    RQF_RETURN_IF_ERROR(
        rqf::transport::ToStatus(rqf::transport::Reader<rqf::EpisodeReport>::Create(*participant_, &episodes_),
                      "creating the episodes reader"));
    RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(rqf::transport::Reader<rqf::Control>::Create(*participant_, &control_),
                                      "creating the control reader"));
    RQF_RETURN_IF_ERROR(rqf::transport::ToStatus(
        rqf::transport::Reader<rqf::OperatorCommand>::Create(*participant_, &commands_), "creating the command reader"));
    return rqf::Status::Ok();
  }

  rqf::Status Run() {
    if (!flags_.run_id.empty()) RQF_RETURN_IF_ERROR(OpenRecording(flags_.run_id));
    Clock::time_point last_report = Clock::now();
    Counts at_last_report;
    uint64_t bytes_at_last_report = 0;
    std::optional<Clock::time_point> stop_seen_at;
    Clock::time_point last_sample = Clock::now();
    while (true) {
      if (rqf::StopSignal() != 0) {
        spdlog::info("rqf-record: received signal {}", rqf::StopSignal());
        break;
      }
      bool any = false;
      if (writer_ == nullptr) {
        // Waiting for the run id: only control samples are taken (the others wait in DDS).
        std::vector<rqf::Control> controls;
        if (control_->Take(16, milliseconds(20), &controls).ok()) {
          // Refused before the file exists: a recording of another config is no recording of this run.
          RQF_RETURN_IF_ERROR(CheckConfigHash(controls.front().run_id(), controls.front()));
          RQF_RETURN_IF_ERROR(OpenRecording(controls.front().run_id()));
          for (const rqf::Control& c : controls) RQF_RETURN_IF_ERROR(RecordControl(c, &stop_seen_at));
        }
        continue;
      }
      RQF_ASSIGN_OR_RETURN(any, TakeAll(milliseconds(5), &stop_seen_at));
      const Clock::time_point now = Clock::now();
      if (any) last_sample = now;
      RQF_RETURN_IF_ERROR(writer_->MaybeFlush());
      if (now - last_report >= milliseconds(flags_.report_period_ms)) {
        const double seconds = std::chrono::duration<double>(now - last_report).count();
        spdlog::info(
            "rqf-record: {} records ({} transition batches, {} env steps, {} episodes, {} control), {:.2f} "
            "MB; "
            "last {:.1f} s: {:.1f} records/s, {:.3f} MB/s",
            counts_.records(), counts_.transitions, counts_.env_steps, counts_.episodes, counts_.controls,
            double(writer_->bytes()) / 1e6, seconds,
            double(counts_.records() - at_last_report.records()) / seconds,
            double(writer_->bytes() - bytes_at_last_report) / 1e6 / seconds);
        last_report = now;
        at_last_report = counts_;
        bytes_at_last_report = writer_->bytes();
      }
      // After the run's stop, what the actors sent before it may still be on the way: wait for quiet.
      if (stop_seen_at && flags_.exit_on_stop && now - last_sample >= milliseconds(flags_.quiet_ms)) {
        spdlog::info("rqf-record: the run's control state says stop; the streams are quiet");
        break;
      }
    }
    if (writer_ == nullptr) {
      return rqf::FailedPreconditionError(
          "stopped before any rqf/control sample of a run arrived, so no run id is known and nothing was "
          "recorded (is the learner running on this domain and prefix? --run-id records without it)");
    }
    // What already arrived is part of the recording.
    for (int round = 0; round < 1000; ++round) {
      RQF_ASSIGN_OR_RETURN(const bool any, TakeAll(milliseconds(0), &stop_seen_at));
      if (!any) break;
    }
    return writer_->Close();
  }

  void PrintFinalLine() const {
    const double seconds = std::chrono::duration<double>(Clock::now() - started_).count();
    const uint64_t bytes = writer_ ? writer_->bytes() : 0;
    rqf::JsonLine line;
    line.Add("event", "final")
        .Add("closed", writer_ && writer_->closed())
        .Add("records", counts_.records())
        .Add("transition_batches", counts_.transitions)
        .Add("env_steps", counts_.env_steps)
        .Add("episodes", counts_.episodes)
        .Add("controls", counts_.controls)
        .Add("commands", counts_.commands)
        .Add("missed_batches", gaps_.missed_batches())
        .Add("missed_env_steps", gaps_.missed_env_steps())
        .Add("bytes", bytes)
        .Add("seconds", seconds)
        .Add("path", flags_.out);
    line.Print();
    if (gaps_.missed_batches() > 0) {
      // The stream's own sequence numbers say what never reached the recorder: the recording is not the whole run.
      spdlog::warn("rqf-record: the recording lacks transition batches the actors sent: {}", gaps_.Describe());
    }
    if (writer_ == nullptr) return;
    spdlog::info("rqf-record: {} records, {:.2f} MB in {:.1f} s ({:.1f} records/s, {:.3f} MB/s) -> {}{}",
                 counts_.records(), double(bytes) / 1e6, seconds, double(counts_.records()) / seconds,
                 double(bytes) / 1e6 / seconds,
                 writer_->closed() ? writer_->path().string() : writer_->partial_path().string(),
                 writer_->closed() ? "" : " (not closed)");
  }

  const rqf::transport::ParticipantOptions& dds() const { return dds_; }

 private:
  rqf::Status OpenRecording(const std::string& run_id) {
    rqf::recording::RecordingHeader header;
    header.set_run_id(run_id);
    *header.mutable_config() = config_;
    header.set_config_hash(config_hash_);
    AddRecordedTopic<rqf::TransitionBatch>(*participant_, &header);
    AddRecordedTopic<rqf::EpisodeReport>(*participant_, &header);
    AddRecordedTopic<rqf::Control>(*participant_, &header);
    AddRecordedTopic<rqf::OperatorCommand>(*participant_, &header);
    started_ = Clock::now();
    header.set_start_unix_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                 std::chrono::system_clock::now().time_since_epoch())
                                 .count());
    rqf::RecordingWriterOptions options;
    options.overwrite = flags_.overwrite;
    options.flush_interval = milliseconds(flags_.flush_interval_ms);
    RQF_ASSIGN_OR_RETURN(writer_, rqf::RecordingWriter::Open(flags_.out, std::move(header), options));
    run_id_ = run_id;
    spdlog::info("rqf-record: recording run '{}' (config hash {}) into {}", run_id,
                 rqf::ConfigHashHex(config_hash_), writer_->partial_path().string());
    return rqf::Status::Ok();
  }

  int64_t SinceStartNs() const {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - started_).count();
  }

  // The recorded run's control state must carry the hash of the config the header holds.
  rqf::Status CheckConfigHash(const std::string& run_id, const rqf::Control& control) const {
    if (control.run_id() != run_id || control.config_hash() == config_hash_) return rqf::Status::Ok();
    return rqf::InvalidArgumentError(
        "run '" + run_id + "' publishes config hash " + rqf::ConfigHashHex(control.config_hash()) +
        " but the given config hashes to " + rqf::ConfigHashHex(config_hash_) +
        ": pass the run's own config (--run-dir of the run, or the same --config and --set)");
  }

  rqf::Status RecordControl(const rqf::Control& control, std::optional<Clock::time_point>* stop_seen_at) {
    RQF_RETURN_IF_ERROR(CheckConfigHash(run_id_, control));
    if (control.run_id() == run_id_ && control.stop() && !*stop_seen_at) *stop_seen_at = Clock::now();
    rqf::recording::Record record;
    record.set_receive_time_ns(SinceStartNs());
    *record.mutable_control() = rqf::ToRecording(control);
    ++counts_.controls;
    return writer_->Append(record);
  }

  // Takes and records what the four readers hold; true if anything was taken.
  rqf::StatusOr<bool> TakeAll(milliseconds wait, std::optional<Clock::time_point>* stop_seen_at) {
    bool any = false;
    if (transitions_->Take(64, wait, &batches_).ok()) {
      any = true;
      for (const rqf::TransitionBatch& batch : batches_) {
        rqf::recording::Record record;
        record.set_receive_time_ns(SinceStartNs());
        *record.mutable_transitions() = rqf::ToRecording(batch);
        ++counts_.transitions;
        counts_.env_steps += batch.num_steps();
        gaps_.Observe(batch.actor_id(), batch.sequence_number(), batch.env_steps_before(), batch.num_steps());
        RQF_RETURN_IF_ERROR(writer_->Append(record));
      }
    }
    if (episodes_->Take(64, milliseconds(0), &reports_).ok()) {
      any = true;
      for (const rqf::EpisodeReport& report : reports_) {
        rqf::recording::Record record;
        record.set_receive_time_ns(SinceStartNs());
        *record.mutable_episode() = rqf::ToRecording(report);
        ++counts_.episodes;
        RQF_RETURN_IF_ERROR(writer_->Append(record));
      }
    }
    if (control_->Take(16, milliseconds(0), &controls_).ok()) {
      any = true;
      for (const rqf::Control& control : controls_) RQF_RETURN_IF_ERROR(RecordControl(control, stop_seen_at));
    }
    if (commands_->Take(16, milliseconds(0), &operator_commands_).ok()) {
      any = true;
      for (const rqf::OperatorCommand& command : operator_commands_) {
        rqf::recording::Record record;
        record.set_receive_time_ns(SinceStartNs());
        *record.mutable_command() = rqf::ToRecording(command);
        ++counts_.commands;
        RQF_RETURN_IF_ERROR(writer_->Append(record));
      }
    }
    return any;
  }

  const Flags& flags_;
  const rqf::config::RunConfig config_;
  const uint64_t config_hash_;
  const rqf::transport::ParticipantOptions dds_;
  std::unique_ptr<rqf::transport::Participant> participant_;
  std::unique_ptr<rqf::transport::Reader<rqf::TransitionBatch>> transitions_;
  std::unique_ptr<rqf::transport::Reader<rqf::EpisodeReport>> episodes_;
  std::unique_ptr<rqf::transport::Reader<rqf::Control>> control_;
  std::unique_ptr<rqf::transport::Reader<rqf::OperatorCommand>> commands_;
  std::vector<rqf::TransitionBatch> batches_;
  std::vector<rqf::EpisodeReport> reports_;
  std::vector<rqf::Control> controls_;
  std::vector<rqf::OperatorCommand> operator_commands_;
  std::unique_ptr<rqf::RecordingWriter> writer_;
  std::string run_id_;
  Counts counts_;
  rqf::StreamGaps gaps_;  // transition batches the actors sent that never arrived, per actor
  Clock::time_point started_ = Clock::now();
};

rqf::Status RunRecord(const Flags& flags, const CLI::App& app) {
  rqf::ConfigFlags config_flags = flags.config;
  if (config_flags.config_path.empty()) {
    if (flags.run_dir.empty()) return rqf::InvalidArgumentError("--config or --run-dir is required");
    config_flags.config_path = (std::filesystem::path(flags.run_dir) / rqf::kResolvedConfigFileName).string();
  }
  RQF_ASSIGN_OR_RETURN(rqf::config::RunConfig config, rqf::LoadConfigFromFlags(config_flags));

  rqf::transport::ParticipantOptions dds =
      rqf::ParticipantOptionsFromConfig(config.transport(), "rqf-record");
  rqf::transport::OverrideFromGivenFlags(app, flags.dds, &dds);

  Recorder recorder(flags, std::move(config), dds);
  RQF_RETURN_IF_ERROR(recorder.Subscribe());
  rqf::JsonLine ready;
  ready.Add("event", "ready")
      .Add("domain_id", dds.domain_id)
      .Add("topic_prefix", dds.topic_prefix)
      .Add("out", flags.out)
      .Add("pid", int(getpid()));
  ready.Print();
  const rqf::Status status = recorder.Run();
  recorder.PrintFinalLine();
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rqf-record: records a run's transitions, episodes and control state into a file"};
  Flags flags;
  rqf::AddConfigFlags(app, &flags.config, /*config_required=*/false);
  rqf::transport::AddParticipantFlags(&app, &flags.dds);
  app.add_option("--run-dir", flags.run_dir,
                 "Run directory whose config.textproto to use (instead of --config)");
  app.add_option("--run-id", flags.run_id,
                 "Record this run id from the start (default: the first rqf/control sample's)");
  app.add_option("--out", flags.out, "Recording file to write (written as FILE.partial until closed)")
      ->required();
  app.add_flag("--overwrite", flags.overwrite, "Replace an existing recording");
  app.add_flag("--exit-on-stop", flags.exit_on_stop,
               "Finish once the run's control state says stop and the streams are quiet");
  app.add_option("--quiet-ms", flags.quiet_ms, "With --exit-on-stop: how long the streams must be quiet")
      ->check(CLI::Range(0, 600000))
      ->capture_default_str();
  app.add_option("--report-period-ms", flags.report_period_ms, "A size and rate log line this often")
      ->check(CLI::Range(100, 3600000))
      ->capture_default_str();
  app.add_option("--flush-interval-ms", flags.flush_interval_ms,
                 "Longest time a record waits in memory (what a crash can lose)")
      ->check(CLI::Range(0, 600000))
      ->capture_default_str();
  rqf::AddLogLevelFlag(app, &flags.log_level);
  if (const std::optional<int> exit_code = rqf::ParseCommandLine(app, argc, argv)) return *exit_code;
  rqf::SetUpProcessLogging("rqf-record", spdlog::level::from_str(flags.log_level));
  rqf::InstallStopSignalHandlers();

  const rqf::Status status = RunRecord(flags, app);
  return rqf::transport::FinishProcess("rqf-record", status);
}
