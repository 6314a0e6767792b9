// LearnerEngine: the whole learner of a run, free of any transport. A DDS process (rqf-learner) or an
// in-process wiring of actor threads feeds it transition batches and episode reports, and takes from it
// weights to publish and the control state to broadcast; both see the same behaviour.
//
// Data flow: Ingest(TransitionBatch) -> SampleValidator -> ReplayBuffer + RateLimiter ->
// RunPendingUpdates (TeamLearner, learner/team_learner.h: RQF / IQF / sum) -> MaybeWeights (rqf::Params, versioned);
// OnEpisode(EpisodeReport) -> global counters, train.csv, ExperimentSchedule (malfunctions, graph),
// EvaluationRounds (eval.csv) -> ControlState (rqf::Control: phase, counters, epsilon, graph,
// malfunctions, per-actor insert credit, eval request, stop).
//
// The run, step by step:
//   - warm-up: no update until learner.warmup_env_steps joint transitions are in replay; then one update
//     of learner.batch_size per learner.env_steps_per_update inserted env steps. The actors are held to
//     that ratio by the insert credit (unless learner.asynchronous).
//   - lockstep mode (learner.lockstep): the updates run inside Ingest, right after the insert that allows
//     them, so that the same sequence of Ingest/OnEpisode calls and the same seed give bit-identical
//     weights whatever the threads and clocks (RunPendingUpdates then finds nothing to do).
//   - schedule: when the global training episode count reaches an event's at_episode the event applies;
//     if the event changes a malfunction (ends a phase) and evaluation.final_test_episodes > 0, a final
//     test round of the ending phase runs first, and train actors get no insert credit until it is done.
//   - evaluation: every evaluation.every_episodes training episodes a round of episodes_per_round greedy
//     episodes is requested with the latest published weights version pinned (EvaluationRounds).
//   - detection (config `detection`, off by default): every accepted batch and every training episode's return
//     go to a MalfunctionWatch; when it names a broken agent the graph_on_detection applies as a scheduled
//     graph event would (the update's c_j, the control state, learner.csv) and detections.csv gets a row.
//   - operator commands (rqf-ctl, ApplyCommand): malfunctions, repairs, graphs, checkpoints and pauses while the run
//     goes, each applied once, logged and written to events.csv.
//   - end: at total_training_episodes the train actors get no more credit, a final test round runs (if
//     configured), and then the control state says stop.
//
// Threads: Ingest, OnEpisode, ControlState, Stats and CurrentWeights may be called from any thread.
// RunPendingUpdates, MaybeWeights, MaybeCheckpoint and WriteCheckpoint take the update lock and are meant
// for one learner thread (they are safe, but serialise). Restore must be called before anything else.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/learning/relational_graph.h"
#include "common/status.h"
#include "common/learning/td_update.h"
#include "common/thread_pool.h"
#include "idl/command.h"
#include "idl/config.pb.h"
#include "idl/control.h"
#include "idl/episode_report.h"
#include "idl/params.h"
#include "idl/transition_batch.h"
#include "learner/epsilon_schedule.h"
#include "learner/evaluation_rounds.h"
#include "learner/experiment_schedule.h"
#include "learner/learner_metrics.h"
#include "learner/malfunction_watch.h"
#include "learner/operator_command.h"
#include "learner/rate_limiter.h"
#include "learner/episode_chains.h"
#include "learner/replay_buffer.h"
#include "learner/sample_validator.h"
#include "learner/team_learner.h"

