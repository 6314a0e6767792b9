// ActorWorker: one actor's logic (role train or eval, K environments), free of any transport. The DDS
// process rqf-actor and the in-process mode (tools/train/in_process_run.h) both drive it the same way:
// they offer it the learner's weights (rqf::Params) and control state (rqf::Control) as they arrive, call
// Tick() (or Run()) on the acting thread, and receive its output through an ActorSink.
//
// Data flow per Tick (train): inbox (latest Control, new Params) -> outbox flushed to the sink (a refused
// item stays first in line: back-pressure) -> insert credit checked -> envs that need it are reset (the
// malfunctions in force applied first) -> ActingPolicy::Act over all K envs at once (epsilon-greedy with
// the control's epsilon, plus N(0, sigma) on the greedy action) -> AntEnv::Step of each env the credit
// allows -> per-env TransitionBatch of actors.steps_per_batch steps and, at episode ends, EpisodeReports
// -> outbox.
// Eval: when the control's eval request carries a round id this worker has not run, it plays its share of
// the round's episodes greedily with the pinned weights version (waiting for that version if it has not
// arrived), and reports each with its x-y trajectory; the round's episodes are split over the eval workers
// by eval_index (the first episodes % num_eval_workers workers play one more).
//
// Documented moments:
//   - weights: the newest version offered is used from the next Tick on (train); an eval round uses its
//     pinned version from its first to its last episode. Versions must increase; an older or equal version,
//     another run id, or other shapes are rejected (counted) and change nothing -- except, for an eval worker,
//     an older version that the newest control's round pins: the learner publishes a round's version again
//     for an eval actor that never held it (restarted, or joined later), and the round waits for it.
//   - malfunctions: a change in the control's malfunctions takes effect for episodes that START after the
//     worker has seen it; an episode in progress finishes under the malfunctions it started with. (The
//     learner switches at an episode boundary of its global count, so this is the matching rule.)
//   - epsilon: the latest control's epsilon, from the next step on.
//   - insert credit (train, control.rate_limited): the worker never records more env steps than its
//     cumulative env_steps_allowed; when it has none left it sends its partial batches (so that the
//     learner can run the updates that grant more) and pauses. Without a control state it does not act.
//   - stop: once the control says stop, Tick sends nothing more and returns kStopped.
//   - a new learner (OnNewLearner: the shell saw weights or control from another learner process, e.g.
//     one resumed from a checkpoint after a crash): weights versions start over (the new learner's may
//     be lower than the newest held), a train worker acts with its last weights until the new learner's
//     arrive, an eval worker drops its weights and forgets the rounds it ran (the new learner issues
//     them again); the worker's count of sent env steps is set to the new learner's count of received
//     ones (InsertCredit.env_steps_received + env_steps_lost) at its first control state, since steps sent
//     after the learner's checkpoint are lost to it.
//   - lost samples: each batch carries env_steps_before (the credit's count of env steps sent before it) and
//     the shell's heartbeat the count sent, so that the learner can count steps lost on the way as spent
//     credit (learner/actor_ledger.h) instead of waiting for them forever.
// A step on which MuJoCo diverged produces no transition and ends its episode (reported, truncated).
//
// Seeds: env k of actor a is seeded from Rng(run.seed).Derive(1000 + a) and k (VectorEnv's base + k rule);
// the exploration stream is Rng(run.seed).Derive(2000 + a). Same config and actor id, same episodes.
//
// Thread safety: OfferWeights, OfferControl, stats() and RequestWake() may be called from any thread;
// Tick and Run from one acting thread only.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "actor/acting_policy.h"
#include "actor/actor_episode.h"
#include "actor/actor_sink.h"
#include "actor/ant_env.h"
#include "actor/ant_layout.h"
#include "actor/malfunction.h"
#include "common/rng.h"
#include "common/status.h"
#include "idl/config.pb.h"
#include "idl/control.h"
#include "idl/params.h"
#include "idl/transition_batch.h"

