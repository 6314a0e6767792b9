#include "learner/learner_checkpoint.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "common/atomic_file.h"
#include "learner/checksummed_file.h"

namespace rqf {
namespace {

constexpr char kCheckpointPrefix[] = "ckpt-";
constexpr char kCheckpointSuffix[] = ".binpb";

std::vector<int> LayerSizes(const MlpSpec& spec) {
  std::vector<int> sizes{spec.input_dim};
  for (int h : spec.hidden_sizes) sizes.push_back(h);
  sizes.push_back(spec.output_dim);
  return sizes;
}

void CopyOut(const Vector<float>& from, google::protobuf::RepeatedField<float>* to) {
  to->Resize(int(from.size()), 0.0f);
  std::copy(from.data(), from.data() + from.size(), to->mutable_data());
}

bool CopyIn(const google::protobuf::RepeatedField<float>& from, Vector<float>* to) {
  if (from.size() != to->size()) return false;
  std::copy(from.begin(), from.end(), to->data());
  return true;
}

}  // namespace

void EncodeAgent(int agent, const AgentNetworks<float>& networks, checkpoint::AgentState* state) {
  state->Clear();
  state->set_agent(agent);
  for (int size : LayerSizes(networks.prediction.network().spec())) state->add_layer_sizes(size);
  CopyOut(networks.prediction.network().parameters(), state->mutable_prediction());
  CopyOut(networks.target.network().parameters(), state->mutable_target());
  CopyOut(networks.optimizer.first_moment(), state->mutable_adam()->mutable_m());
  CopyOut(networks.optimizer.second_moment(), state->mutable_adam()->mutable_v());
  state->mutable_adam()->set_step(networks.optimizer.step());
}

Status DecodeAgent(const checkpoint::AgentState& state, AgentNetworks<float>* networks) {
  const std::vector<int> expected = LayerSizes(networks->prediction.network().spec());
  const std::vector<int> stored(state.layer_sizes().begin(), state.layer_sizes().end());
  if (stored != expected) {
    std::string text;
    for (int s : stored) {
      if (!text.empty()) text += ',';
      text += std::to_string(s);
    }
    return FailedPreconditionError("agent " + std::to_string(state.agent()) + " has layers [" + text +
                                   "], the config's network differs");
  }
  if (!CopyIn(state.prediction(), &networks->prediction.network().parameters()) ||
      !CopyIn(state.target(), &networks->target.network().parameters()) ||
      !CopyIn(state.adam().m(), &networks->optimizer.first_moment()) ||
      !CopyIn(state.adam().v(), &networks->optimizer.second_moment())) {
    return DataLossError("agent " + std::to_string(state.agent()) +
                         ": a parameter vector has the wrong length");
  }
  networks->optimizer.set_step(state.adam().step());
  return Status::Ok();
}

namespace {

void EncodeStatistics(const ObservationNormalizer::Statistics& statistics, checkpoint::ObservationStatistics* out) {
  out->set_count(statistics.count);
  out->mutable_mean()->Assign(statistics.mean.begin(), statistics.mean.end());
  out->mutable_m2()->Assign(statistics.m2.begin(), statistics.m2.end());
}

Status DecodeStatistics(const checkpoint::ObservationStatistics& in, int agent, const std::string& what,
                        ObservationNormalizer* normalizer) {
  ObservationNormalizer::Statistics statistics{
      .count = in.count(), .mean = {in.mean().begin(), in.mean().end()}, .m2 = {in.m2().begin(), in.m2().end()}};
  if (std::string error = normalizer->SetStatistics(agent, std::move(statistics)); !error.empty()) {
    return DataLossError("agent " + std::to_string(agent) + ": " + what + ": " + error);
  }
  return Status::Ok();
}

}  // namespace

void EncodeNormalizedAgent(int agent, const AgentNetworks<float>& networks, const ObservationNormalizer& normalizer,
                           const ObservationNormalizer& observed, checkpoint::AgentState* state) {
  EncodeAgent(agent, networks, state);
  const Mlp<float>& trained = networks.prediction.network();
  CopyOut(trained.parameters(), state->mutable_normalized_prediction());
  const std::vector<float> policy = normalizer.FoldIntoFirstLayer(
      agent, trained.spec(), std::span<const float>(trained.parameters().data(), size_t(trained.num_parameters())));
  state->mutable_prediction()->Assign(policy.begin(), policy.end());
  EncodeStatistics(normalizer.statistics(agent), state->mutable_observation_statistics());
  EncodeStatistics(observed.statistics(agent), state->mutable_observed_since_update());
}

Status DecodeNormalizedAgent(const checkpoint::AgentState& state, AgentNetworks<float>* networks,
                             ObservationNormalizer* normalizer, ObservationNormalizer* observed) {
  if (!state.has_observation_statistics() || state.normalized_prediction().empty()) {
    return FailedPreconditionError("agent " + std::to_string(state.agent()) +
                                   " has no observation statistics (written without "
                                   "network.observation_normalization), the config normalises");
  }
  checkpoint::AgentState trained = state;
  *trained.mutable_prediction() = state.normalized_prediction();
  RQF_RETURN_IF_ERROR(DecodeAgent(trained, networks));
  RQF_RETURN_IF_ERROR(
      DecodeStatistics(state.observation_statistics(), state.agent(), "observation statistics", normalizer));
  return DecodeStatistics(state.observed_since_update(), state.agent(), "observed since the update", observed);
}

std::string EncodeRngState(const Rng::State& state) {
  std::string bytes(32, '\0');
  for (int w = 0; w < 4; ++w) {
    for (int b = 0; b < 8; ++b) bytes[w * 8 + b] = char((state[w] >> (8 * b)) & 0xFF);
  }
  return bytes;
}

StatusOr<Rng::State> DecodeRngState(const std::string& bytes) {
  if (bytes.size() != 32)
    return DataLossError("an RNG state has " + std::to_string(bytes.size()) + " bytes, not 32");
  Rng::State state{};
  for (int w = 0; w < 4; ++w) {
    for (int b = 0; b < 8; ++b) state[w] |= uint64_t(uint8_t(bytes[w * 8 + b])) << (8 * b);
  }
  return state;
}

void EncodeGraph(const RelationalGraph& graph, checkpoint::GraphState* state) {
  const int n = graph.num_agents();
  state->Clear();
  state->set_num_agents(n);
  state->mutable_w()->Resize(n * n, 0.0);
  for (const RelationalEdge& edge : graph.edges()) state->set_w(edge.from * n + edge.to, edge.weight);
}

StatusOr<RelationalGraph> DecodeGraph(const checkpoint::GraphState& state) {
  const int n = state.num_agents();
  if (n < 1 || state.w_size() != n * n) {
    return DataLossError("graph of " + std::to_string(n) + " agents with " + std::to_string(state.w_size()) +
                         " weights");
  }
  std::vector<RelationalEdge> edges;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (state.w(i * n + j) != 0.0) edges.push_back({i, j, state.w(i * n + j)});
    }
  }
  std::string error;
  auto graph = RelationalGraph::Create(n, std::move(edges), &error);
  if (!graph) return DataLossError("stored graph: " + error);
  return *std::move(graph);
}