namespace rqf {
namespace checkpoint {
class Checkpoint;
}
namespace learner {
class LearnerSidecar;
}

struct LearnerEngineOptions {
  // The run's id: every sample must carry it, and Control/Params carry it. Required.
  std::string run_id;
  // Where train.csv, eval.csv, learner.csv, trajectories/ and checkpoints/ go; empty = no files.
  std::filesystem::path run_dir;
  // The Ant 4x2: 4 agents with 42 observations and 2 actions each.
  ReplayShape shape;
  // Threads of the update, the caller's included (the agents run in parallel); 1 = no pool.
  int update_threads = 1;
  // A learner.csv row every this many updates.
  int64_t stats_every_updates = 100;
  // Checkpoints also hold the replay contents, so that a resume continues exactly (lockstep: bit for
  // bit). Off by default: the paper's replay is ~0.7 GB per checkpoint; without it a resumed learner
  // refills replay and waits for the warm-up again.
  bool snapshot_replay = false;
  // Checkpoints kept in checkpoints/ (older ones are deleted).
  int keep_checkpoints = 3;
  // Where samples arrive ("DDS domain 0, topic prefix 'rqf'"), named by the warning about another run there.
  std::string transport;
  // How long env steps that an actor's heartbeat says it sent may take to arrive before they count as lost
  // (OnActorSentCount). Longer than a batch's way through DDS on a loaded machine; a batch that comes later
  // still is received all the same (the lost count goes down again).
  std::chrono::milliseconds lost_transitions_grace{5000};
  // Train actors (distinct ids, heard through OnActorSentCount) that must have joined before any train actor
  // gets insert credit; 0 = start at once. Across hosts an actor can take seconds to discover the learner,
  // and a short run would otherwise be over before it joins. Met once, it stays met: an actor that dies later
  // does not freeze the run. Not kept in checkpoints: a resumed learner waits again.
  int wait_for_train_actors = 0;

  // Empty if valid, else a message naming the field.
  std::string Validate() const;
};

struct LearnerStats {
  int64_t updates = 0;
  int64_t env_steps = 0;  // joint transitions inserted (accepted env steps), all time
  int64_t replay_size = 0;
  int64_t replay_linked_steps = 0;  // inserted with their episode's previous step (learner/episode_chains.h)
  int64_t global_episodes = 0;  // training episodes counted
  int phase = 0;                // schedule phase
  double epsilon = 0;
  uint64_t weights_version = 0;  // last published
  int64_t weights_published = 0;
  int64_t insert_credit = 0;     // env steps the actors may still send, all actors together
  bool training_paused = false;  // a final test is pending: train actors get no credit
  bool operator_paused = false;  // an operator's pause holds the train actors (ApplyCommand)
  int train_actors_joined = 0;   // distinct train actor ids heard (OnActorSentCount)
  bool waiting_for_actors = false;  // fewer than options.wait_for_train_actors have joined: no credit yet
  bool done = false;             // total_training_episodes reached and the final test done
  int64_t eval_rounds_done = 0;
  int64_t final_tests_done = 0;
  int64_t stale_eval_episodes = 0;
  int64_t eval_rounds_missed = 0;    // since this process started: listed in eval_missed.csv
  int64_t eval_rounds_reissued = 0;  // since this process started
  int64_t weights_republished = 0;   // pinned versions published again (TakeRepublication)
  std::optional<EvalRoundResult> last_eval;
  std::map<std::string, int64_t> rejected_by_reason;  // transition batches
  // Env steps the actors sent that never arrived (learner/actor_ledger.h), all together and per actor id (those
  // with any).
  int64_t env_steps_lost = 0;
  std::map<uint32_t, int64_t> env_steps_lost_by_actor;
  int64_t rejected_total = 0;
  std::map<std::string, int64_t> episodes_rejected;  // episode reports
  UpdateDiagnostics last_update;
  double updates_per_second = 0;  // since the engine started or was restored
};

class LearnerEngine {
 public:
  // REQUIRES: `config` resolved and validated (common/config). Errors: options invalid, a graph of the
  // config that cannot be built, the run directory not writable.
  static StatusOr<std::unique_ptr<LearnerEngine>> Create(const config::RunConfig& config,
                                                         LearnerEngineOptions options);
  ~LearnerEngine();

  // Validates `batch`; if accepted, inserts its steps into replay (and in lockstep mode runs the updates
  // they allow). Returns nullopt if accepted, else the rejection reason (counted and logged).
  std::optional<RejectReason> Ingest(const TransitionBatch& batch);

  // A train actor's heartbeat says it has sent `env_steps_sent` env steps (by its count of the insert
  // credit): what of them has not arrived options.lost_transitions_grace later is counted lost, so that the
  // credit survives samples lost at the tail of its stream (learner/actor_ledger.h). Returns the env steps
  // newly counted lost. The heartbeat also counts its actor as joined (options.wait_for_train_actors).
  // Any thread.
  int64_t OnActorSentCount(uint32_t actor_id, uint64_t env_steps_sent, std::chrono::steady_clock::time_point now);

