#include "learner/learner_process.h"

#include <unistd.h>

#include <string_view>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/atomic_file.h"
#include "common/transport/status_conversion.h"

namespace rqf {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

// How long a peer may stay silent on rqf/status and still count as live in the progress line.
constexpr auto kPeerLiveWindow = std::chrono::seconds(3);

const char* KindName(int kind) {
  switch (ProcessKind(kind)) {
    case ProcessKind::kLearner:
      return "learner";
    case ProcessKind::kTrainActor:
      return "train actor";
    case ProcessKind::kEvalActor:
      return "eval actor";
    case ProcessKind::kLauncher:
      return "launcher";
    case ProcessKind::kRecorder:
      return "recorder";
  }
  return "unknown process";
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

StatusOr<std::unique_ptr<LearnerProcess>> LearnerProcess::Create(
    LearnerEngine* engine, const transport::ParticipantOptions& participant_options,
    const LearnerProcessOptions& options) {
  if (engine == nullptr) return InvalidArgumentError("LearnerProcess needs an engine");
  std::unique_ptr<LearnerProcess> process(new LearnerProcess(engine, options));
  process->host_ = HostName();
  process->lockstep_ = engine->config().learner().lockstep();
  RQF_RETURN_IF_ERROR(
      transport::ToStatus(transport::Participant::Create(participant_options, &process->participant_),
                          "creating the DDS participant"));
  const transport::Participant& p = *process->participant_;
  RQF_RETURN_IF_ERROR(
      transport::ToStatus(transport::Reader<TransitionBatch>::Create(p, &process->transitions_),
                          "creating the transitions reader"));
  RQF_RETURN_IF_ERROR(transport::ToStatus(transport::Reader<EpisodeReport>::Create(p, &process->episodes_),
                                          "creating the episodes reader"));
  RQF_RETURN_IF_ERROR(transport::ToStatus(HeartbeatReader::Create(p, &process->status_reader_),
                                          "creating the status reader"));
  RQF_RETURN_IF_ERROR(transport::ToStatus(transport::Writer<Params>::Create(p, &process->params_),
                                          "creating the params writer"));
  RQF_RETURN_IF_ERROR(transport::ToStatus(transport::Writer<Control>::Create(p, &process->control_),
                                          "creating the control writer"));
  RQF_RETURN_IF_ERROR(transport::ToStatus(HeartbeatWriter::Create(p, &process->status_writer_),
                                          "creating the status writer"));
  RQF_RETURN_IF_ERROR(transport::ToStatus(transport::Reader<OperatorCommand>::Create(p, &process->commands_),
                                          "creating the command reader"));
  RQF_RETURN_IF_ERROR(transport::ToStatus(transport::Writer<CommandReply>::Create(p, &process->replies_),
                                          "creating the command reply writer"));
  spdlog::info(
      "learner: joined DDS domain {} with profile '{}', topics {}{{transitions,episodes,status,params,"
      "control,command,command_reply}}",
      p.domain_id(), p.profile(), p.topic_prefix());
  return process;
}

LearnerProcess::~LearnerProcess() { StopReaders(); }

// The reader loops end once readers_stop_ is set and the DDS reader holds nothing more (or after
// shutdown_timeout of draining, against a writer that never stops): what the actors wrote before they saw the
// final control state is still taken and counted, not left in the reader's queue.
bool LearnerProcess::ReaderDone(bool queue_empty, std::optional<Clock::time_point>* drain_deadline) const {
  if (!readers_stop_.load()) return false;
  if (!*drain_deadline) *drain_deadline = Clock::now() + options_.shutdown_timeout;
  return queue_empty || Clock::now() >= **drain_deadline;
}

void LearnerProcess::TransitionsLoop() {
  std::vector<TransitionBatch> batches;
  std::optional<Clock::time_point> drain_deadline;
  for (;;) {
    const bool stopping = readers_stop_.load();
    const bool took =
        transitions_->Take(size_t(options_.max_batches_per_take), milliseconds(stopping ? 0 : 50), &batches).ok();
    const bool empty = !took || batches.empty();
    if (ReaderDone(empty, &drain_deadline)) return;
    if (empty) continue;
    for (const TransitionBatch& batch : batches) {
      const int64_t taken = taken_batches_++;
      if (options_.test_drop_every_nth_batch > 0 &&
          taken % options_.test_drop_every_nth_batch == options_.test_drop_every_nth_batch - 1) {
        continue;  // the test hook: as if lost on the wire
      }
      // Rejections are counted and logged (throttled) by the engine.
      (void)engine_->Ingest(batch);
      if (batches_received_.fetch_add(1) == 0) first_batch_ = Clock::now();
      // Lockstep: a version after every batch that completes publish_every_updates updates, as the offline
      // replay takes them, so that the versions (and the eval rounds that pin them) depend on the data alone,
      // not on when the main loop gets round to publishing.
      if (lockstep_) {
        if (std::optional<Params> params = engine_->MaybeWeights()) WriteWeights(*params);
      }
    }
  }
}

void LearnerProcess::EpisodesLoop() {
  std::vector<EpisodeReport> reports;
  std::optional<Clock::time_point> drain_deadline;
  for (;;) {
    const bool stopping = readers_stop_.load();
    const bool empty = !episodes_->Take(256, milliseconds(stopping ? 0 : 50), &reports).ok() || reports.empty();
    if (ReaderDone(empty, &drain_deadline)) return;
    if (empty) continue;
    for (const EpisodeReport& report : reports) {
      episodes_received_.fetch_add(1);
      if (!engine_->OnEpisode(report)) episodes_rejected_.fetch_add(1);
    }
  }
}

void LearnerProcess::StatusLoop() {
  std::vector<Heartbeat> heartbeats;
  while (!readers_stop_.load()) {
    if (!status_reader_->Take(64, milliseconds(100), &heartbeats).ok()) continue;
    const auto now = Clock::now();
    for (const Heartbeat& h : heartbeats) {
      if (h.run_id != engine_->run_id()) continue;  // another run's process on the same topics
      if (h.process_kind == uint8_t(ProcessKind::kLearner)) continue;  // our own heartbeat
      heartbeats_received_.fetch_add(1);
      if (h.process_kind == uint8_t(ProcessKind::kTrainActor)) (void)engine_->OnActorSentCount(h.id, h.env_steps_sent, now);
      if (h.process_kind == uint8_t(ProcessKind::kEvalActor)) engine_->OnEvalActorVersion(h.id, h.last_version_seen, now);
      std::lock_guard<std::mutex> lock(peers_mu_);
      auto [it, inserted] = peers_.try_emplace({h.process_kind, h.id});
      if (inserted) {
        spdlog::info("learner: {} {} joined (host {}, pid {})", KindName(h.process_kind), h.id, h.host,
                     h.pid);
      } else if (it->second.pid != h.pid) {
        spdlog::info("learner: {} {} restarted (pid {} -> {})", KindName(h.process_kind), h.id,
                     it->second.pid, h.pid);
      } else if (now - it->second.last_heard > kPeerLiveWindow) {
        spdlog::info("learner: {} {} is back after {:.1f} s of silence", KindName(h.process_kind), h.id,
                     Seconds(now - it->second.last_heard));
      }
      it->second.pid = h.pid;
      it->second.last_heard = now;
    }
  }
}

void LearnerProcess::StopReaders() {
  readers_stop_.store(true);
  for (std::thread* t : {&transitions_thread_, &episodes_thread_, &status_thread_}) {
    if (t->joinable()) t->join();
  }
}

void LearnerProcess::MaybePublishWeights() {
  const auto now = Clock::now();
  if (weights_in_flight_) {
    if (params_->WaitForAcknowledgments(milliseconds(0)).ok()) {
      weights_in_flight_ = false;
    } else if (now - weights_written_at_ < options_.weights_ack_timeout) {
      return;  // keep training; the next version is taken once this one has arrived
    } else {
      ++weights_ack_timeouts_;
      spdlog::debug(
          "learner: weights not acknowledged by every reader after {} ms; publishing the next anyway",
          options_.weights_ack_timeout.count());
      weights_in_flight_ = false;
    }
  }
  std::optional<Params> params = engine_->TakeRepublication();  // an evaluation round's older pinned version
  // The round that pins it goes out first: an eval actor takes an older version only for the round in force.
  if (params) PublishControl(engine_->ControlState());
  if (!params) params = engine_->MaybeWeights();
  if (!params) return;
  if (WriteWeights(*params)) {
    weights_in_flight_ = true;
    weights_written_at_ = now;
  }
}

bool LearnerProcess::WriteWeights(const Params& params) {
  // KEEP_LAST: never blocks.
  const transport::TransportStatus status = params_->Write(params, milliseconds(100));
  if (!status.ok()) {
    spdlog::error("learner: publishing weights version {}: {}", params.version(), status.ToString());
    return false;
  }
  spdlog::debug("learner: published weights version {} (after {} updates)", params.version(),
                params.update_count());
  return true;
}

void LearnerProcess::PublishControl(Control control) {
  const transport::TransportStatus status = control_->Write(control, milliseconds(100));
  if (!status.ok()) {
    spdlog::error("learner: publishing the control state: {}", status.ToString());
    return;
  }
  ++control_published_;
  last_control_ = std::move(control);
  control_sent_ = true;
  control_sent_at_ = Clock::now();
}

void LearnerProcess::MaybePublishControl(Clock::time_point now) {
  const bool period_due = !control_sent_ || now - control_sent_at_ >= options_.control_period;
  const bool may_send_change = now - control_sent_at_ >= options_.control_min_interval;
  if (!period_due && !may_send_change) return;
  Control control = engine_->ControlState();
  if (period_due || !(control == last_control_)) PublishControl(std::move(control));
}

void LearnerProcess::PollCommands() {
  std::vector<OperatorCommand> commands;
  if (!commands_->Take(16, milliseconds(0), &commands).ok()) return;
  for (const OperatorCommand& command : commands) {
    ++commands_received_;
    const CommandReply reply = engine_->ApplyCommand(command);
    // KEEP_LAST: never blocks. A lost reply is not lost for good: rqf-ctl repeats the command, and the repeat gets
    // the first reply again.
    if (const transport::TransportStatus status = replies_->Write(reply, milliseconds(100)); !status.ok()) {
      spdlog::error("learner: replying to command {}: {}", command.command_id(), status.ToString());
    }
    if (command.kind() == kCommandStop && reply.result() == kReplyApplied) RequestStop();
  }
}

void LearnerProcess::PublishHeartbeat(ProcessState state) {
  const LearnerStats stats = engine_->Stats();
  const auto now = Clock::now();
  Heartbeat h;
  h.run_id = engine_->run_id();
  h.process_kind = uint8_t(ProcessKind::kLearner);
  h.id = 0;
  h.host = host_;
  h.pid = int32_t(getpid());
  h.state = uint8_t(state);
  const double dt = Seconds(now - last_heartbeat_);
  // Rates over the last heartbeat period (what a progress line wants), not since the start.
  h.updates_per_s = dt > 0 ? double(stats.updates - heartbeat_updates_) / dt : 0.0;
  heartbeat_updates_ = stats.updates;
  h.samples_per_s = dt > 0 ? double(stats.env_steps - heartbeat_env_steps_) / dt : 0.0;
  h.env_steps_per_s = h.samples_per_s;  // the learner's env steps are those it inserts
  h.last_version_seen = stats.weights_version;
  h.timestamp_ns = RealtimeNowNs();
  // An operator's pause holds the run: a launcher that sees no progress then knows why.
  if (state == ProcessState::kRunning && stats.operator_paused) h.state = uint8_t(ProcessState::kPaused);
  heartbeat_env_steps_ = stats.env_steps;
  last_heartbeat_ = now;
  (void)status_writer_->Write(h);  // best effort
}

void LearnerProcess::LogProgress(const char* what) {
  const LearnerStats stats = engine_->Stats();
  const auto now = Clock::now();
  // Rates over the last log period; the final line's over the whole of this process's run (what rqf-launch's
  // last progress line shows too, over the launch's time), and say which.
  const bool final = std::string_view(what) == "final";
  const double dt = Seconds(now - (final ? started_ : last_log_));
  const double updates_per_s = dt > 0 ? double(stats.updates - (final ? started_updates_ : log_updates_)) / dt : 0.0;
  const double steps_per_s = dt > 0 ? double(stats.env_steps - (final ? started_env_steps_ : log_env_steps_)) / dt : 0.0;
  const std::string per = final ? fmt::format("/s over {:.1f} s", dt) : "/s";
  int live_actors = 0;
  {
    std::lock_guard<std::mutex> lock(peers_mu_);
    for (const auto& [key, peer] : peers_) {
      const bool actor =
          key.first == int(ProcessKind::kTrainActor) || key.first == int(ProcessKind::kEvalActor);
      if (actor && now - peer.last_heard <= kPeerLiveWindow) ++live_actors;
    }
  }
  std::string rejects;
  for (const auto& [reason, count] : stats.rejected_by_reason) {
    if (count == 0) continue;
    rejects += rejects.empty() ? " (" : ", ";
    rejects += reason + " " + std::to_string(count);
  }
  if (!rejects.empty()) rejects += ")";
  const std::string waiting = stats.waiting_for_actors ? fmt::format(", waiting for train actors ({} joined)",
                                                                     stats.train_actors_joined)
                                                       : "";
  std::string lost;
  if (stats.env_steps_lost > 0) {
    lost = fmt::format(", lost env steps {} (", stats.env_steps_lost);
    for (const auto& [id, count] : stats.env_steps_lost_by_actor) {
      lost += fmt::format("{}actor {} {}", lost.back() == '(' ? "" : ", ", id, count);
    }
    lost += ")";
  }
  spdlog::info(
      "learner: {}: {} updates ({:.1f}{}), {} env steps ({:.0f}{}), replay {}, episodes {}/{}, phase {}, "
      "epsilon {:.3f}, weights v{}, eval rounds {} + {} final tests (eval.csv rows), rejected batches {}{}{}, "
      "rejected episodes {}, live actors {}{}",
      what, stats.updates, updates_per_s, per, stats.env_steps, steps_per_s, per, stats.replay_size,
      stats.global_episodes, engine_->config().total_training_episodes(), stats.phase, stats.epsilon,
      stats.weights_version, stats.eval_rounds_done, stats.final_tests_done, stats.rejected_total, rejects,
      lost, episodes_rejected_.load(), live_actors, waiting);
  log_updates_ = stats.updates;
  log_env_steps_ = stats.env_steps;
  last_log_ = now;
}

Status LearnerProcess::Run() {
  const auto start = Clock::now();
  started_ = start;
  last_heartbeat_ = last_log_ = start;
  const LearnerStats initial = engine_->Stats();
  log_updates_ = started_updates_ = initial.updates;
  log_env_steps_ = heartbeat_env_steps_ = started_env_steps_ = initial.env_steps;
  heartbeat_updates_ = initial.updates;
  PublishHeartbeat(ProcessState::kStarting);
  readers_stop_.store(false);
  // Lockstep: the first version (the start's weights, or the restored ones) before any batch, from this thread;
  // the later ones come from the transitions thread.
  if (lockstep_) {
    if (std::optional<Params> params = engine_->MaybeWeights()) WriteWeights(*params);
  }
  transitions_thread_ = std::thread(&LearnerProcess::TransitionsLoop, this);
  episodes_thread_ = std::thread(&LearnerProcess::EpisodesLoop, this);
  status_thread_ = std::thread(&LearnerProcess::StatusLoop, this);

  Clock::time_point last_checkpoint_error{};
  bool checkpoint_disk_full = false;
  while (!stop_requested_.load() && !engine_->done() && !engine_->disk_full() && !checkpoint_disk_full) {
    if (engine_->WaitForPendingUpdate(milliseconds(5))) {
      engine_->RunPendingUpdates(options_.max_updates_per_iteration);
    }
    if (!lockstep_) {
      MaybePublishWeights();
    } else if (std::optional<Params> again = engine_->TakeRepublication()) {
      PublishControl(engine_->ControlState());  // the round that pins it first, as above
      WriteWeights(*again);                     // lockstep: the transitions thread publishes the new versions
    }
    const auto now = Clock::now();
    engine_->ReissueStalledEvalRound(now);
    PollCommands();
    MaybePublishControl(now);
    if (now - last_heartbeat_ >= options_.heartbeat_period) PublishHeartbeat(ProcessState::kRunning);
    if (Status status = engine_->MaybeCheckpoint(); !status.ok()) {
      checkpoint_disk_full = IsDiskFull(status);
      if (checkpoint_disk_full || now - last_checkpoint_error >= std::chrono::seconds(10)) {
        spdlog::error("learner: checkpoint failed{}: {}", checkpoint_disk_full ? "" : " (the run goes on)",
                      status.ToString());
        last_checkpoint_error = now;
      }
    }
    if (now - last_log_ >= options_.log_period) LogProgress("progress");
  }
  disk_full_ = engine_->disk_full() || checkpoint_disk_full;
  stopped_by_request_ = !engine_->done() && !disk_full_;
  ended_ = Clock::now();
  if (disk_full_) {
    // No retry cures it, and what is on disk is whole: the newest checkpoint, and rows that a resume cuts back to it.
    spdlog::critical(
        "learner: the disk holding {} is full: the learner stops now. Free space, then resume the run (rqf-launch "
        "--resume --run-dir {}): it goes on from its newest checkpoint, the rows written after it are dropped and "
        "redone",
        engine_->run_dir().string(), engine_->run_dir().string());
  } else {
    spdlog::info("learner: {}; stopping", stopped_by_request_ ? "stop requested" : "the run is complete");
  }

  // Tell every process to finish, and give the message a bounded time to arrive.
  Control final_control = engine_->ControlState();
  final_control.stop(true);
  PublishControl(std::move(final_control));
  PublishHeartbeat(ProcessState::kStopping);
  if (!control_->WaitForAcknowledgments(options_.shutdown_timeout).ok()) {
    spdlog::warn("learner: the final control state was not acknowledged by every reader within {} ms",
                 options_.shutdown_timeout.count());
  }
  StopReaders();

  Status result;
  if (disk_full_) {
    (void)engine_->FlushMetrics();  // what still fits
    LogProgress("final");
    return IoError("the disk holding " + engine_->run_dir().string() + " is full (" +
                   std::to_string(FreeBytes(engine_->run_dir())) + " bytes free): stopped without a final checkpoint");
  }
  StatusOr<std::filesystem::path> checkpoint = engine_->WriteCheckpoint();
  if (checkpoint.ok()) {
    spdlog::info("learner: final checkpoint {}", checkpoint->string());
  } else {
    spdlog::error("learner: final checkpoint failed: {}", checkpoint.status().ToString());
    result = checkpoint.status();
  }
  if (Status status = engine_->FlushMetrics(); !status.ok()) {
    spdlog::error("learner: flushing metrics failed: {}", status.ToString());
    if (result.ok()) result = status;
  }
  // A full disk found at the very end: the final line says so, so that the launcher does not restart the learner
  // into the same failure (the failed write's temporary file is gone, so the free space alone may not show it).
  if (IsDiskFull(result)) {
    disk_full_ = true;
    stopped_by_request_ = false;
  }
  LogProgress("final");
  spdlog::info("learner: ran {:.1f} s; {} batches and {} episode reports received, {} weights ack timeouts",
               Seconds(Clock::now() - start), batches_received_.load(), episodes_received_.load(),
               weights_ack_timeouts_);
  return result;
}

LearnerProcessSummary LearnerProcess::Summary() const {
  LearnerProcessSummary summary;
  summary.stats = engine_->Stats();
  summary.batches_received = batches_received_.load();
  summary.episodes_received = episodes_received_.load();
  summary.episodes_rejected = episodes_rejected_.load();
  summary.heartbeats_received = heartbeats_received_.load();
  summary.weights_ack_timeouts = weights_ack_timeouts_;
  summary.control_published = control_published_;
  summary.commands_received = commands_received_;
  if (batches_received_.load() > 0 && ended_ > first_batch_) {
    summary.first_batch_s = Seconds(first_batch_ - started_);
    summary.streaming_s = Seconds(ended_ - first_batch_);
  }
  summary.stopped_by_request = stopped_by_request_;
  summary.disk_full = disk_full_;
  return summary;
}

}  // namespace rqf