int64_t CheckpointUpdates(const std::filesystem::path& file) {
  const std::string name = file.filename().string();
  const std::string prefix = kCheckpointPrefix, suffix = kCheckpointSuffix;
  if (name.size() <= prefix.size() + suffix.size() || name.compare(0, prefix.size(), prefix) != 0 ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return -1;
  }
  const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  if (digits.empty() ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return -1;
  }
  return std::stoll(digits);
}

std::filesystem::path PhasePolicyPath(const std::filesystem::path& dir, int phase) {
  return dir / ("phase-" + std::to_string(phase) + "-final.binpb");
}

CheckpointPaths CheckpointPathsFor(const std::filesystem::path& dir, int64_t updates) {
  char name[64];
  std::snprintf(name, sizeof(name), "%s%012lld%s", kCheckpointPrefix, static_cast<long long>(updates),
                kCheckpointSuffix);
  return CheckpointPathsFor(dir / name);
}

CheckpointPaths CheckpointPathsFor(const std::filesystem::path& checkpoint_file) {
  CheckpointPaths paths;
  paths.checkpoint = checkpoint_file;
  paths.sidecar = checkpoint_file.string() + ".sidecar.binpb";
  paths.replay = checkpoint_file.string() + ".replay";
  return paths;
}

Status WriteProtoFile(const google::protobuf::MessageLite& message, const std::filesystem::path& path) {
  std::string bytes;
  if (!message.SerializeToString(&bytes)) return InternalError("cannot serialise " + message.GetTypeName());
  return WriteFileAtomically(path, FrameWithChecksum(bytes));
}

