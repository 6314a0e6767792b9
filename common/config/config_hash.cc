#include "common/config/config_hash.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>

#include "common/config/config_defaults.h"

namespace rqf {

uint64_t Fnv1a64(std::string_view bytes) {
  constexpr uint64_t kOffsetBasis = 0xcbf29ce484222325ULL;
  constexpr uint64_t kPrime = 0x100000001b3ULL;
  uint64_t hash = kOffsetBasis;
  for (unsigned char byte : bytes) {
    hash ^= byte;
    hash *= kPrime;
  }
  return hash;
}

namespace {

// Fields added after runs and recordings of this project existed are hashed only when they are set to something
// other than their default: a config that does not use such a field keeps the hash it had, so that its
// checkpoints still resume and its recordings (tests/fixtures/) still replay.
void ClearLateFieldsAtTheirDefault(config::RunConfig* config) {
  config::LearnerConfig& learner = *config->mutable_learner();
  if (learner.malfunctioned_agent_target() == config::LearnerConfig::MalfunctionedAgent::MAX) {
    learner.clear_malfunctioned_agent_target();
  }
}

}  // namespace

uint64_t ConfigHash(const config::RunConfig& config) {
  config::RunConfig resolved = config;
  ResolveDefaults(&resolved);
  ClearLateFieldsAtTheirDefault(&resolved);
  std::string bytes;
  {
    google::protobuf::io::StringOutputStream output(&bytes);
    google::protobuf::io::CodedOutputStream coded(&output);
    coded.SetSerializationDeterministic(true);
    resolved.SerializeToCodedStream(&coded);
  }
  return Fnv1a64(bytes);
}

std::string ConfigHashHex(uint64_t hash) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex(16, '0');
  for (int i = 15; i >= 0; --i, hash >>= 4) hex[i] = kDigits[hash & 0xf];
  return hex;
}

}  // namespace rqf
