#include "learner/episode_chains.h"

#include <algorithm>

namespace rqf {

int64_t EpisodeChains::Insert(ReplayBuffer* replay, uint32_t actor_id, const MatrixRef<float>& observations,
                              const MatrixRef<float>& actions, float reward, bool terminal, bool truncated,
                              const MatrixRef<float>& next_observations) {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<int64_t>& open = open_episodes_[actor_id];
  int64_t predecessor = -1;
  // Newest first: the previous step of the same batch is the last one remembered.
  for (auto it = open.rbegin(); it != open.rend(); ++it) {
    if (replay->Continues(*it, observations)) {
      predecessor = *it;
      open.erase(std::next(it).base());
      break;
    }
  }
  const int64_t index = replay->Insert(observations, actions, reward, terminal, next_observations, predecessor);
  if (predecessor >= 0) ++linked_;
  if (!terminal && !truncated) {
    if (open.size() == kMaxOpenEpisodes) open.erase(open.begin());
    open.push_back(index);
  }
  return index;
}

int64_t EpisodeChains::linked() const {
  std::lock_guard<std::mutex> lock(mu_);
  return linked_;
}

}  // namespace rqf
