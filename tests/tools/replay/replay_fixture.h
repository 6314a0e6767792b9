// A small run for the replay tests: the smoke config shrunk so that a replay takes well under a second
// (16-unit networks, 20-step episodes, warm-up of 100 env steps, one update per 10), in lockstep mode, and
// a recording of two train actors' valid batches and episode reports with a few samples the learner
// rejects mixed in (another run's batch, a batch with a NaN, a replayed sequence number) and the learner's
// control records, which replay skips.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "idl/config.pb.h"
#include "idl/recording.pb.h"

namespace rqf::testing {

inline constexpr char kReplayRunId[] = "replay-test-run";

// The overrides of configs/smoke.textproto that make the small run.
std::vector<std::string> SmallRunOverrides();
std::string SmokeConfigPath();
// The resolved, validated small-run config.
config::RunConfig SmallRunConfig();

// The records of the small run in the order a recorder would have received them; receive times spread
// evenly over `span_ns`.
std::vector<recording::Record> SmallRunRecords(int episodes_per_actor, int64_t span_ns = 0);

// Writes a closed recording of `records` to `path` with the small run's header.
void WriteSmallRunRecording(const std::filesystem::path& path, const std::vector<recording::Record>& records);

}  // namespace rqf::testing
