// ReplaySnapshot: the contents of a ReplayBuffer as a file, so that a learner resumed from a checkpoint
// continues with the same replay (and, in lockstep mode, with bit-identical updates). Optional: at the
// paper's 500k capacity a snapshot is ~0.7 GB (checkpoint.proto leaves replay out for that reason).
//
// Layout (little-endian, this project's own): "RQFREPL1", uint32 format version (2), int32 num_agents,
// obs_dim, action_dim, int64 capacity, int64 inserted, then for each agent the first
// n = min(inserted, capacity) columns of its observations, actions and next observations (float32,
// column-major), then n rewards and n terminal flags (float32), then n successors (int64, the all-time index
// of the next step of the episode or -1; absent in version 1, read as -1), then the FNV-1a 64 of all
// preceding bytes.
// Written atomically (AtomicFileWriter); the buffer is locked while it is written.
#pragma once

#include <filesystem>

#include "common/status.h"
#include "learner/replay_buffer.h"

namespace rqf {

class ReplaySnapshot {
 public:
  // Writes `replay` to `path` atomically. kIoError on failure (the previous file stays).
  static Status Write(const ReplayBuffer& replay, const std::filesystem::path& path);
  // Replaces the contents of `replay` with the snapshot at `path`. kFailedPrecondition if the capacity or
  // shape differ; kDataLoss if the file is truncated or its checksum is wrong (replay is then unchanged).
  static Status Read(const std::filesystem::path& path, ReplayBuffer* replay);
};

}  // namespace rqf
