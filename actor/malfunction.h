// Malfunctions: what can go wrong with one agent's leg, and how it changes that leg's control.
//
// Any agent can have one at a time; several agents can be broken at once; AntEnv lets a caller switch them
// between episodes and mid-episode. The kinds:
//   none          the leg obeys its agent.
//   zero_action   (the paper's) the agent's action becomes 0 before the step; 0 is what the transition
//   records. locked_joint  the leg's hip and ankle are held at their angles at the onset; the motors are off.
//   noisy(sigma)  N(0, sigma^2) is added to each of the leg's action values, then clipped to [-1, 1].
//   inverted      the leg's action is negated (an adversarial leg, the paper's future work).
#pragma once

#include <random>
#include <string>
#include <string_view>

#include "actor/ant_layout.h"

namespace rqf {

enum class MalfunctionKind { kNone, kZeroAction, kLockedJoint, kNoisy, kInverted };

struct MalfunctionSpec {
  MalfunctionKind kind = MalfunctionKind::kNone;
  // Standard deviation of the action noise, in action units; used by kNoisy only, must be > 0 and finite.
  double sigma = 0.0;

  static MalfunctionSpec None() { return {}; }
  static MalfunctionSpec ZeroAction() { return {MalfunctionKind::kZeroAction, 0.0}; }
  static MalfunctionSpec LockedJoint() { return {MalfunctionKind::kLockedJoint, 0.0}; }
  static MalfunctionSpec Noisy(double sigma) { return {MalfunctionKind::kNoisy, sigma}; }
  static MalfunctionSpec Inverted() { return {MalfunctionKind::kInverted, 0.0}; }

  bool active() const { return kind != MalfunctionKind::kNone; }
  // Throws std::invalid_argument if sigma is invalid for kNoisy.
  void Validate() const;
  // "none", "zero_action", "locked_joint", "noisy:<sigma>", "inverted" (the same syntax Parse accepts).
  std::string ToString() const;
  // Inverse of ToString; throws std::invalid_argument with the accepted forms on anything else.
  static MalfunctionSpec Parse(std::string_view text);

  friend bool operator==(const MalfunctionSpec&, const MalfunctionSpec&) = default;
};

// The control a leg's motors receive for the agent's (already sanitised, in [-1, 1]) action under `spec`.
// `noise` is drawn from only by kNoisy. kLockedJoint gives zeros: the joints are held by AntEnv, and a motor
// pushing against the lock would only add drift.
AgentAction ApplyMalfunction(const MalfunctionSpec& spec, const AgentAction& action, std::mt19937_64& noise);

// The action the transition records: zeros under kZeroAction (the paper's rule), the agent's action otherwise
// (under locked_joint, noisy and inverted the agent does not know what happened to its leg).
AgentAction RecordedAction(const MalfunctionSpec& spec, const AgentAction& action);

}  // namespace rqf