  // Counts a train episode (train.csv, epsilon, schedule, evaluation) or adds an eval episode to the
  // active round. Returns false if the report was rejected (another run, bad role or values) or, for
  // eval, was stale (another round or version); either way it is counted.
  bool OnEpisode(const EpisodeReport& report);

  // Runs up to `max_updates` of the updates the rate limiter allows now; returns how many ran.
  int64_t RunPendingUpdates(int64_t max_updates);
  // Waits up to `timeout` for an update to become allowed; true if one is.
  bool WaitForPendingUpdate(std::chrono::milliseconds timeout);

  // The weights to publish, if due: at the first call, then every learner.publish_every_updates updates
  // (and at the first call after Restore). Each returned Params has the next version (1, 2, ...). For up to
  // kRepublishHold after a TakeRepublication (not in lockstep), until the round it is for gets an episode,
  // none: rqf/params keeps only its last sample, and a newer one would replace the republished one.
  std::optional<Params> MaybeWeights();
  // A version published before, to publish again on rqf/params (same version, same values): the pinned version
  // of an evaluation round that is issued again after a stall, or that is activated when many newer versions
  // were published since it fell due -- an eval actor that joined later (a restarted one) never held it, and
  // eval actors accept an older version only when it is the pinned one of the round in force. Once per
  // request; nullopt when there is none.
  std::optional<Params> TakeRepublication();
  // The prediction networks now, tagged with the last published version (no new version).
  Params CurrentWeights() const;

  // Issues the active evaluation round again (a new round id, the same pinned version, its weights published
  // again: TakeRepublication) if it has received none of its episodes for evaluation.stalled_round_timeout_s
  // up to `now`: the eval actors that held its pinned version died, or joined after it was replaced on
  // rqf/params. Returns whether it did. With learner.lockstep the round keeps its id (the rounds follow the data:
  // a replay's recorded eval episodes carry their ids), its version is published again and the wait is logged;
  // it returns false. The shells call it from their main loops.
  bool ReissueStalledEvalRound(std::chrono::steady_clock::time_point now);

  // An eval actor's heartbeat (rqf/status): the newest weights version it has received, `version`; eval
  // actors keep their last 16 versions (actor/actor_worker.h). Evaluation rounds are pinned to the oldest of
  // these over the eval actors heard in the last kEvalActorHeardWindow, if at most kEvalPinSlack versions were
  // published after it (else, or when none is heard, the newest published version), not always to the newest
  // published one: rqf/params keeps only the last sample, and a round
  // pinned to a version an eval actor never received stalls until ReissueStalledEvalRound. eval.csv's
  // weights_episode says which training episode the pinned version is of. Any thread.
  void OnEvalActorVersion(uint32_t actor_id, uint64_t version, std::chrono::steady_clock::time_point now);

  // An operator's command (rqf-ctl, idl/command.idl), checked against the run (learner/operator_command.h) and
  // applied once per command id: a repeat gets the first reply again as kReplyDuplicate. Every command, rejected
  // ones included, is logged and written to events.csv. What each kind does:
  //   malfunction / repair  the control state's malfunctions change now (the actors apply them from their next
  //                         episode) and the next phase begins, without the end-of-phase test that a scheduled
  //                         malfunction gets;
  //   graph                 as a scheduled graph event (the update's c_j, the control state, learner.csv);
  //   checkpoint            WriteCheckpoint now (kReplyFailed if it cannot be written);
  //   pause / resume        while paused the train actors get no insert credit, so no transitions arrive and no
  //                         updates or periodic evaluations follow: the learner keeps its state. A learner resumed
  //                         from a checkpoint is not paused;
  //   stop                  nothing here: the caller stops the run (LearnerProcess::RequestStop);
  //   status                nothing; the reply's status_json is StatusJson().
  // Call from one thread (the shell's main loop), holding no engine lock.
  CommandReply ApplyCommand(const OperatorCommand& command);
  // The learner's state as one JSON object: phases, counters, epsilon, the graph (edges and c_j), the
  // malfunctions in force, the pauses, the detector and the last evaluation.
  std::string StatusJson() const;

