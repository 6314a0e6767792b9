// SampleValidator: the learner's gate in front of replay. A TransitionBatch from rqf/transitions enters
// replay only if it belongs to this run (run id and config hash), has the configured shapes, holds only
// finite numbers with actions in [-1, 1], and is the next batch of its actor; anything else is rejected,
// counted by reason and logged (throttled), and never stored.
//
// Per-actor sequence numbers (TransitionBatch.sequence_number, 0, 1, 2, ...):
//   - the first batch seen from an actor is accepted whatever its number (a learner resumed from a
//     checkpoint meets actors in mid-run);
//   - a number below the next expected one is a duplicate or out of order: rejected;
//   - a number above it means batches were lost: accepted, and the gap is counted, in batches and (from the
//     batch's env_steps_before) in env steps, so that the insert credit survives it (learner/actor_ledger.h);
//   - 0 from a known actor means the actor process restarted: accepted, counted, and the actor's
//     env-step count starts again from 0 (it counts what this actor process has sent).
// Reverb-style contract: a rejection is the caller's data problem, a returned value; never a crash.
//
// Thread safety: all methods may be called concurrently.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <set>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "idl/episode_report.h"
#include "idl/transition_batch.h"
#include "learner/actor_ledger.h"
#include "learner/log_throttle.h"
#include "learner/replay_buffer.h"

namespace rqf {

enum class RejectReason {
  kForeignRun,   // run id is not this run's
  kConfigHash,   // config hash differs: the actor runs another configuration
  kShape,        // num_agents / obs_dim / action_dim differ, or a sequence length disagrees with num_steps
  kNonFinite,    // NaN or Inf in observations, actions, next observations or rewards
  kActionRange,  // an action outside [-1, 1] (beyond the tolerance)
  kDuplicateSequence,  // sequence number already seen (duplicate) or older than the last one (out of order)
};
inline constexpr int kNumRejectReasons = 6;

// "foreign_run", "config_hash", "shape", "non_finite", "action_range", "duplicate_sequence": the keys of
// Checkpoint.counters.rejected_by_reason and the learner.csv columns.
const char* RejectReasonName(RejectReason reason);

struct SampleExpectations {
  std::string run_id;
  uint64_t config_hash = 0;
  ReplayShape shape;  // the Ant 4x2: 4 agents, 42 observations, 2 actions each
  // Upper bound on num_steps per batch; a larger claim is a shape error (it protects the allocation).
  int64_t max_steps_per_batch = 100000;
  // Actions up to 1 + action_tolerance in magnitude pass (float rounding of a clipped action).
  float action_tolerance = 1e-5f;
  // Where the samples come from, for the warning about another run on it ("DDS domain 0, topic prefix
  // 'rqf'"); empty: "this run's DDS domain and topic prefix".
  std::string transport;
};

class SampleValidator {
 public:
  explicit SampleValidator(SampleExpectations expectations);

  const SampleExpectations& expectations() const { return expectations_; }

  // nullopt iff `batch` may enter replay; the actor's ledger then counts it. Otherwise the reason, which
  // is counted and logged. Checks run in the order of RejectReason, so a foreign batch is "foreign_run"
  // whatever else is wrong with it, and a rejected batch does not advance its actor's sequence.
  std::optional<RejectReason> Check(const TransitionBatch& batch);

  int64_t rejected(RejectReason reason) const;
  int64_t rejected_total() const;
  // Every reason's count by name (zeros included).
  std::map<std::string, int64_t> RejectedByReason() const;
  std::map<uint32_t, ActorLedger> actors() const;
  // Env steps counted lost, all actors together (ActorLedger::env_steps_lost).
  int64_t env_steps_lost() const;

  // A train actor's heartbeat: its count of env steps sent (ActorLedger::OnSentCount). Steps that have not
  // arrived `grace` after a heartbeat counted them are counted lost, and a warning says so. Returns them.
  int64_t OnActorSentCount(uint32_t actor_id, uint64_t env_steps_sent, ActorLedger::Clock::time_point now,
                           ActorLedger::Clock::duration grace);
  // The run ids of other runs whose batches arrived (each warned of once, when its first batch came), in order
  // of their names; at most 16 are kept.
  std::vector<std::string> ForeignRuns() const;

  // For a resumed learner: counters and ledgers as checkpointed. Unknown reason names are an error
  // (returns false).
  bool Restore(const std::map<std::string, int64_t>& rejected_by_reason,
               const std::map<uint32_t, ActorLedger>& actors);

 private:
  std::optional<RejectReason> CheckContents(const TransitionBatch& batch, std::string* detail) const;
  void Reject(RejectReason reason, const TransitionBatch& batch, const std::string& detail);

  const SampleExpectations expectations_;
  LogThrottle log_throttle_;
  mutable std::mutex mu_;
  std::array<int64_t, kNumRejectReasons> rejected_{};  // guarded by mu_
  std::map<uint32_t, ActorLedger> actors_;             // guarded by mu_
  std::set<std::string> foreign_runs_;                 // guarded by mu_; the first kMaxForeignRuns warned of
};

// Checks an EpisodeReport from rqf/episodes: empty if it may be counted, else the reason
// ("foreign_run", "role", "non_finite", "trajectory_shape"). Eval reports must carry 2 * length
// trajectory values or none; train reports may carry none or 2 * length.
std::string CheckEpisodeReport(const EpisodeReport& report, const std::string& run_id);

}  // namespace rqf