namespace rqf {

// Declared only: actor/ant_env.h (which vector_env.h includes) must stay out of this header, see
// actor/actor_sink.h.
class AntModel;
class VectorEnv;
struct StepResult;

enum class ActorRole { kTrain, kEval };

struct ActorWorkerOptions {
  ActorRole role = ActorRole::kTrain;
  uint32_t actor_id = 0;     // train actors 0 .. num_train_actors - 1 get insert credit from the learner
  std::string run_id;        // required; Params and Control of another run are rejected
  uint64_t config_hash = 0;  // ConfigHash of the resolved config; a Control with another one is rejected
  // Eval role: this worker's index among the config's actors.num_eval_actors eval workers.
  int eval_index = 0;
  // Shared read-only Ant model; null = AntModel::Load(config.env.asset_dir).
  std::shared_ptr<const AntModel> model;
  // Eval role: weights versions kept, so that a round's pinned version can still be used after newer
  // weights arrived.
  int weights_history = 16;

  std::string Validate() const;  // empty if valid, else a message naming the field
};

enum class TickOutcome {
  kStepped,                  // at least one env stepped
  kWaitingForWeights,        // no weights (or no control state) yet
  kNoCredit,                 // train: insert credit used up
  kIdle,                     // eval: no round to run (or this worker's share is done)
  kWaitingForPinnedVersion,  // eval: the round's pinned version has not arrived
  kBackPressure,             // the sink refused; nothing stepped
  kStopped,                  // the control state said stop
};
const char* TickOutcomeName(TickOutcome outcome);

struct ActorWorkerStats {
  int64_t env_steps = 0;   // transitions recorded (diverged steps excluded)
  int64_t steps_sent = 0;  // env steps in batches the sink accepted
  // Train: the same, by the insert credit's count (rebased to the learner's env_steps_received + env_steps_lost
  // when a new learner is met): each batch's env_steps_before, and the heartbeat's env_steps_sent.
  uint64_t credit_steps_sent = 0;
  int64_t batches_sent = 0;
  int64_t episodes_reported = 0;  // reports the sink accepted
  int64_t episodes_finished = 0;
  int64_t diverged_steps = 0;
  int64_t back_pressure_refusals = 0;
  int64_t credit_pauses = 0;    // ticks that found no credit
  int64_t weights_applied = 0;  // Params accepted
  int64_t weights_rejected = 0;
  int64_t controls_rejected = 0;
  int64_t learners_seen = 0;     // OnNewLearner calls
  int64_t eval_rounds_run = 0;      // rounds whose share this worker finished
  // Rounds that pinned a version older than those held, and waited for the learner to publish it again.
  int64_t eval_rounds_waited_for_older_version = 0;
  int64_t pinned_versions_received_again = 0;  // older versions taken because the round in force pins them
  uint64_t weights_version = 0;     // newest version held
  uint64_t acting_version = 0;      // version the policy acts with now
};

class ActorWorker {
 public:
  // REQUIRES: `config` resolved and validated. Errors: options invalid, the network/maximizer of the config
  // invalid, the Ant model not loadable. `sink` must outlive the worker.
  static StatusOr<std::unique_ptr<ActorWorker>> Create(const config::RunConfig& config,
                                                       ActorWorkerOptions options, ActorSink* sink);
  ~ActorWorker();

  // Checks `params` (run id, increasing version, one entry per agent with the config's layer sizes and
  // parameter count) and queues it for the acting thread. A rejected Params is counted and changes nothing.
  Status OfferWeights(const Params& params);
  // Checks `control` (run id, config hash, epsilon in [0, 1], malfunction modes and agents) and makes it the
  // latest control state. A rejected Control is counted and changes nothing.
  Status OfferControl(const Control& control);

  // One unit of work (see the header comment); never blocks.
  TickOutcome Tick();
  // Ticks until the control says stop or `cancel` is set. When a Tick cannot act for want of weights, control,
  // credit or an eval round, it sleeps until OfferWeights, OfferControl, OnNewLearner or RequestWake wakes it
  // (`idle_wait` is only the safety net: a train actor waits for credit most of a run, and a wake-up every few
  // ms would take a core from the learner for nothing). A sink that refused an item (back-pressure) is retried
  // after `retry_wait`, since nothing notifies its recovery.
  void Run(const std::atomic<bool>& cancel,
           std::chrono::microseconds idle_wait = std::chrono::milliseconds(50),
           std::chrono::microseconds retry_wait = std::chrono::microseconds(2000));
  // Wakes a Run that waits (e.g. to notice `cancel`).
  void RequestWake();
  // The learner process changed (see "a new learner" above). Call before offering its first sample.
  void OnNewLearner();

