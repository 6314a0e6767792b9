#include "tools/train/in_process_run.h"

#include <memory>
#include <thread>

#include <spdlog/spdlog.h>

#include "actor/ant_model.h"
#include "common/config/config_loader.h"
#include "learner/run_identity.h"

namespace rqf {
namespace {

// The in-process sink: hands each item to the engine on the worker's own thread and counts the outcome.
class InProcessSink : public ActorSink {
 public:
  explicit InProcessSink(LearnerEngine* engine) : engine_(engine) {}

  bool Send(const TransitionBatch& batch) override {
    const int64_t steps = batch.num_steps();
    batches_sent_.fetch_add(1, std::memory_order_relaxed);
    steps_sent_.fetch_add(steps, std::memory_order_relaxed);
    if (engine_->Ingest(batch)) {
      batches_rejected_.fetch_add(1, std::memory_order_relaxed);
      steps_rejected_.fetch_add(steps, std::memory_order_relaxed);
    } else {
      batches_accepted_.fetch_add(1, std::memory_order_relaxed);
      steps_accepted_.fetch_add(steps, std::memory_order_relaxed);
    }
    return true;
  }
  bool Send(const EpisodeReport& report) override {
    episodes_sent_.fetch_add(1, std::memory_order_relaxed);
    if (engine_->OnEpisode(report)) episodes_accepted_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }

  void AddTo(InProcessTraffic* t) const {
    t->batches_sent += batches_sent_.load();
    t->steps_sent += steps_sent_.load();
    t->batches_accepted += batches_accepted_.load();
    t->steps_accepted += steps_accepted_.load();
    t->batches_rejected += batches_rejected_.load();
    t->steps_rejected += steps_rejected_.load();
    t->episodes_sent += episodes_sent_.load();
    t->episodes_accepted += episodes_accepted_.load();
  }

