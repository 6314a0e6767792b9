// LearnerProcess: the DDS shell of rqf-learner around a LearnerEngine. It subscribes to the actors'
// topics and feeds the engine, and publishes what the engine produces:
//
//   rqf/transitions --(reader thread)--> LearnerEngine::Ingest
//   rqf/episodes    --(reader thread)--> LearnerEngine::OnEpisode
//   rqf/status      --(reader thread)--> actors seen (for the log); train actors' counts of env steps sent
//                   --> LearnerEngine::OnActorSentCount (lost samples spend their credit)
//   rqf/command     --(main loop)--> LearnerEngine::ApplyCommand --> rqf/command_reply (rqf-ctl; a stop command
//                   ends the run as RequestStop does)
//   main loop: RunPendingUpdates; MaybeWeights -> rqf/params (one in flight at a time: the next is taken
//   only once the previous is acknowledged, or after weights_ack_timeout so that a slow actor cannot
//   stall the learner); ControlState -> rqf/control (when it changed, and every control_period);
//   heartbeats on rqf/status; MaybeCheckpoint; a progress log line every log_period.
//   end (engine done or a stop request): the final control state with stop = true, the reader threads
//   drained of what DDS already holds and stopped, a checkpoint, metrics flushed.
//
// Thread safety: Run() once, from one thread; RequestStop() from any thread (not from a signal handler:
// main polls a signal flag and forwards it).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "common/status.h"
#include "common/transport/participant.h"
#include "common/transport/reader.h"
#include "common/transport/writer.h"
#include "common/transport/heartbeat.h"
#include "learner/learner_engine.h"

namespace rqf {

struct LearnerProcessOptions {
  // The control state goes out at least this often (and at once when it changes, see below).
  std::chrono::milliseconds control_period{50};
  // A changed control state waits at most this long, so that a credit that moves with every update
  // does not become a sample per update.
  std::chrono::milliseconds control_min_interval{5};
  std::chrono::milliseconds heartbeat_period{500};
  std::chrono::milliseconds log_period{5000};
  // How long a published Params may stay unacknowledged by some reader before the next is written
  // anyway.
  std::chrono::milliseconds weights_ack_timeout{250};
  // Bound of every wait at the end (final control acknowledged, reader threads).
  std::chrono::milliseconds shutdown_timeout{2000};
  // Updates run per main-loop iteration before the loop looks at weights and control again.
  int64_t max_updates_per_iteration = 16;
  // Transition batches taken per Take().
  int max_batches_per_take = 64;
  // Test hook (rqf-learner --test-drop-every-nth-batch): every n-th transition batch taken from DDS is dropped
  // unseen, as a sample lost on the wire would be; 0 = none. The run must complete all the same.
  int64_t test_drop_every_nth_batch = 0;
};

// What the process did, for the final log line and for tests.
struct LearnerProcessSummary {
  LearnerStats stats;
  int64_t batches_received = 0;      // transition samples taken from DDS (accepted + rejected)
  int64_t episodes_received = 0;     // episode reports taken
  int64_t episodes_rejected = 0;     // of them rejected or stale
  int64_t heartbeats_received = 0;   // of this run
  int64_t weights_ack_timeouts = 0;  // Params written before the previous one was acknowledged
  int64_t control_published = 0;
  int64_t commands_received = 0;  // operator commands taken (applied, repeated or rejected)
  // From the start of Run() to the first transition batch (discovery, authentication, the actors' start), and
  // from it to the end of training, s; 0 when no batch came. env_steps / streaming_s is the steady rate.
  double first_batch_s = 0, streaming_s = 0;
  bool stopped_by_request = false;  // a signal, not the end of the run
  bool disk_full = false;           // stopped because a write found the disk full (exit 1)
};

class LearnerProcess {
 public:
  // Joins the DDS domain with `participant_options` and creates the readers and writers. `engine` must
  // outlive the process. Errors: kInvalidArgument for bad options (domain, prefix, profile name),
  // kNotFound for a missing profile file, kInternal for other DDS failures.
  static StatusOr<std::unique_ptr<LearnerProcess>> Create(
      LearnerEngine* engine, const transport::ParticipantOptions& participant_options,
      const LearnerProcessOptions& options);
  ~LearnerProcess();
  LearnerProcess(const LearnerProcess&) = delete;
  LearnerProcess& operator=(const LearnerProcess&) = delete;

