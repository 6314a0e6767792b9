// ActorProcess: the DDS shell of rqf-actor around one ActorWorker (actor/actor_worker.h).
//
//   rqf/control --(control thread)--> ActorWorker::OfferControl
//   rqf/params  --(params thread)---> ActorWorker::OfferWeights
//   acting thread (Run): ActorWorker::Run -> DdsActorSink -> rqf/transitions, rqf/episodes
//   monitor thread: heartbeats on rqf/status (state, env steps/s, samples/s, newest version) and a
//   progress log line every log_period
//
// Joining a run: the process waits for the learner's first control state (at most options.wait_for_learner;
// then heard_no_learner(), and rqf-actor starts over with a new process object and participant) and takes the run id and
// config hash from it (or only the run given by `run_id`). A learner whose config hash differs from
// this actor's config is a config error (kInvalidArgument, exit 2: start the actor with the run's config),
// not something to act on.
//
// A learner that goes away: the actor keeps its last weights and control state and acts on them while
// its insert credit lasts; nothing is sent while no learner reader is matched (a sample written to nobody
// would be lost), and a write that the dead learner's reader still blocks (until its DDS lease ends) is
// refused and retried. A learner that comes back (another DDS participant on control or params, e.g.
// rqf-learner --resume) is announced to the worker with OnNewLearner before its first sample is offered.
//
// Thread safety: Run() once, from one thread; RequestStop() from any thread.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "actor/actor_worker.h"
#include "common/status.h"
#include "common/transport/heartbeat.h"
#include "common/transport/participant.h"
#include "common/transport/reader.h"
#include "common/transport/writer.h"
#include "idl/config.pb.h"

namespace rqf {

struct ActorProcessOptions {
  ActorRole role = ActorRole::kTrain;
  // Train: the actor id (0 .. num_train_actors - 1 get credit from the start). Eval: the eval index;
  // the actor id is num_train_actors + index (the in-process mode numbers them the same way).
  int index = 0;
  // Only this run's learner is joined; empty = the first learner heard.
  std::string run_id;
  // Give up (kFailedPrecondition) if no learner's control state arrives within this; 0 = wait forever.
  std::chrono::milliseconds wait_for_learner{0};
  // How long one write may block before the sample is refused and retried (back-pressure).
  std::chrono::milliseconds write_timeout{100};
  std::chrono::milliseconds heartbeat_period{500};
  std::chrono::milliseconds log_period{5000};
};

// What the process did, for the final JSON line and for tests.
struct ActorProcessSummary {
  std::string run_id;
  uint32_t actor_id = 0;
  ActorWorkerStats worker;
  int64_t learners_seen = 0;      // learner processes heard (1 unless the learner restarted)
  int64_t writes_refused = 0;     // samples refused for want of a matched reader or by a full history
  int64_t foreign_samples = 0;    // control or params of another run on the same topics, ignored
  // Weights latency: from the learner's write of a Params (its DDS source timestamp) to its arrival in
  // this actor's inbox, in milliseconds, over the Params accepted after the first (which is usually older
  // than the actor: the topic keeps the newest for late joiners). Same host: one clock.
  int64_t weights_latency_samples = 0;
  double weights_latency_ms_p50 = 0;
  double weights_latency_ms_p99 = 0;
  double weights_latency_ms_max = 0;
  // The longest time between two accepted Params (arrival to arrival) from the second on, in milliseconds: how
  // long this actor went without new weights once training publishes (the first version comes at the
  // learner's start, the second after its warm-up). 0 until three have arrived.
  double weights_gap_ms_max = 0;
  bool stopped_by_request = false;  // a signal, not the learner's stop
};

class ActorProcess {
 public:
  // Joins the DDS domain and creates the readers and writers. `config` is resolved and validated.
  // Errors: kInvalidArgument for bad options, kNotFound for a missing DDS profile, kInternal for other
  // DDS failures.
  static StatusOr<std::unique_ptr<ActorProcess>> Create(const config::RunConfig& config,
                                                        const transport::ParticipantOptions& participant,
                                                        const ActorProcessOptions& options);
  ~ActorProcess();
  ActorProcess(const ActorProcess&) = delete;
  ActorProcess& operator=(const ActorProcess&) = delete;

  // Waits for the learner, then acts until the control state says stop or RequestStop() is called.
  // `on_joined` (may be empty) is called once the run is known, with its id.
  Status Run(const std::function<void(const std::string& run_id, uint32_t actor_id)>& on_joined = {});
  // True iff Run() returned because no learner's control state arrived within options.wait_for_learner.
  bool heard_no_learner() const { return heard_no_learner_; }
  void RequestStop();

  ActorProcessSummary Summary() const;
  uint32_t actor_id() const { return actor_id_; }

 private:
  class Sink;

  ActorProcess(const config::RunConfig& config, const ActorProcessOptions& options);

  // Returns the first acceptable control state, or an error / nullopt when stopped first.
  StatusOr<std::optional<Control>> WaitForLearner();
  void ControlLoop();
  void ParamsLoop();
  void MonitorLoop();
  // Called with learner_mu_ held: the writer `writer_id` belongs to the learner we follow, or to a new one.
  void NoteLearnerLocked(const std::string& writer_id);
  // Called with learner_mu_ held: true (and counted) if `run_id` is not the run followed.
  bool IsForeignLocked(const std::string& run_id);

  const config::RunConfig config_;
  const ActorProcessOptions options_;
  const uint32_t actor_id_;
  const uint64_t config_hash_;

  std::unique_ptr<transport::Participant> participant_;
  std::unique_ptr<transport::Reader<Control>> control_reader_;
  std::unique_ptr<transport::Reader<Params>> params_reader_;
  std::unique_ptr<transport::Writer<TransitionBatch>> transitions_;
  std::unique_ptr<transport::Writer<EpisodeReport>> episodes_;
  std::unique_ptr<HeartbeatWriter> status_writer_;
  std::unique_ptr<Sink> sink_;
  std::unique_ptr<ActorWorker> worker_;

  bool heard_no_learner_ = false;
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> threads_stop_{false};
  std::thread control_thread_, params_thread_, monitor_thread_;

  // The learner followed: the DDS participant (GUID prefix) of its writers. Offers happen with the
  // mutex held, so that OnNewLearner always precedes the new learner's first sample.
  mutable std::mutex learner_mu_;
  std::string learner_participant_;
  int64_t learners_seen_ = 0;
  int64_t foreign_samples_ = 0;  // control or params of another run, ignored
  std::vector<double> weights_latency_ms_;  // one per accepted Params but the first (thousands at most)
  int64_t params_taken_ = 0;
  std::chrono::steady_clock::time_point last_params_at_;  // arrival of the last accepted Params
  double weights_gap_ms_max_ = 0;
  std::string run_id_;
  std::atomic<bool> stopped_by_request_{false};
};

}  // namespace rqf