  // The control state to broadcast now.
  //
  // Insert credit, per train actor a (rate-limited runs):
  //   env_steps_received(a) = env steps accepted from a's process (its ledger; 0 again when its sequence
  //                           numbers restart at 0; restored from the checkpoint after a resume)
  //   env_steps_lost(a)     = env steps a sent that never arrived (learner/actor_ledger.h: a gap before a
  //                           batch's env_steps_before, or a heartbeat's count that stayed ahead)
  //   env_steps_allowed(a)  = env_steps_received(a) + env_steps_lost(a) + ceil(credit / n), credit = the rate
  //                           limiter's insert credit (0 while training is frozen: final test pending, or the
  //                           end reached), n = the announced train actors plus any other that has sent
  // The actor's rule: send a batch while its own count of env steps sent is below env_steps_allowed; count
  // from 0 at its start; when the control comes from a new learner (another writer id: a restart), set the
  // own count to env_steps_received + env_steps_lost. That last step matters: a learner resumed from a
  // checkpoint never saw what was sent after the checkpoint, so an actor that kept its count (or lowered it
  // only to allowed - steps_per_batch) would hold the difference as phantom credit use, and with the rate
  // limiter counting afresh (warm-up again) the run could stall one update short, for good (measured: issue 4).
  // Lost samples are the same phantom on the wire: hence env_steps_lost (issue 22).
  Control ControlState() const;
  LearnerStats Stats() const;
  bool done() const;
  // True once a metrics write failed because the disk is full (IsDiskFull, common/atomic_file.h): no retry cures
  // that, so the learner process stops (the run resumes from its newest checkpoint once space is freed).
  bool disk_full() const { return disk_full_.load(); }

  // Writes a checkpoint if learner.checkpoint_every_updates updates passed since the last one. At the end of a
  // phase, once its final test is queued (training is frozen until the test is done), it also writes the
  // tested policy to <run_dir>/checkpoints/phase-<P>-final.binpb: the checkpoint message without sidecar or
  // replay, kept out of pruning, so that a finished run still holds its pre-malfunction policy (rqf-render
  // --phase before, rqf-export). Its prediction networks and weights_version are those of the version the test
  // is pinned to (rewritten if the test is issued again with another version), however many updates ran
  // since; its target networks, optimiser and other counters are as at writing.
  Status MaybeCheckpoint();
  // Writes a checkpoint into <run_dir>/checkpoints now (REQUIRES: run_dir set); returns its path.
  StatusOr<std::filesystem::path> WriteCheckpoint();
  // Writes a checkpoint to `checkpoint_file` (its sidecar and replay snapshot next to it).
  Status SaveCheckpoint(const std::filesystem::path& checkpoint_file);
  // Writes the checkpoint message alone (config, counters, schedule state, weights) to `policy_file`: enough to
  // act or export, not to resume.
  Status SavePolicy(const std::filesystem::path& policy_file);
  // Continues from a checkpoint written by SaveCheckpoint. kFailedPrecondition if it belongs to another
  // run id or config hash or has other shapes; kDataLoss if a file is corrupt. REQUIRES: nothing has been
  // ingested yet. Metrics rows written after the checkpoint are dropped.
  Status Restore(const std::filesystem::path& checkpoint_file);
  // Restore from the newest whole checkpoint in <run_dir>/checkpoints (a damaged newer one is skipped with a
  // warning naming it and why); kNotFound if there is none, kDataLoss if none is whole.
  Status RestoreLatest();

  Status FlushMetrics();

  // The run's config hash (ConfigHash of the resolved config), carried by every sample.
  uint64_t config_hash() const { return config_hash_; }
  const std::string& run_id() const { return options_.run_id; }
  const std::filesystem::path& run_dir() const { return options_.run_dir; }
  const config::RunConfig& config() const { return config_; }
  // The team's networks. REQUIRES: no update running concurrently (tests, after the inputs).
  const std::vector<AgentNetworks<float>>& team() const { return team_learner_.team(); }

 private:
  LearnerEngine(const config::RunConfig& config, LearnerEngineOptions options, ExperimentSchedule schedule);

