#include "actor/malfunction.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace rqf {

void MalfunctionSpec::Validate() const {
  if (kind == MalfunctionKind::kNoisy && !(std::isfinite(sigma) && sigma > 0.0)) {
    throw std::invalid_argument("malfunction noisy: sigma must be finite and > 0, got " +
                                std::to_string(sigma));
  }
}

std::string MalfunctionSpec::ToString() const {
  switch (kind) {
    case MalfunctionKind::kNone:
      return "none";
    case MalfunctionKind::kZeroAction:
      return "zero_action";
    case MalfunctionKind::kLockedJoint:
      return "locked_joint";
    case MalfunctionKind::kNoisy: {
      char buffer[64];
      auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), sigma);
      return "noisy:" + std::string(buffer, end);
    }
    case MalfunctionKind::kInverted:
      return "inverted";
  }
  return "unknown";
}

MalfunctionSpec MalfunctionSpec::Parse(std::string_view text) {
  if (text == "none") return None();
  if (text == "zero_action") return ZeroAction();
  if (text == "locked_joint") return LockedJoint();
  if (text == "inverted") return Inverted();
  constexpr std::string_view kNoisyPrefix = "noisy:";
  if (text.substr(0, kNoisyPrefix.size()) == kNoisyPrefix) {
    std::string_view number = text.substr(kNoisyPrefix.size());
    double sigma = 0.0;
    auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), sigma);
    if (ec == std::errc() && end == number.data() + number.size()) {
      MalfunctionSpec spec = Noisy(sigma);
      spec.Validate();
      return spec;
    }
  }
  throw std::invalid_argument("malfunction: cannot parse '" + std::string(text) +
                              "'; expected none, zero_action, locked_joint, noisy:<sigma> or inverted");
}

AgentAction ApplyMalfunction(const MalfunctionSpec& spec, const AgentAction& action, std::mt19937_64& noise) {
  switch (spec.kind) {
    case MalfunctionKind::kNone:
      return action;
    case MalfunctionKind::kZeroAction:
    case MalfunctionKind::kLockedJoint:
      return AgentAction{};
    case MalfunctionKind::kNoisy: {
      std::normal_distribution<double> gaussian(0.0, spec.sigma);
      AgentAction out;
      for (int j = 0; j < kActionDim; ++j) {
        out[j] = static_cast<float>(std::clamp(action[j] + gaussian(noise), -1.0, 1.0));
      }
      return out;
    }
    case MalfunctionKind::kInverted:
      return AgentAction{-action[0], -action[1]};
  }
  return action;
}

AgentAction RecordedAction(const MalfunctionSpec& spec, const AgentAction& action) {
  return spec.kind == MalfunctionKind::kZeroAction ? AgentAction{} : action;
}

}  // namespace rqf
