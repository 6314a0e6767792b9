#include "actor/actor_process.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

#include <spdlog/spdlog.h>

#include "common/config/config_hash.h"
#include "common/transport/status_conversion.h"
#include "idl/control.h"
#include "idl/episode_report.h"
#include "idl/params.h"
#include "idl/transition_batch.h"

namespace rqf {
namespace {

using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

// A DDS GUID is 16 bytes: a 12-byte participant prefix and a 4-byte entity id. SampleMeta::writer_id is
// its hex, so its first 24 characters name the writer's participant, the same for the learner's control
// and params writers.
std::string ParticipantOf(const std::string& writer_id) { return writer_id.substr(0, 24); }

constexpr size_t kMaxLatencySamples = 1 << 20;

// The q-quantile (0..1) of `values` by the nearest rank; 0 for none.
double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  const size_t rank = size_t(std::ceil(q * double(values.size())));
  const size_t index = rank == 0 ? 0 : rank - 1;
  std::nth_element(values.begin(), values.begin() + long(index), values.end());
  return values[index];
}

double PerSecond(int64_t count, Clock::duration elapsed) {
  const double seconds = std::chrono::duration<double>(elapsed).count();
  return seconds > 0 ? double(count) / seconds : 0;
}

}  // namespace

// The actor's output into DDS. A sample is refused (the worker keeps it first in line and offers it again)
// while no learner reader is matched, or when a write blocks longer than the write timeout.
class ActorProcess::Sink : public ActorSink {
 public:
  Sink(transport::Writer<TransitionBatch>* transitions, transport::Writer<EpisodeReport>* episodes,
       milliseconds timeout)
      : transitions_(transitions), episodes_(episodes), timeout_(timeout) {}

  bool Send(const TransitionBatch& batch) override { return Write(*transitions_, batch); }
  bool Send(const EpisodeReport& report) override { return Write(*episodes_, report); }
  int64_t refused() const { return refused_.load(); }