  // REQUIRES: update_mu_ held.
  void RunOneUpdateLocked();
  // REQUIRES: update_mu_ held. The checkpoint message and the learner's sidecar as of now (flushes the
  // metrics first, so that the CSVs hold every row the checkpoint counts).
  Status FillCheckpoint(checkpoint::Checkpoint* checkpoint, learner::LearnerSidecar* sidecar);
  // REQUIRES: mu_ held. Applies due schedule events (or queues the final test that must come first),
  // queues the end-of-training test, and activates the next eval round.
  void AdvanceLocked();
  // After every change of the evaluation rounds: keeps the weights of the versions they pin (pinned_weights_),
  // lets go of the others, and writes the rounds missed to eval_missed.csv (REQUIRES: mu_ held).
  void TrackEvalRoundsLocked();
  // Activates the next queued evaluation round pinned to EvalPinVersionLocked() (REQUIRES: mu_ held).
  void ActivateEvalLocked();
  // The version a new round is pinned to: see OnEvalActorVersion.
  uint64_t EvalPinVersionLocked() const;
  // Training episodes when `version` was published; -1 if not known (before a resume, or long ago).
  int64_t WeightsEpisodeLocked(uint64_t version) const;
  // If the active round is the end-of-phase test just pinned (or pinned again), keeps its weights for the
  // phase policy file and marks it due.
  void NotePhasePolicyLocked();
  // SavePolicy with the prediction networks of `weights` (a published version), or the networks now if null.
  Status SavePolicyOf(const std::filesystem::path& policy_file, const Params* weights);
  // REQUIRES: mu_ held.
  int64_t TotalUpdatesLocked() const { return updates_base_ + limiter_.updates(); }
  bool TrainingFrozenLocked() const;
  bool DoneLocked() const;
  // REQUIRES: mu_ held. What the updates take from the schedule: the graph (update_graph_) and, with
  // learner.malfunctioned_agent_target APPLIED, which agents' transitions bootstrap at the applied action
  // (applied_rules_).
  void RefreshUpdateGraphLocked();
  // REQUIRES: mu_ held. Applies a detection's graph and records it.
  void ApplyDetectionLocked(const MalfunctionWatch::GraphSwitch& graph_switch);
  // REQUIRES: mu_ held. Applies a checked request other than checkpoint; returns what was done.
  std::string ApplyRequestLocked(const OperatorRequest& request);
  std::string StatusJsonLocked() const;  // REQUIRES: mu_ held
  // Logs a failed metrics write; a full disk sets disk_full().
  void ReportMetricsError(const Status& status) const;
  mutable std::atomic<bool> disk_full_{false};
  Params WeightsLocked(uint64_t version) const;  // REQUIRES: update_mu_ held

  const config::RunConfig config_;
  const LearnerEngineOptions options_;
  const uint64_t config_hash_;
  const config::LearnerConfig::Algorithm algorithm_;

  std::unique_ptr<ThreadPool> pool_;
  SampleValidator validator_;
  ReplayBuffer replay_;
  EpisodeChains episode_chains_;  // links replayed steps to their episodes' previous ones (n-step returns)
  RateLimiter limiter_;
  const EpsilonSchedule epsilon_;

  // The update's state. Guarded by update_mu_ (lock order: update_mu_ before mu_), but for
  // team_learner_.Observe (its own lock).
  mutable std::mutex update_mu_;
  TeamLearner team_learner_;  // the networks, the TD update, its random streams (learner/team_learner.h)
  int64_t last_publish_updates_ = 0;
  int64_t last_checkpoint_updates_ = 0;
  bool publish_pending_ = true;  // publish at the next MaybeWeights (start, restore)

