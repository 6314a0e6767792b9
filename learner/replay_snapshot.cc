#include "learner/replay_snapshot.h"

#include <cstring>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "common/atomic_file.h"

namespace rqf {
namespace {

constexpr char kMagic[8] = {'R', 'Q', 'F', 'R', 'E', 'P', 'L', '1'};
// 1: without successors (read as one-step data); 2: with them.
constexpr uint32_t kFormatVersion = 2;

// FNV-1a 64, fed in pieces.
class Fnv1a {
 public:
  void Add(const void* data, size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < size; ++i) hash_ = (hash_ ^ bytes[i]) * 0x100000001B3ULL;
  }
  uint64_t hash() const { return hash_; }

 private:
  uint64_t hash_ = 0xCBF29CE484222325ULL;
};

struct Header {
  char magic[8];
  uint32_t version;
  int32_t num_agents;
  int32_t obs_dim;
  int32_t action_dim;
  int64_t capacity;
  int64_t inserted;
};

}  // namespace

Status ReplaySnapshot::Write(const ReplayBuffer& replay, const std::filesystem::path& path) {
  RQF_ASSIGN_OR_RETURN(AtomicFileWriter writer, AtomicFileWriter::Open(path));
  Fnv1a checksum;
  auto append = [&](const void* data, size_t size) {
    checksum.Add(data, size);
    return writer.Append(std::string_view(static_cast<const char*>(data), size));
  };
  std::lock_guard<std::mutex> lock(replay.mu_);
  Header header{};
  std::memcpy(header.magic, kMagic, sizeof(kMagic));
  header.version = kFormatVersion;
  header.num_agents = replay.shape_.num_agents;
  header.obs_dim = replay.shape_.observation_dim;
  header.action_dim = replay.shape_.action_dim;
  header.capacity = replay.capacity_;
  header.inserted = replay.inserted_;
  RQF_RETURN_IF_ERROR(append(&header, sizeof(header)));
  const int64_t n = std::min(replay.inserted_, replay.capacity_);
  for (int j = 0; j < replay.shape_.num_agents; ++j) {
    RQF_RETURN_IF_ERROR(append(replay.observations_[j].data(), sizeof(float) * n * header.obs_dim));
    RQF_RETURN_IF_ERROR(append(replay.actions_[j].data(), sizeof(float) * n * header.action_dim));
    RQF_RETURN_IF_ERROR(append(replay.next_observations_[j].data(), sizeof(float) * n * header.obs_dim));
  }
  RQF_RETURN_IF_ERROR(append(replay.rewards_.data(), sizeof(float) * n));
  RQF_RETURN_IF_ERROR(append(replay.terminals_.data(), sizeof(float) * n));
  RQF_RETURN_IF_ERROR(append(replay.successors_.data(), sizeof(int64_t) * n));
  const uint64_t hash = checksum.hash();
  RQF_RETURN_IF_ERROR(writer.Append(std::string_view(reinterpret_cast<const char*>(&hash), sizeof(hash))));
  return writer.Commit();
}

Status ReplaySnapshot::Read(const std::filesystem::path& path, ReplayBuffer* replay) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError("cannot open replay snapshot " + path.string());
  Fnv1a checksum;
  auto read = [&](void* data, size_t size) {
    in.read(static_cast<char*>(data), std::streamsize(size));
    if (!in) return false;
    checksum.Add(data, size);
    return true;
  };
  Header header{};
  if (!read(&header, sizeof(header)) || std::memcmp(header.magic, kMagic, sizeof(kMagic)) != 0) {
    return DataLossError(path.string() + " is not a replay snapshot");
  }
  if (header.version != kFormatVersion && header.version != 1) {
    return DataLossError(path.string() + ": unknown replay snapshot version " +
                         std::to_string(header.version));
  }
  const ReplayShape& shape = replay->shape();
  if (header.capacity != replay->capacity() || header.num_agents != shape.num_agents ||
      header.obs_dim != shape.observation_dim || header.action_dim != shape.action_dim ||
      header.inserted < 0) {
    return FailedPreconditionError(
        path.string() + ": replay of capacity " + std::to_string(header.capacity) + " and shape " +
        std::to_string(header.num_agents) + "x" + std::to_string(header.obs_dim) + "x" +
        std::to_string(header.action_dim) + ", this learner's is " + std::to_string(replay->capacity()) +
        " and " + std::to_string(shape.num_agents) + "x" + std::to_string(shape.observation_dim) + "x" +
        std::to_string(shape.action_dim));
  }
  const int64_t n = std::min(header.inserted, header.capacity);
  // Read into fresh storage first, so that a corrupt file leaves the buffer as it was.
  std::vector<Matrix<float>> obs, actions, next_obs;
  Vector<float> rewards(header.capacity), terminals(header.capacity);
  rewards.setZero();
  terminals.setZero();
  bool complete = true;
  for (int j = 0; j < shape.num_agents && complete; ++j) {
    obs.emplace_back(Matrix<float>::Zero(shape.observation_dim, header.capacity));
    actions.emplace_back(Matrix<float>::Zero(shape.action_dim, header.capacity));
    next_obs.emplace_back(Matrix<float>::Zero(shape.observation_dim, header.capacity));
    complete = read(obs.back().data(), sizeof(float) * n * shape.observation_dim) &&
               read(actions.back().data(), sizeof(float) * n * shape.action_dim) &&
               read(next_obs.back().data(), sizeof(float) * n * shape.observation_dim);
  }
  complete = complete && read(rewards.data(), sizeof(float) * n) && read(terminals.data(), sizeof(float) * n);
  std::vector<int64_t> successors(size_t(header.capacity), -1);
  if (header.version >= 2) complete = complete && read(successors.data(), sizeof(int64_t) * n);
  const uint64_t computed = checksum.hash();
  uint64_t stored = 0;
  in.read(reinterpret_cast<char*>(&stored), sizeof(stored));
  if (!complete || !in) return DataLossError(path.string() + " is truncated");
  if (stored != computed) return DataLossError(path.string() + ": checksum mismatch");

  std::lock_guard<std::mutex> lock(replay->mu_);
  replay->observations_ = std::move(obs);
  replay->actions_ = std::move(actions);
  replay->next_observations_ = std::move(next_obs);
  replay->rewards_ = std::move(rewards);
  replay->terminals_ = std::move(terminals);
  replay->successors_ = std::move(successors);
  replay->inserted_ = header.inserted;
  return Status::Ok();
}

}  // namespace rqf