Status ReadProtoFile(const std::filesystem::path& path, google::protobuf::MessageLite* message,
                     bool* verified) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return NotFoundError(path.string() + " does not exist");
  std::ifstream in(path, std::ios::binary);
  if (!in) return IoError("cannot read " + path.string() + ": " + std::strerror(errno));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) return IoError("cannot read " + path.string() + ": " + std::strerror(errno));
  StatusOr<CheckedPayload> checked = UnframeChecksummed(std::move(buffer).str());
  if (!checked.ok()) return checked.status().Annotate(path.string() + " is damaged");
  if (!message->ParseFromString(checked->payload)) {
    return DataLossError(path.string() + " is not a valid " + message->GetTypeName());
  }
  if (verified != nullptr) *verified = checked->verified;
  return Status::Ok();
}

StatusOr<std::filesystem::path> LatestCheckpoint(const std::filesystem::path& dir) {
  std::error_code ec;
  int64_t best = -1;
  std::filesystem::path best_path;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const int64_t updates = CheckpointUpdates(entry.path().filename().string());
    if (updates > best) {
      best = updates;
      best_path = entry.path();
    }
  }
  if (ec) return NotFoundError("cannot list " + dir.string() + ": " + ec.message());
  if (best < 0) return NotFoundError("no checkpoint in " + dir.string());
  return best_path;
}

StatusOr<WholeCheckpoint> NewestWholeCheckpoint(const std::filesystem::path& dir) {
  std::error_code ec;
  std::vector<std::pair<int64_t, std::filesystem::path>> found;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const int64_t updates = CheckpointUpdates(entry.path().filename().string());
    if (updates >= 0) found.emplace_back(updates, entry.path());
  }
  if (ec) return NotFoundError("cannot list " + dir.string() + ": " + ec.message());
  if (found.empty()) return NotFoundError("no checkpoint in " + dir.string());
  std::sort(found.rbegin(), found.rend());  // newest first
  WholeCheckpoint whole;
  for (const auto& [updates, file] : found) {
    const CheckpointPaths paths = CheckpointPathsFor(file);
    checkpoint::Checkpoint ckpt;
    learner::LearnerSidecar sidecar;
    Status status = ReadProtoFile(paths.checkpoint, &ckpt);
    if (status.ok()) {
      status = ReadProtoFile(paths.sidecar, &sidecar);
      if (status.code() == StatusCode::kNotFound) {
        status = DataLossError(file.string() + ": its sidecar " + paths.sidecar.filename().string() +
                               " is missing");
      }
    }
    if (status.ok() && sidecar.updates() != ckpt.counters().updates()) {
      status = DataLossError(paths.sidecar.string() + " is of another checkpoint (" +
                             std::to_string(sidecar.updates()) + " updates, the checkpoint " +
                             std::to_string(ckpt.counters().updates()) + ")");
    }
    if (status.ok()) {
      whole.checkpoint = file;
      return whole;
    }
    whole.skipped.push_back(status.message());  // names the file and why
  }
  std::string reasons;
  for (const std::string& why : whole.skipped) reasons += "\n  " + why;
  return DataLossError("no whole checkpoint in " + dir.string() + " (each of the " +
                       std::to_string(found.size()) + " is damaged):" + reasons);
}

Status PruneCheckpoints(const std::filesystem::path& dir, int keep) {
  std::error_code ec;
  std::vector<std::pair<int64_t, std::filesystem::path>> found;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const int64_t updates = CheckpointUpdates(entry.path().filename().string());
    if (updates >= 0) found.emplace_back(updates, entry.path());
  }
  if (ec) return IoError("cannot list " + dir.string() + ": " + ec.message());
  std::sort(found.begin(), found.end());
  for (size_t i = 0; i + size_t(std::max(keep, 1)) < found.size(); ++i) {
    const CheckpointPaths paths = CheckpointPathsFor(found[i].second);
    // The checkpoint goes first: a crash in between leaves orphans, never a checkpoint without sidecar.
    std::filesystem::remove(paths.checkpoint, ec);
    std::filesystem::remove(paths.sidecar, ec);
    std::filesystem::remove(paths.replay, ec);
  }
  return Status::Ok();
}

}  // namespace rqf
