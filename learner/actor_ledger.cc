#include "learner/actor_ledger.h"

#include <algorithm>

namespace rqf {

int64_t ActorLedger::OnBatch(uint64_t env_steps_before, int64_t steps) {
  const int64_t accounted_before = env_steps_accounted();
  const int64_t lost_before = env_steps_lost;
  env_steps_received += steps;
  ++batches_accepted;
  // Everything up to the end of this batch was sent; what of it has not been received was lost.
  const int64_t accounted = std::max({accounted_before, env_steps_received, int64_t(env_steps_before) + steps});
  env_steps_lost = accounted - env_steps_received;
  return std::max<int64_t>(0, env_steps_lost - lost_before);
}

void ActorLedger::OnRestart() {
  ++restarts;
  env_steps_received = 0;
  env_steps_lost = 0;
  pending_.reset();
}

int64_t ActorLedger::OnSentCount(uint64_t env_steps_sent, Clock::time_point now, Clock::duration grace) {
  const int64_t sent = int64_t(env_steps_sent);
  const int64_t accounted = env_steps_accounted();
  if (sent <= accounted) {
    pending_.reset();
    return 0;
  }
  // Resolved (what it waited for arrived), or the actor's count went back: watch the new count.
  if (pending_ && (pending_->env_steps_sent <= accounted || sent < pending_->env_steps_sent)) pending_.reset();
  if (!pending_) {
    pending_ = Pending{sent, now};
    return 0;
  }
  if (now - pending_->since < grace) return 0;
  const int64_t newly_lost = pending_->env_steps_sent - accounted;
  env_steps_lost += newly_lost;
  // Steps sent since the pending heartbeat get their own grace.
  if (sent > pending_->env_steps_sent) {
    pending_ = Pending{sent, now};
  } else {
    pending_.reset();
  }
  return newly_lost;
}

}  // namespace rqf