  // Bookkeeping. Guarded by mu_.
  mutable std::mutex mu_;
  ExperimentSchedule schedule_;
  RelationalGraph update_graph_;  // the schedule's graph, or the identity for `sum`
  EvaluationRounds eval_;
  std::optional<EvalRoundResult> last_eval_;
  uint64_t watched_round_ = 0;  // the active round ReissueStalledEvalRound watches, and its last episode
  std::chrono::steady_clock::time_point round_progress_at_{};
  std::optional<LearnerMetrics> metrics_;
  std::unique_ptr<MalfunctionWatch> watch_;  // with `detection` enabled; thread-safe itself
  int64_t detections_ = 0;                   // graph switches the watch caused (StatusJson)
  int last_detected_agent_ = -1;
  // learner.malfunctioned_agent_target APPLIED: the agents whose zeroed transitions bootstrap at the applied action
  // -- every agent the learner has held broken under ZERO_ACTION or the detector has named, kept after a repair
  // (the zero test is exact: a recorded zero action is one the broken leg's actor applied).
  std::set<int> zero_action_agents_;
  // learner.malfunctioned_agent_target APPLIED: per LOCKED_JOINT agent in force, the replay's all-time insert
  // count when the learner began to hold it (its transitions from then on bootstrap at the applied action).
  std::map<int, int64_t> locked_since_;
  std::vector<AppliedActionRule> applied_rules_;  // per agent (all off with MAX); guarded by mu_
  // Per agent, the mean square of its recorded actions over about the last kRecentActionSpan accepted transitions
  // (an exponentially weighted average; StatusJson gives its root): a leg whose actor records zeros shows 0.
  static constexpr double kRecentActionSpan = 1000;
  std::vector<double> recent_action_square_;  // guarded by mu_; empty until the first accepted batch
  CommandLedger commands_;       // operator commands replied to, by id
  bool operator_paused_ = false;  // an operator's pause is in force
  std::set<uint32_t> train_actors_joined_;  // ids heard by heartbeat
  bool actors_joined_ = true;    // options.wait_for_train_actors met (or 0); set by the constructor
  int64_t episode_reports_ = 0;  // every OnEpisode call, accepted or not (Control.episode_reports)
  int64_t global_episodes_ = 0;
  int64_t updates_base_ = 0;    // updates before a restore whose replay was not restored
  int64_t env_steps_base_ = 0;  // env steps likewise
  uint64_t published_version_ = 0;
  int64_t weights_published_ = 0;
  int final_test_for_event_ = -1;  // the event whose end-of-phase test has been queued
  int phase_policy_due_ = -1;      // the phase whose final-test policy MaybeCheckpoint is to write, or -1
  int policy_phase_queued_ = -1;   // the phase whose end-of-phase test was queued (its policy is kept)
  uint64_t policy_round_ = 0;      // the round id whose pinned weights phase_policy_weights_ holds
  uint64_t phase_policy_version_ = 0;
  std::optional<Params> phase_policy_weights_;  // the tested version's weights; nullopt: the networks now
  static constexpr size_t kVersionEpisodesKept = 4096;
  static constexpr size_t kRecentWeightsKept = 8;  // the versions a round falling due may be pinned to
  static constexpr std::chrono::seconds kEvalActorHeardWindow{5};
  // A version an eval actor reported is pinned only while at most this many were published after it (it then
  // still holds it, and the phase policy's weights are among recent_weights_); else the newest published.
  static constexpr uint64_t kEvalPinSlack = kRecentWeightsKept - 1;
  std::map<uint64_t, int64_t> version_episodes_;  // published version -> training episodes then
  std::map<uint64_t, Params> recent_weights_;     // the last kRecentWeightsKept published versions
  // The weights of every version an active or queued evaluation round is pinned to, kept until the round is done
  // (for TakeRepublication and the phase policy file).
  std::map<uint64_t, Params> pinned_weights_;
  uint64_t republish_version_ = 0;
  int64_t eval_rounds_missed_ = 0;
  int64_t weights_republished_ = 0;  // a pinned version to publish again (TakeRepublication), or 0
  std::chrono::steady_clock::time_point republished_at_{};
  bool republish_hold_ = false;  // MaybeWeights publishes nothing new (see there) until an episode of the round
  static constexpr std::chrono::seconds kRepublishHold{2};
  struct HeldVersion {
    uint64_t version = 0;
    std::chrono::steady_clock::time_point heard;
  };
  std::map<uint32_t, HeldVersion> eval_actor_versions_;  // by eval actor id
  bool end_test_queued_ = false;
  bool end_test_done_ = false;
  std::map<std::string, int64_t> episodes_rejected_;
  LogThrottle episode_log_throttle_;
  UpdateDiagnostics last_update_;
  // learner.csv window: sums since the previous row.
  struct Window {
    int64_t updates = 0;
    double loss = 0, mean_q = 0, mean_abs_td = 0, gradient_norm = 0;
    // Per agent; empty until the first update.
    std::vector<double> agent_q, agent_target_max, agent_greedy_square, agent_greedy_saturation,
        agent_applied;
    double policy_lag = 0;
    int64_t lag_batches = 0;
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  } window_;
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  int64_t updates_at_start_ = 0;
};

}  // namespace rqf