  ActorWorkerStats stats() const;
  const ActorWorkerOptions& options() const { return options_; }
  int num_envs() const { return num_envs_; }
  // The malfunction env k applies to `agent` now. REQUIRES: called from the acting thread (tests).
  MalfunctionSpec env_malfunction(int k, int agent) const;

 private:
  // One env's state between Ticks.
  struct EnvSlot {
    bool in_episode = false;
    uint64_t eval_round = 0;  // eval: the round this episode belongs to
    bool malfunction_in_force = false;
    double episode_return = 0;
    int length = 0;
    bool flipped = false;
    double stable = 0, forward = 0, control_cost = 0, flip_penalty = 0;  // reward terms summed
    std::vector<float> trajectory_xy;                                    // (length x 2), eval only
    TransitionBatch batch;  // train: the batch being filled (num_steps so far)
  };
  using OutItem = std::variant<TransitionBatch, ActorEpisode>;

  ActorWorker(const config::RunConfig& config, ActorWorkerOptions options, ActorSink* sink,
              std::unique_ptr<VectorEnv> envs, std::unique_ptr<ActingPolicy> policy, Rng rng);

  void TakeInbox();
  bool FlushOutbox();
  TickOutcome TickTrain();
  TickOutcome TickEval();
  // Starts env k's next episode under the malfunctions in force.
  void BeginEpisode(int k);
  // Acts for all envs, then steps those with step[k] set; returns how many stepped.
  int StepEnvs(const std::vector<bool>& step, bool greedy, uint64_t version);
  void RecordTransition(int k, const StepResult& result, const JointObservation& s, uint64_t version);
  void FinishEpisode(int k, uint64_t version);
  void QueueBatch(int k);
  bool UsePolicyVersion(uint64_t version);  // sets the policy to `version` if held; false if not held
  void ResetBatch(EnvSlot& slot) const;

  const config::RunConfig config_;
  const ActorWorkerOptions options_;
  ActorSink* const sink_;
  const int steps_per_batch_;
  const double gaussian_sigma_;
  const int num_envs_;
  std::unique_ptr<VectorEnv> envs_;
  std::unique_ptr<ActingPolicy> policy_;
  Rng rng_;  // exploration and random search

  // Inbox, written by any thread. Guarded by inbox_mu_.
  mutable std::mutex inbox_mu_;
  std::condition_variable inbox_cv_;
  std::optional<Control> pending_control_;
  std::vector<Params> pending_weights_;
  uint64_t offered_version_ = 0;  // newest version accepted into the inbox
  uint64_t requested_pinned_version_ = 0;  // eval: the pinned version of the newest control's round, or 0
  bool wake_ = false;
  bool new_learner_ = false;  // OnNewLearner since the last TakeInbox
  ActorWorkerStats shared_stats_;  // a copy of stats_ published for stats()

  // The acting thread's state.
  std::optional<Control> control_;
  std::array<MalfunctionSpec, kNumAgents> malfunctions_{};  // in force per the latest control
  std::map<uint64_t, Params> weights_;                      // by version (train: only the newest)
  std::vector<EnvSlot> slots_;
  std::deque<OutItem> outbox_;
  uint64_t next_sequence_ = 0;
  // Train: env steps counted against the insert credit (recorded ones; rebased on a new learner). Equals
  // stats_.credit_steps_sent plus the steps recorded and not sent yet (partial batches, the outbox).
  uint64_t credit_used_ = 0;
  bool rebase_credit_ = false;     // at the next control state (a new learner's)
  bool replace_weights_ = false;   // the next weights replace those held (a new learner's)
  // Eval: the round being run and this worker's share of it.
  uint64_t eval_round_ = 0;
  int eval_quota_ = 0;
  int eval_started_ = 0;
  bool eval_round_finished_ = false;
  uint64_t eval_waited_round_ = 0;  // the last round that waited for an older version (logged once)
  bool stopped_ = false;
  ActorWorkerStats stats_;
  Matrix<float> observations_;  // (obs_dim x num_agents K), column k * num_agents + j
  Matrix<float> actions_;       // (action_dim x num_agents K), same layout
};

// The environment of a run config (reward weights, episode length, frame skip, reset noise) with `seed`: what
// every actor steps, and what tools that act outside a run (rqf-detect-eval) must step too.
AntEnvConfig AntEnvConfigFromRunConfig(const config::RunConfig& config, uint64_t seed);

}  // namespace rqf
