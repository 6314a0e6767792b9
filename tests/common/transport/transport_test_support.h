#pragma once
// Shared by the transport unit tests and the two-process integration tests: isolated participant
// options, sample builders whose every field is set, and shared-memory clean-up.

#include <cstdint>
#include <memory>
#include <string>

#include "common/transport/participant.h"
#include "idl/control.h"
#include "idl/episode_report.h"
#include "idl/params.h"
#include "idl/status.h"
#include "idl/transition_batch.h"

namespace rqf::transport::testing {

// A domain id derived from this process's id (in [10, 209]) so that test binaries running at once
// rarely share a domain, and a topic prefix unique to this process and `tag`, so that even when they
// do, they never match each other's topics.
int TestDomainId();
std::string UniqueTopicPrefix(const std::string& tag);
ParticipantOptions TestParticipantOptions(const std::string& tag, const std::string& name = "rqf-test");

// Removes the shared-memory files that dead Fast DDS processes left in /dev/shm ("fastdds shm
// clean"); files of live processes are kept. Returns the command's exit status.
int CleanSharedMemory();

// The paper's network shape per agent: 42 -> 256 -> 256 -> 256 -> 6 (K = 6 for a quadratic basis over
// a 2-d action), 144,134 parameters including biases.
inline constexpr uint32_t kPaperLayerSizes[] = {42, 256, 256, 256, 6};
uint32_t ParameterCount(const std::vector<uint32_t>& layer_sizes);

// Samples whose fields all differ from their defaults and depend on `seed`, so that a round trip
// that drops or swaps a field is caught by operator==.
TransitionBatch MakeTransitionBatch(uint64_t sequence_number, uint32_t num_steps, uint64_t seed);
EpisodeReport MakeEpisodeReport(uint64_t seed, uint32_t length);
// `num_agents` agents of the paper's shape (2.3 MB for 4 agents), values depending on `version`.
Params MakeParams(uint64_t version, uint32_t num_agents);
Control MakeControl(uint64_t seed);
ProcessHeartbeat MakeHeartbeat(uint64_t seed);

// A cheap checksum of the weights, to compare a received Params with what was sent.
double ParamsChecksum(const Params& params);

}  // namespace rqf::transport::testing
