// Offline replay: feeds a recording straight into a LearnerEngine, no DDS, in file order. Each recorded
// transition batch goes through Ingest (the learner's validation: rejected samples are rejected again),
// after which every update the rate limiter allows runs and due weights are taken (MaybeWeights), as the
// learner process does; each episode report goes through OnEpisode; each operator command (rqf-ctl) goes through
// ApplyCommand at its place in the file (a recorded retransmission is a duplicate there too). Control records are
// the learner's own output and are skipped. With learner.lockstep and the recorded seed, the final weights depend on nothing
// but the file.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "common/status.h"
#include "learner/learner_engine.h"
#include "tools/record/recording_reader.h"

namespace rqf {

struct OfflineReplayResult {
  int64_t records = 0;
  int64_t batches = 0;
  int64_t batches_rejected = 0;
  std::map<std::string, int64_t> rejected_by_reason;  // of this replay's batches, by RejectReasonName
  int64_t episodes = 0;
  int64_t episodes_rejected = 0;  // rejected or stale (OnEpisode returned false)
  int64_t controls_skipped = 0;
  int64_t commands = 0;           // operator commands replayed
  int64_t commands_applied = 0;   // of them applied (not duplicates, rejected or failed)
  int64_t updates = 0;          // run by this replay (inside Ingest in lockstep mode, or pending ones)
  int64_t weights_taken = 0;    // MaybeWeights results
  bool closed_cleanly = false;  // the recording ended with its end marker
  bool truncated_tail = false;  // an incomplete last frame was left out
  uint64_t weights_hash = 0;    // WeightsHash(engine->CurrentWeights()) at the end
};

// Replays every record of `reader` (REQUIRES: freshly opened) into `engine` (REQUIRES: created from the
// recording's config and run id, nothing ingested). Errors: a corrupt recording (kDataLoss, with the
// offset); the records before the error have been fed.
StatusOr<OfflineReplayResult> ReplayOffline(RecordingReader* reader, LearnerEngine* engine);

}  // namespace rqf
