// ActorLedger: what the learner knows of one actor process's stream of transition batches, and so what that
// actor's insert credit is counted against.
//
// The credit is cumulative (idl/control.idl InsertCredit): the actor may send while its own count of env
// steps sent is below env_steps_allowed = accounted + share, where accounted = received + lost. Counting only
// the received steps would leak the credit of every lost sample: the actor's count stays ahead of the
// learner's for good, and once the lost steps reach the rate limiter's tolerance both sides wait for each
// other forever (issue 22: a learner SIGSTOPped for 15 s lost 494 env steps on a shared-memory port that
// Fast DDS declared unhealthy; the run sat at 0 env steps/s). So the ledger also counts the lost steps,
// from two kinds of evidence:
//   - a batch's env_steps_before (the actor's count of env steps sent before it): steps below it that never
//     arrived were lost on the way (a gap in the sequence numbers, told exactly in env steps);
//   - the actor's heartbeat, which carries its count of env steps sent: losses at the tail of the stream
//     (the actor then has no credit and sends no later batch to show the gap) show as a count that stays
//     above the accounted one. Steps sent `grace` ago or earlier that have still not arrived are counted lost.
// A batch counted lost that arrives after all (a learner slower than `grace`) is received, not lost: the
// lost count goes down again. Accounted never goes down, so the credit never shrinks behind the actor.
//
// Counts are in env steps (joint transitions) of this actor process since its sequence numbers last began
// at 0; a restarted actor process (sequence 0 again) starts a fresh count.
//
// Not thread-safe: SampleValidator holds its ledgers under its lock.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>

namespace rqf {

struct ActorLedger {
  using Clock = std::chrono::steady_clock;

  uint64_t next_sequence = 0;      // the sequence number expected next
  int64_t env_steps_received = 0;  // accepted env steps of this actor process (since its last restart)
  int64_t env_steps_lost = 0;      // sent by it and never received (see above); >= 0
  int64_t batches_accepted = 0;
  int64_t batches_lost = 0;  // sum of the gaps in sequence numbers
  int64_t restarts = 0;      // times its sequence began again at 0

  // The env steps the learner has either received or counted lost: what the credit is granted against.
  int64_t env_steps_accounted() const { return env_steps_received + env_steps_lost; }

  // Counts an accepted batch of `steps` env steps that the actor sent after `env_steps_before` others
  // (0 from a sender that does not say: then only the received steps count). Returns the env steps newly
  // counted lost (the gap before it), or 0.
  int64_t OnBatch(uint64_t env_steps_before, int64_t steps);

  // The actor process began again (sequence 0): its counts start afresh.
  void OnRestart();

  // The actor's heartbeat says it has sent `env_steps_sent` env steps (by its own count, which a new learner
  // rebases to env_steps_accounted). Returns the env steps newly counted lost: those of an earlier heartbeat,
  // at least `grace` before `now`, that have not arrived since. A count that goes down (the actor rebased to a
  // new learner, or restarted) starts the watch again.
  int64_t OnSentCount(uint64_t env_steps_sent, Clock::time_point now, Clock::duration grace);

 private:
  // The oldest heartbeat count above the accounted steps not yet resolved, and when it was heard.
  struct Pending {
    int64_t env_steps_sent = 0;
    Clock::time_point since;
  };
  std::optional<Pending> pending_;
};

}  // namespace rqf
