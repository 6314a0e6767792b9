// StreamGaps: which transition batches a recording lacks, per actor, from the batches' own sequence numbers
// (idl/transition_batch.idl: 0, 1, 2, ... per actor process, in sending order) and their env_steps_before (the
// env steps the actor sent before the batch, 0 = not known). A recorder that joins the DDS domain after an actor
// has begun to send -- or whose reader is discovered late -- misses that actor's first batches: the first batch it
// sees then has a sequence number above 0. A gap inside the stream is a jump of the sequence number. A sequence
// number back at 0 is the actor process starting again (not a gap).
//
// Thread safety: none (the recorder's one thread).
#pragma once

#include <cstdint>
#include <map>
#include <string>

namespace rqf {

class StreamGaps {
 public:
  struct Actor {
    uint64_t next_sequence = 0;       // the sequence number expected next
    uint64_t env_steps_end = 0;       // env_steps_before + num_steps of the last batch seen (0: unknown)
    int64_t batches_seen = 0;
    int64_t missed_at_start = 0;      // batches before the first one seen (per process start)
    int64_t missed_inside = 0;        // batches skipped between ones seen
    int64_t missed_env_steps = 0;     // env steps of the missed batches, where env_steps_before tells them
    int64_t repeated = 0;             // batches seen again (a sequence number below the expected one, not 0)
    int64_t restarts = 0;             // the sequence number went back to 0
  };

  void Observe(uint32_t actor, uint64_t sequence_number, uint64_t env_steps_before, uint32_t num_steps);

  const std::map<uint32_t, Actor>& actors() const { return actors_; }
  int64_t missed_batches() const;
  int64_t missed_env_steps() const;
  // "actor 0: 57 batches (1,173 env steps) missed before its first recorded one" ...; "" when nothing is missing.
  std::string Describe() const;

 private:
  std::map<uint32_t, Actor> actors_;
};

}  // namespace rqf
