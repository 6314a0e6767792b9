#include "learner/weights_hash.h"

#include <cstring>

namespace rqf {

uint64_t WeightsHash(const Params& params) {
  uint64_t hash = 0xcbf29ce484222325ull;
  for (const AgentWeights& agent : params.agents()) {
    for (const float value : agent.values()) {
      uint32_t bits;
      std::memcpy(&bits, &value, sizeof(bits));
      for (int byte = 0; byte < 4; ++byte) {
        hash ^= (bits >> (8 * byte)) & 0xFFu;
        hash *= 0x100000001b3ull;
      }
    }
  }
  return hash;
}

}  // namespace rqf