 private:
  LearnerEngine* engine_;
  std::atomic<int64_t> batches_sent_{0}, steps_sent_{0}, batches_accepted_{0}, steps_accepted_{0};
  std::atomic<int64_t> batches_rejected_{0}, steps_rejected_{0}, episodes_sent_{0}, episodes_accepted_{0};
};

// Joins the worker threads on every way out of RunInProcess.
struct WorkerThreads {
  std::atomic<bool> cancel{false};
  std::vector<std::unique_ptr<ActorWorker>>* workers = nullptr;
  std::vector<std::thread> threads;
  ~WorkerThreads() { Join(); }
  void Join() {
    cancel.store(true);
    for (auto& w : *workers) w->RequestWake();
    for (std::thread& t : threads) {
      if (t.joinable()) t.join();
    }
    threads.clear();
  }
};

}  // namespace

StatusOr<InProcessResult> RunInProcess(const config::RunConfig& config, const InProcessOptions& options,
                                       const std::atomic<bool>* cancel) {
  const auto started = std::chrono::steady_clock::now();
  InProcessResult result;
  // A new run never goes over another (learner/run_identity.h: the same rule as rqf-launch's and rqf-learner's).
  RQF_ASSIGN_OR_RETURN(result.run_dir, NewRunDirectory(RunDirectory(config), options.run_dir));
  if (options.run_dir.empty() && result.run_dir != RunDirectory(config)) {
    spdlog::info("rqf-train: {} holds an earlier run; this one goes to {}", RunDirectory(config).string(),
                 result.run_dir.string());
  }
  RQF_RETURN_IF_ERROR(WriteResolvedConfig(config, result.run_dir));

  LearnerEngineOptions engine_options;
  engine_options.run_id = options.run_id.empty() ? config.run().name() : options.run_id;
  engine_options.run_dir = result.run_dir;
  engine_options.update_threads = options.update_threads;
  auto created = LearnerEngine::Create(config, engine_options);
  if (!created.ok()) return created.status();
  std::unique_ptr<LearnerEngine> engine = std::move(created).value();
  // A run directory names its run, as rqf-learner's do (rqf-report reads it).
  RQF_RETURN_IF_ERROR(WriteRunId(result.run_dir, engine_options.run_id));

  InProcessSink sink(engine.get());
  std::shared_ptr<const AntModel> model;
  try {
    model = AntModel::Load(config.env().asset_dir());
  } catch (const std::exception& e) {
    return InvalidArgumentError(std::string("the Ant model: ") + e.what());
  }
  const int num_train = config.actors().num_train_actors();
  const int num_eval = config.actors().num_eval_actors();
  std::vector<std::unique_ptr<ActorWorker>> workers;
  for (int i = 0; i < num_train + num_eval; ++i) {
    ActorWorkerOptions w;
    w.role = i < num_train ? ActorRole::kTrain : ActorRole::kEval;
    w.actor_id = uint32_t(i);  // eval actors follow the train actors' ids
    w.eval_index = i < num_train ? 0 : i - num_train;
    w.run_id = engine->run_id();
    w.config_hash = engine->config_hash();
    w.model = model;
    auto worker = ActorWorker::Create(config, w, &sink);
    if (!worker.ok()) return worker.status();
    workers.push_back(std::move(worker).value());
  }
  spdlog::info("in-process run '{}': {} train actors and {} eval actors with {} envs each, run dir {}",
               engine->run_id(), num_train, num_eval, config.actors().envs_per_actor(),
               result.run_dir.string());

  auto offer_control = [&](const Control& control) {
    if (options.on_control) options.on_control(control);
    for (auto& w : workers) {
      if (Status s = w->OfferControl(control); !s.ok()) spdlog::error("in-process: {}", s.ToString());
    }
  };
  auto offer_weights = [&](const Params& params) {
    for (auto& w : workers) {
      if (Status s = w->OfferWeights(params); !s.ok()) spdlog::error("in-process: {}", s.ToString());
    }
  };
  if (auto params = engine->MaybeWeights()) offer_weights(*params);
  Control control = engine->ControlState();
  offer_control(control);

  WorkerThreads threads;
  threads.workers = &workers;
  for (auto& w : workers) {
    ActorWorker* worker = w.get();
    threads.threads.emplace_back([worker, &threads] { worker->Run(threads.cancel); });
  }

  Status failure;
  auto last_control = std::chrono::steady_clock::now();
  auto last_progress = last_control;
  while (!control.stop()) {
    if (cancel != nullptr && cancel->load()) {
      spdlog::warn("in-process: cancelled");
      break;
    }
    const auto now = std::chrono::steady_clock::now();
    if (options.time_limit.count() > 0 && now - started > options.time_limit) {
      failure = FailedPreconditionError("the run did not finish within " +
                                        std::to_string(options.time_limit.count()) + " s");
      break;
    }
    const int64_t ran = engine->RunPendingUpdates(16);
    if (ran == 0) engine->WaitForPendingUpdate(std::chrono::milliseconds(1));
    if (auto params = engine->MaybeWeights()) offer_weights(*params);
    if (auto again = engine->TakeRepublication()) {  // an evaluation round's older pinned version
      control = engine->ControlState();  // the round that pins it first: a worker takes it only for that round
      offer_control(control);
      for (size_t i = size_t(num_train); i < workers.size(); ++i) {
        if (Status s = workers[i]->OfferWeights(*again); !s.ok()) spdlog::error("in-process: {}", s.ToString());
      }
    }
    const auto after = std::chrono::steady_clock::now();
    if (engine->ReissueStalledEvalRound(after)) {
      control = engine->ControlState();
      offer_control(control);
    }
    if (ran > 0 || after - last_control >= options.control_every) {
      control = engine->ControlState();
      offer_control(control);
      last_control = after;
    }
    if (Status s = engine->MaybeCheckpoint(); !s.ok()) {
      failure = s;
      break;
    }
    if (options.on_progress && after - last_progress >= options.progress_every) {
      last_progress = after;
      InProcessProgress p;
      p.learner = engine->Stats();
      p.seconds = std::chrono::duration<double>(after - started).count();
      p.env_steps_per_second = p.seconds > 0 ? double(p.learner.env_steps) / p.seconds : 0;
      p.updates_per_second = p.seconds > 0 ? double(p.learner.updates) / p.seconds : 0;
      const int64_t total = config.total_training_episodes();
      if (p.learner.global_episodes > 0) {
        p.eta_seconds = p.seconds * double(total - std::min(total, p.learner.global_episodes)) /
                        double(p.learner.global_episodes);
      }
      options.on_progress(p);
    }
  }
  threads.Join();

  if (auto checkpoint = engine->WriteCheckpoint(); checkpoint.ok()) {
    result.last_checkpoint = checkpoint.value();
  } else if (failure.ok()) {
    failure = checkpoint.status();
  }
  if (Status s = engine->FlushMetrics(); !s.ok() && failure.ok()) failure = s;
  if (!failure.ok()) return failure;

  result.learner = engine->Stats();
  sink.AddTo(&result.traffic);
  for (int i = 0; i < int(workers.size()); ++i) {
    (i < num_train ? result.train_actors : result.eval_actors).push_back(workers[i]->stats());
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  spdlog::info("in-process run '{}' {} after {:.1f} s: {} episodes, {} env steps, {} updates",
               engine->run_id(), result.learner.done ? "finished" : "stopped", result.seconds,
               result.learner.global_episodes, result.learner.env_steps, result.learner.updates);
  return result;
}

}  // namespace rqf
