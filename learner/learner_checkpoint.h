// The learner's checkpoint on disk: conversions between the learner's state and rqf.checkpoint messages
// (idl/checkpoint.proto), and the files of one checkpoint in `<run dir>/checkpoints/`:
//   ckpt-<updates, 12 digits>.binpb            the Checkpoint (binary protobuf), written LAST: it commits
//   ckpt-<updates>.binpb.sidecar.binpb         LearnerSidecar (learner/learner_state.proto)
//   ckpt-<updates>.binpb.replay                optional replay contents (learner/replay_snapshot.h)
//   phase-<P>-final.binpb                      the policy a phase's final test measured (SavePolicy: the
//                                              Checkpoint message alone), kept out of pruning
// Every file is written atomically (temp + fsync + rename), so a crash leaves the previous checkpoint
// whole; a checkpoint file without its sidecar is never produced. The checkpoint and the sidecar carry the
// CRC-32 of their bytes (learner/checksummed_file.h), verified on every read: a file damaged later (bytes
// flipped, cut short, a sidecar deleted) is reported, and a resume falls back to the newest whole checkpoint.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/learning/observation_normalizer.h"
#include "common/learning/relational_graph.h"
#include "common/learning/td_update.h"
#include "common/rng.h"
#include "common/status.h"
#include "idl/checkpoint.pb.h"
#include "learner/learner_state.pb.h"

namespace rqf {

inline constexpr uint32_t kCheckpointFormatVersion = 1;

// One agent's networks and optimiser state.
void EncodeAgent(int agent, const AgentNetworks<float>& networks, checkpoint::AgentState* state);
// network.observation_normalization: as EncodeAgent, with `normalizer`'s statistics of the agent (and
// `observed`'s, those gathered since), the trained prediction network in normalized_prediction and, in
// prediction, the policy on raw observations (`normalizer` folded into its first layer; idl/checkpoint.proto).
void EncodeNormalizedAgent(int agent, const AgentNetworks<float>& networks, const ObservationNormalizer& normalizer,
                           const ObservationNormalizer& observed, checkpoint::AgentState* state);
// kFailedPrecondition if the layer sizes or parameter counts differ from `networks`'.
Status DecodeAgent(const checkpoint::AgentState& state, AgentNetworks<float>* networks);
// The inverse of EncodeNormalizedAgent: the trained networks, the agent's statistics into `normalizer` and
// `observed`. A state without statistics (written without normalisation) is a FailedPrecondition error.
Status DecodeNormalizedAgent(const checkpoint::AgentState& state, AgentNetworks<float>* networks,
                             ObservationNormalizer* normalizer, ObservationNormalizer* observed);

// rqf::Rng's four 64-bit words, little-endian (32 bytes).
std::string EncodeRngState(const Rng::State& state);
StatusOr<Rng::State> DecodeRngState(const std::string& bytes);

// The weight matrix w[i * N + j] of the graph; decoding keeps the edges of non-zero weight.
void EncodeGraph(const RelationalGraph& graph, checkpoint::GraphState* state);
StatusOr<RelationalGraph> DecodeGraph(const checkpoint::GraphState& state);

struct CheckpointPaths {
  std::filesystem::path checkpoint;
  std::filesystem::path sidecar;
  std::filesystem::path replay;
};
CheckpointPaths CheckpointPathsFor(const std::filesystem::path& dir, int64_t updates);
CheckpointPaths CheckpointPathsFor(const std::filesystem::path& checkpoint_file);
// The update count of a checkpoint file's name ("ckpt-<digits>.binpb"), or -1 for any other file.
int64_t CheckpointUpdates(const std::filesystem::path& file);
// <dir>/phase-<phase>-final.binpb: the policy of phase `phase`'s final test (rqf-render --phase, rqf-export).
std::filesystem::path PhasePolicyPath(const std::filesystem::path& dir, int phase);

// Binary protobuf in its checksum frame (learner/checksummed_file.h), atomically.
Status WriteProtoFile(const google::protobuf::MessageLite& message, const std::filesystem::path& path);
// kNotFound, kIoError, or kDataLoss naming the file and why: its checksum does not match, it is cut short, or
// its bytes do not parse. A file of the format before checksums (no frame) is read unverified; *verified
// (if given) says which.
Status ReadProtoFile(const std::filesystem::path& path, google::protobuf::MessageLite* message,
                     bool* verified = nullptr);

// The newest checkpoint file (highest update count) in `dir`, whole or not; kNotFound if there is none.
StatusOr<std::filesystem::path> LatestCheckpoint(const std::filesystem::path& dir);

// A checkpoint to resume from, and why each newer one was passed over (a sentence naming the damaged file,
// newest first).
struct WholeCheckpoint {
  std::filesystem::path checkpoint;
  std::vector<std::string> skipped;
};
// The newest checkpoint in `dir` whose checkpoint file and sidecar are whole: both exist, their checksums
// match, both parse, and the sidecar's update count is the checkpoint's. kNotFound if `dir` holds no
// checkpoint; kDataLoss naming every checkpoint and why if none is whole.
StatusOr<WholeCheckpoint> NewestWholeCheckpoint(const std::filesystem::path& dir);
// Deletes all but the newest `keep` checkpoints (with their sidecars and replay snapshots).
Status PruneCheckpoints(const std::filesystem::path& dir, int keep);

}  // namespace rqf
