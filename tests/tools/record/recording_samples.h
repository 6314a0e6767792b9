// Samples of the three recorded wire types for the recording tests, with values that a lossy conversion
// would change: every field set to something other than its default, a NaN with a payload, -0.0, an
// infinity, enumeration values the learner rejects, and sequences of uneven lengths.
#pragma once

#include <cstdint>
#include <string>

#include "idl/control.h"
#include "idl/episode_report.h"
#include "idl/recording.pb.h"
#include "idl/transition_batch.h"

namespace rqf::testing {

// `steps` env steps of the Ant 4x2 (4 agents, 42 observations, 2 actions); `seed` varies the values.
TransitionBatch MakeBatch(uint32_t seed, uint32_t steps);
EpisodeReport MakeEpisode(uint32_t seed);
Control MakeControl(uint32_t seed);

// A header as rqf-record writes it (a default config, three topics).
recording::RecordingHeader MakeHeader(const std::string& run_id);

// Bit-exact comparisons (operator== would call NaN != NaN).
bool SameBits(const TransitionBatch& a, const TransitionBatch& b);
bool SameBits(const EpisodeReport& a, const EpisodeReport& b);
bool SameBits(const Control& a, const Control& b);

}  // namespace rqf::testing
