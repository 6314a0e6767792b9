// EpisodeChains: links each inserted transition to the previous step of its episode, so that the replay can
// compose n-step returns (learner/replay_buffer.h) from one-step data.
//
// Transitions of many actors (and of several environments per actor) arrive interleaved, in batches of
// consecutive steps of one environment. A step continues an episode when its observations equal, bit for
// bit, the next observations of a stored, non-terminal step of the same actor whose episode had not ended
// (truncated at the time limit or terminal): this needs no environment id on the wire, and a step after a
// reset never matches (its observations are drawn anew). Per actor, the last step of every running episode
// is remembered (at most kMaxOpenEpisodes, the oldest forgotten first).
//
// Thread safety: Insert may be called concurrently (one mutex; the replay locks itself).
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <vector>

#include "common/eigen_types.h"
#include "learner/replay_buffer.h"

namespace rqf {

class EpisodeChains {
 public:
  // More than any actor's environments.
  static constexpr size_t kMaxOpenEpisodes = 64;

  // Inserts one transition of `actor_id` into `replay`, naming its predecessor when it continues an episode
  // of that actor. Shapes as ReplayBuffer::Insert. `truncated`: the episode ended at the time limit.
  // Returns the transition's all-time replay index.
  int64_t Insert(ReplayBuffer* replay, uint32_t actor_id, const MatrixRef<float>& observations,
                 const MatrixRef<float>& actions, float reward, bool terminal, bool truncated,
                 const MatrixRef<float>& next_observations);

  // Transitions inserted with a predecessor, all-time (a diagnostic: about (L - 1) / L of all steps for
  // episodes of L steps).
  int64_t linked() const;

 private:
  mutable std::mutex mu_;
  std::map<uint32_t, std::vector<int64_t>> open_episodes_;  // per actor: all-time indices, oldest first
  int64_t linked_ = 0;
};

}  // namespace rqf