  // Runs until the engine is done or RequestStop() was called, then shuts down as described above.
  // Returns the first checkpoint or metrics error of the end (the run itself goes on through transient
  // errors, which are logged).
  Status Run();
  void RequestStop() { stop_requested_.store(true); }

  LearnerProcessSummary Summary() const;
  // The DDS participant as it joined (domain, prefix, the profile actually used).
  const transport::Participant& participant() const { return *participant_; }

 private:
  LearnerProcess(LearnerEngine* engine, const LearnerProcessOptions& options)
      : engine_(engine), options_(options) {}

  // True when a reader loop should end: stopping, and its queue is empty or the drain's deadline passed.
  bool ReaderDone(bool queue_empty, std::optional<std::chrono::steady_clock::time_point>* drain_deadline) const;
  void TransitionsLoop();
  void EpisodesLoop();
  void StatusLoop();
  void MaybePublishWeights();
  // Writes one version on rqf/params; false (logged) when the write fails.
  bool WriteWeights(const Params& params);
  void PublishControl(Control control);
  void MaybePublishControl(std::chrono::steady_clock::time_point now);
  void PublishHeartbeat(ProcessState state);
  void LogProgress(const char* what);
  // Takes the operators' commands that arrived, applies each and replies to it.
  void PollCommands();
  void StopReaders();

  LearnerEngine* const engine_;
  const LearnerProcessOptions options_;

  std::unique_ptr<transport::Participant> participant_;
  std::unique_ptr<transport::Reader<TransitionBatch>> transitions_;
  std::unique_ptr<transport::Reader<EpisodeReport>> episodes_;
  std::unique_ptr<HeartbeatReader> status_reader_;
  std::unique_ptr<transport::Writer<Params>> params_;
  std::unique_ptr<transport::Writer<Control>> control_;
  std::unique_ptr<HeartbeatWriter> status_writer_;
  std::unique_ptr<transport::Reader<OperatorCommand>> commands_;
  std::unique_ptr<transport::Writer<CommandReply>> replies_;

  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> readers_stop_{false};
  std::thread transitions_thread_, episodes_thread_, status_thread_;

  int64_t taken_batches_ = 0;  // the transitions thread's, for the test hook
  std::atomic<int64_t> batches_received_{0}, episodes_received_{0}, episodes_rejected_{0},
      heartbeats_received_{0};
  int64_t weights_ack_timeouts_ = 0;
  int64_t control_published_ = 0;
  int64_t commands_received_ = 0;
  bool stopped_by_request_ = false;
  bool disk_full_ = false;
  std::chrono::steady_clock::time_point started_{}, ended_{};
  std::chrono::steady_clock::time_point first_batch_{};  // written once by the transitions thread, read after it has joined

  // Main-loop state.
  bool weights_in_flight_ = false;
  bool lockstep_ = false;  // learner.lockstep: weights are published by the transitions thread
  std::chrono::steady_clock::time_point weights_written_at_;
  Control last_control_;
  bool control_sent_ = false;
  std::chrono::steady_clock::time_point control_sent_at_;
  std::chrono::steady_clock::time_point last_heartbeat_, last_log_;
  int64_t log_updates_ = 0, log_env_steps_ = 0, heartbeat_env_steps_ = 0, heartbeat_updates_ = 0;
  int64_t started_updates_ = 0, started_env_steps_ = 0;  // at Run's start (the final log line's rates)

  // Processes of this run heard on rqf/status: (process kind, id) -> (pid, when last heard), for the
  // join / restart log lines and the count of live actors.
  struct Peer {
    int32_t pid = 0;
    std::chrono::steady_clock::time_point last_heard;
  };
  mutable std::mutex peers_mu_;
  std::map<std::pair<int, uint32_t>, Peer> peers_;
  std::string host_;
};

}  // namespace rqf
