// Range and cross-field checks of a resolved RunConfig, each naming the field it concerns, e.g.
//   learner.tau must be in (0, 1], got 2 (configs/x.textproto)
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"
#include "idl/config.pb.h"

namespace rqf {

// Agents of the multi-agent Ant 4x2 (one per leg): the range of agent indices in graphs and malfunctions.
inline constexpr int kAntAgents = 4;

// One problem of a config: `field` is the dotted path ("learner.tau", "schedule.event[0].at_episode"),
// `message` the complaint that follows it ("must be in (0, 1], got 2").
struct ConfigIssue {
  std::string field;
  std::string message;
};

// Every problem of `config`, in schema order; empty when it is valid.
// REQUIRES: `config` has been through ResolveDefaults (unset fields with defaults would read as 0).
std::vector<ConfigIssue> FindConfigIssues(const config::RunConfig& config);

// OK, or kInvalidArgument with one line per issue: "<field> <message> (<source_name>)".
Status ValidateRunConfig(const config::RunConfig& config, std::string_view source_name);

}  // namespace rqf
