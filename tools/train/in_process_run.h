// RunInProcess: a whole run -- the LearnerEngine and N train + M eval ActorWorkers -- as threads of one
// process, with no transport in between. The same engine and workers make up the DDS processes
// (rqf-learner, rqf-actor); only the wiring differs (as Acme's builder wires one agent either way).
//
// Wiring:
//   worker thread i: ActorWorker::Run -> InProcessSink -> LearnerEngine::Ingest / OnEpisode (both thread
//     safe by the engine's contract, so no extra lock; the sink never refuses: no back-pressure here).
//   learner thread (the caller's): RunPendingUpdates -> MaybeWeights -> OfferWeights to every worker;
//     ControlState -> OfferControl to every worker at least every `control_every` (and right after each
//     batch of updates, which is when the insert credit grows); MaybeCheckpoint; progress callback.
//   end: when the control state says stop, the last control is offered to all (they stop), the threads are
//     joined, a final checkpoint is written and the metrics are flushed.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "actor/actor_worker.h"
#include "common/status.h"
#include "idl/config.pb.h"
#include "learner/learner_engine.h"

namespace rqf {

struct InProcessProgress {
  LearnerStats learner;
  double seconds = 0;               // since the run started
  double env_steps_per_second = 0;  // inserted env steps, since the run started
  double updates_per_second = 0;
  double eta_seconds = -1;  // by training episodes; -1 until the first episode
};

struct InProcessOptions {
  // The run id carried by every sample; empty = the config's run.name.
  std::string run_id;
  // Where train.csv, eval.csv, learner.csv and checkpoints/ go; empty = RunDirectory(config).
  std::filesystem::path run_dir;
  // Threads of the learner's update (the learner thread included).
  int update_threads = 1;
  // Longest time between two control states offered to the workers.
  std::chrono::milliseconds control_every{2};
  // The run fails with kFailedPrecondition if it has not stopped after this long; 0 = no limit.
  std::chrono::seconds time_limit{0};
  std::chrono::milliseconds progress_every{1000};
  std::function<void(const InProcessProgress&)> on_progress;  // called from the learner thread
  // Called with every control state offered to the workers, from the learner thread (tests, recorders).
  std::function<void(const Control&)> on_control;
};

// What the sink saw, summed over all workers.
struct InProcessTraffic {
  int64_t batches_sent = 0;
  int64_t steps_sent = 0;
  int64_t batches_accepted = 0;
  int64_t steps_accepted = 0;
  int64_t batches_rejected = 0;
  int64_t steps_rejected = 0;
  int64_t episodes_sent = 0;
  int64_t episodes_accepted = 0;  // OnEpisode returned true
};

struct InProcessResult {
  LearnerStats learner;
  InProcessTraffic traffic;
  std::vector<ActorWorkerStats> train_actors;  // by actor id
  std::vector<ActorWorkerStats> eval_actors;   // by eval index
  std::filesystem::path run_dir;
  std::filesystem::path last_checkpoint;
  double seconds = 0;
};

// Runs `config` (resolved and validated) to the end, or until `cancel` is set (then it returns what it had,
// with a final checkpoint, and learner.done false). Errors: the engine or a worker cannot be created
// (kInvalidArgument), files cannot be written (kIoError), the time limit passed (kFailedPrecondition).
StatusOr<InProcessResult> RunInProcess(const config::RunConfig& config, const InProcessOptions& options,
                                       const std::atomic<bool>* cancel = nullptr);

}  // namespace rqf