 private:
  template <typename T>
  bool Write(transport::Writer<T>& writer, const T& sample) {
    if (writer.MatchedReaders() == 0 || !writer.Write(sample, timeout_).ok()) {
      refused_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    return true;
  }

  transport::Writer<TransitionBatch>* const transitions_;
  transport::Writer<EpisodeReport>* const episodes_;
  const milliseconds timeout_;
  std::atomic<int64_t> refused_{0};
};

ActorProcess::ActorProcess(const config::RunConfig& config, const ActorProcessOptions& options)
    : config_(config),
      options_(options),
      actor_id_(options.role == ActorRole::kTrain
                    ? uint32_t(options.index)
                    : uint32_t(config.actors().num_train_actors() + options.index)),
      config_hash_(ConfigHash(config)) {}

ActorProcess::~ActorProcess() {
  threads_stop_.store(true);
  for (std::thread* t : {&control_thread_, &params_thread_, &monitor_thread_}) {
    if (t->joinable()) t->join();
  }
}

StatusOr<std::unique_ptr<ActorProcess>> ActorProcess::Create(const config::RunConfig& config,
                                                             const transport::ParticipantOptions& participant,
                                                             const ActorProcessOptions& options) {
  const int limit = options.role == ActorRole::kTrain ? config.actors().num_train_actors()
                                                      : config.actors().num_eval_actors();
  if (options.index < 0 || options.index >= limit) {
    return InvalidArgumentError("--index " + std::to_string(options.index) + " is not in [0, " +
                                std::to_string(limit) + ") (actors.num_" +
                                (options.role == ActorRole::kTrain ? "train" : "eval") +
                                "_actors of the config)");
  }
  std::unique_ptr<ActorProcess> process(new ActorProcess(config, options));
  using transport::ToStatus;
  RQF_RETURN_IF_ERROR(ToStatus(transport::Participant::Create(participant, &process->participant_),
                               "joining DDS domain " + std::to_string(participant.domain_id)));
  const transport::Participant& p = *process->participant_;
  RQF_RETURN_IF_ERROR(
      ToStatus(transport::Reader<Control>::Create(p, &process->control_reader_), "creating the control reader"));
  RQF_RETURN_IF_ERROR(
      ToStatus(transport::Reader<Params>::Create(p, &process->params_reader_), "creating the params reader"));
  RQF_RETURN_IF_ERROR(ToStatus(transport::Writer<TransitionBatch>::Create(p, &process->transitions_),
                               "creating the transitions writer"));
  RQF_RETURN_IF_ERROR(ToStatus(transport::Writer<EpisodeReport>::Create(p, &process->episodes_),
                               "creating the episodes writer"));
  RQF_RETURN_IF_ERROR(
      ToStatus(HeartbeatWriter::Create(p, &process->status_writer_), "creating the status writer"));
  process->sink_ = std::make_unique<Sink>(process->transitions_.get(), process->episodes_.get(),
                                          options.write_timeout);
  return process;
}

void ActorProcess::RequestStop() {
  stop_requested_.store(true);
  std::lock_guard<std::mutex> lock(learner_mu_);
  if (worker_) worker_->RequestWake();
}

StatusOr<std::optional<Control>> ActorProcess::WaitForLearner() {
  const auto started = Clock::now();
  auto last_note = started;
  std::vector<Control> controls;
  std::vector<transport::SampleMeta> metas;
  while (!stop_requested_.load()) {
    const auto now = Clock::now();
    if (options_.wait_for_learner.count() > 0 && now - started > options_.wait_for_learner) {
      heard_no_learner_ = true;
      return FailedPreconditionError("no learner's control state on " + control_reader_->topic_name() +
                                     " within " + std::to_string(options_.wait_for_learner.count()) + " ms");
    }
    if (now - last_note > std::chrono::seconds(10)) {
      spdlog::info("rqf-actor {}: waiting for a learner on {}", actor_id_, control_reader_->topic_name());
      last_note = now;
    }
    if (!control_reader_->Take(16, milliseconds(100), &controls, &metas).ok()) continue;
    for (size_t i = controls.size(); i-- > 0;) {
      const Control& control = controls[i];
      if (!options_.run_id.empty() && control.run_id() != options_.run_id) continue;
      if (control.config_hash() != config_hash_) {
        return InvalidArgumentError(
            "the learner of run '" + control.run_id() + "' has config hash " +
            ConfigHashHex(control.config_hash()) + ", this actor's config has " + ConfigHashHex(config_hash_) +
            ": start the actor with the run's config (<run dir>/config.textproto) and the same --set overrides");
      }
      learner_participant_ = ParticipantOf(metas[i].writer_id);
      learners_seen_ = 1;
      return std::optional<Control>(control);
    }
  }
  return std::optional<Control>();
}

void ActorProcess::NoteLearnerLocked(const std::string& writer_id) {
  const std::string participant = ParticipantOf(writer_id);
  if (participant == learner_participant_) return;
  ++learners_seen_;
  spdlog::warn("rqf-actor {}: a new learner (DDS participant {}, before {}); following it", actor_id_,
               participant, learner_participant_);
  learner_participant_ = participant;
  worker_->OnNewLearner();
}

bool ActorProcess::IsForeignLocked(const std::string& run_id) {
  if (run_id == run_id_) return false;
  // A second run on this domain and prefix: not this actor's learner, whatever it says.
  if (foreign_samples_++ == 0) {
    spdlog::warn("rqf-actor {}: ignoring samples of run '{}' (this actor follows run '{}')", actor_id_, run_id,
                 run_id_);
  }
  return true;
}

void ActorProcess::ControlLoop() {
  std::vector<Control> controls;
  std::vector<transport::SampleMeta> metas;
  while (!threads_stop_.load()) {
    if (!control_reader_->Take(16, milliseconds(50), &controls, &metas).ok()) continue;
    std::lock_guard<std::mutex> lock(learner_mu_);
    for (size_t i = 0; i < controls.size(); ++i) {
      if (IsForeignLocked(controls[i].run_id())) continue;
      NoteLearnerLocked(metas[i].writer_id);
      (void)worker_->OfferControl(controls[i]);
    }
  }
}

void ActorProcess::ParamsLoop() {
  std::vector<Params> params;
  std::vector<transport::SampleMeta> metas;
  while (!threads_stop_.load()) {
    if (!params_reader_->Take(4, milliseconds(50), &params, &metas).ok()) continue;
    std::lock_guard<std::mutex> lock(learner_mu_);
    for (size_t i = 0; i < params.size(); ++i) {
      if (IsForeignLocked(params[i].run_id())) continue;
      NoteLearnerLocked(metas[i].writer_id);
      const bool accepted = worker_->OfferWeights(params[i]).ok();
      if (accepted) {
        const auto now = Clock::now();
        // From the second version on: the first comes at the learner's start, the second after its warm-up,
        // and that wait is the schedule's, not the network's.
        if (params_taken_ > 1) {
          weights_gap_ms_max_ =
              std::max(weights_gap_ms_max_, std::chrono::duration<double, std::milli>(now - last_params_at_).count());
        }
        last_params_at_ = now;
      }
      // The first Params an actor takes was usually written before it joined (the topic keeps the newest
      // for late joiners): its age is not a delivery latency.
      if (accepted && params_taken_++ > 0 && metas[i].source_timestamp_ns > 0 &&
          weights_latency_ms_.size() < kMaxLatencySamples) {
        weights_latency_ms_.push_back(double(RealtimeNowNs() - metas[i].source_timestamp_ns) * 1e-6);
      }
    }
  }
}

void ActorProcess::MonitorLoop() {
  const auto started = Clock::now();
  auto last_beat = started, last_log = started;
  ActorWorkerStats at_beat, at_log;
  const std::string host = HostName();
  while (!threads_stop_.load()) {
    std::this_thread::sleep_for(milliseconds(20));
    const auto now = Clock::now();
    if (now - last_beat < options_.heartbeat_period) continue;
    const ActorWorkerStats s = worker_->stats();
    Heartbeat beat;
    beat.run_id = run_id_;
    beat.process_kind = uint8_t(options_.role == ActorRole::kTrain ? ProcessKind::kTrainActor
                                                                    : ProcessKind::kEvalActor);
    beat.id = actor_id_;
    beat.host = host;
    beat.pid = int32_t(getpid());
    if (s.weights_version == 0) {
      beat.state = uint8_t(ProcessState::kWaitingForWeights);
    } else if (s.credit_pauses > at_beat.credit_pauses && s.env_steps == at_beat.env_steps) {
      beat.state = uint8_t(ProcessState::kThrottled);
    } else {
      beat.state = uint8_t(ProcessState::kRunning);
    }
    beat.env_steps_per_s = PerSecond(s.env_steps - at_beat.env_steps, now - last_beat);
    beat.samples_per_s = PerSecond(s.steps_sent - at_beat.steps_sent, now - last_beat);
    beat.last_version_seen = s.weights_version;
    beat.timestamp_ns = RealtimeNowNs();
    beat.env_steps_sent = s.credit_steps_sent;  // the learner counts what of it never arrived as lost
    (void)status_writer_->Write(beat);
    at_beat = s;
    last_beat = now;
    if (now - last_log >= options_.log_period) {
      spdlog::info(
          "rqf-actor {}: {:.0f} env steps/s, {} env steps, {} episodes, weights v{} (acting v{}), {} credit "
          "pauses, {} refused writes",
          actor_id_, PerSecond(s.env_steps - at_log.env_steps, now - last_log), s.env_steps,
          s.episodes_finished, s.weights_version, s.acting_version, s.credit_pauses - at_log.credit_pauses,
          sink_->refused());
      at_log = s;
      last_log = now;
    }
  }
}

Status ActorProcess::Run(const std::function<void(const std::string&, uint32_t)>& on_joined) {
  spdlog::info("rqf-actor {}: {} actor with {} envs, waiting for the learner on {}", actor_id_,
               options_.role == ActorRole::kTrain ? "train" : "eval", config_.actors().envs_per_actor(),
               control_reader_->topic_name());
  RQF_ASSIGN_OR_RETURN(const std::optional<Control> first, WaitForLearner());
  if (!first) {
    stopped_by_request_.store(true);
    return Status::Ok();
  }
  run_id_ = first->run_id();

  ActorWorkerOptions worker_options;
  worker_options.role = options_.role;
  worker_options.actor_id = actor_id_;
  worker_options.eval_index = options_.role == ActorRole::kEval ? options_.index : 0;
  worker_options.run_id = run_id_;
  worker_options.config_hash = config_hash_;
  RQF_ASSIGN_OR_RETURN(std::unique_ptr<ActorWorker> worker,
                       ActorWorker::Create(config_, worker_options, sink_.get()));
  (void)worker->OfferControl(*first);
  {
    std::lock_guard<std::mutex> lock(learner_mu_);
    worker_ = std::move(worker);
  }
  if (stop_requested_.load()) {
    stopped_by_request_.store(true);
    return Status::Ok();
  }
  spdlog::info("rqf-actor {}: joined run '{}' (phase {}, global episode {})", actor_id_, run_id_,
               int(first->phase()), first->global_episodes());
  if (on_joined) on_joined(run_id_, actor_id_);

  control_thread_ = std::thread([this] { ControlLoop(); });
  params_thread_ = std::thread([this] { ParamsLoop(); });
  monitor_thread_ = std::thread([this] { MonitorLoop(); });
  worker_->Run(stop_requested_);
  stopped_by_request_.store(stop_requested_.load());

  // A last heartbeat that says so, then the threads.
  Heartbeat beat;
  beat.run_id = run_id_;
  beat.process_kind =
      uint8_t(options_.role == ActorRole::kTrain ? ProcessKind::kTrainActor : ProcessKind::kEvalActor);
  beat.id = actor_id_;
  beat.host = HostName();
  beat.pid = int32_t(getpid());
  beat.state = uint8_t(ProcessState::kStopping);
  beat.last_version_seen = worker_->stats().weights_version;
  beat.timestamp_ns = RealtimeNowNs();
  (void)status_writer_->Write(beat);
  threads_stop_.store(true);
  for (std::thread* t : {&control_thread_, &params_thread_, &monitor_thread_}) {
    if (t->joinable()) t->join();
  }
  const ActorWorkerStats s = worker_->stats();
  spdlog::info("rqf-actor {}: {} after {} env steps, {} episodes, {} batches sent", actor_id_,
               stopped_by_request_.load() ? "stopped" : "the run is over", s.env_steps, s.episodes_finished,
               s.batches_sent);
  return Status::Ok();
}

ActorProcessSummary ActorProcess::Summary() const {
  std::lock_guard<std::mutex> lock(learner_mu_);
  ActorProcessSummary summary;
  summary.run_id = run_id_;
  summary.actor_id = actor_id_;
  if (worker_) summary.worker = worker_->stats();
  summary.learners_seen = learners_seen_;
  summary.foreign_samples = foreign_samples_;
  summary.weights_latency_samples = int64_t(weights_latency_ms_.size());
  summary.weights_latency_ms_p50 = Quantile(weights_latency_ms_, 0.50);
  summary.weights_latency_ms_p99 = Quantile(weights_latency_ms_, 0.99);
  summary.weights_latency_ms_max = Quantile(weights_latency_ms_, 1.0);
  summary.weights_gap_ms_max = weights_gap_ms_max_;
  summary.writes_refused = sink_->refused();
  summary.stopped_by_request = stopped_by_request_.load();
  return summary;
}

}  // namespace rqf
