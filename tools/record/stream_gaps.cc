#include "tools/record/stream_gaps.h"

namespace rqf {

void StreamGaps::Observe(uint32_t actor, uint64_t sequence_number, uint64_t env_steps_before, uint32_t num_steps) {
  auto [it, first] = actors_.try_emplace(actor);
  Actor& a = it->second;
  const bool restarted = !first && sequence_number == 0 && a.next_sequence > 0;
  if (restarted) {
    ++a.restarts;
    a.next_sequence = 0;
    a.env_steps_end = 0;
  }
  if (sequence_number >= a.next_sequence) {
    const int64_t missed = int64_t(sequence_number - a.next_sequence);
    if (missed > 0) {
      (a.batches_seen == 0 || restarted ? a.missed_at_start : a.missed_inside) += missed;
      // The env steps between what was seen and this batch: known when the actor counts them, from its start or
      // from the end of a batch whose count was known.
      const bool from_known = a.batches_seen == 0 || restarted || a.env_steps_end > 0;
      if (from_known && env_steps_before > a.env_steps_end) {
        a.missed_env_steps += int64_t(env_steps_before - a.env_steps_end);
      }
    }
    a.next_sequence = sequence_number + 1;
    if (env_steps_before > 0 || sequence_number == 0) a.env_steps_end = env_steps_before + num_steps;
  } else {
    ++a.repeated;
  }
  ++a.batches_seen;
}

int64_t StreamGaps::missed_batches() const {
  int64_t n = 0;
  for (const auto& [id, a] : actors_) n += a.missed_at_start + a.missed_inside;
  return n;
}

int64_t StreamGaps::missed_env_steps() const {
  int64_t n = 0;
  for (const auto& [id, a] : actors_) n += a.missed_env_steps;
  return n;
}

std::string StreamGaps::Describe() const {
  std::string text;
  for (const auto& [id, a] : actors_) {
    if (a.missed_at_start + a.missed_inside == 0) continue;
    if (!text.empty()) text += "; ";
    text += "actor " + std::to_string(id) + ": ";
    if (a.missed_at_start > 0) text += std::to_string(a.missed_at_start) + " batches missed before its first recorded one";
    if (a.missed_at_start > 0 && a.missed_inside > 0) text += ", ";
    if (a.missed_inside > 0) text += std::to_string(a.missed_inside) + " batches missed between recorded ones";
    if (a.missed_env_steps > 0) text += " (" + std::to_string(a.missed_env_steps) + " env steps)";
  }
  return text;
}

}  // namespace rqf
