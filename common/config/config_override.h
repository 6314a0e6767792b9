// Command-line overrides of single config fields: `--set learner.batch_size=256`.
//
// An assignment is `path=value`. The path is dotted field names from RunConfig; a repeated message field
// on the way takes an index (`schedule.event[0].at_episode=20000`). The value is text-format syntax for
// the field's type, with conveniences:
//   - scalars as in a file: `learner.tau=0.005`, `learner.lockstep=true`;
//   - strings may be bare: `run.name=exp1` (or quoted: `run.name="exp 1"`);
//   - enums in any case: `learner.algorithm=iqf`, `network.activation=RELU`;
//   - a repeated field is replaced by a list: `network.hidden_sizes=[64,64]` or `network.hidden_sizes=64,64`
//     (`[]` empties it, except a list whose emptiness means its default, such as network.hidden_sizes:
//     that is refused), or one element is set by index: `network.hidden_sizes[0]=128`;
//   - a message is replaced whole: `initial_graph={preset: PAPER_AFTER agent: 2}`,
//     `schedule.event=[{at_episode: 50 malfunction {agent: 1 mode: ZERO_ACTION}}]`.
// Overrides apply before defaults are resolved and before validation, in the order given.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <google/protobuf/message.h>

#include "common/status.h"
#include "idl/config.pb.h"

namespace rqf {

// Applies one assignment to `message` (a RunConfig in practice). kInvalidArgument naming the assignment and
// the field on a malformed assignment, an unknown field (with a "did you mean"), a bad index or a value that
// does not parse as the field's type; `message` is unchanged then.
Status ApplyConfigOverride(std::string_view assignment, google::protobuf::Message* message);

// Applies each assignment in order; stops at the first error.
Status ApplyConfigOverrides(const std::vector<std::string>& assignments, google::protobuf::Message* message);

// A value the user sets must take effect or be refused: kInvalidArgument naming each of `assignments` that
// sets a field the resolved `config` does not use (learner.huber_delta without learner.loss HUBER,
// learner.top_fraction without learner.target TOP_FRACTION_MEAN, exploration.inverse_power without
// exploration.epsilon_schedule INVERSE_POWER), one line each. Only overrides are checked: a resolved config
// file writes every field, used or not.
Status FindOverridesWithoutEffect(const config::RunConfig& config, const std::vector<std::string>& assignments);

// The path part of an assignment without indices ("schedule.event.at_episode" for
// "schedule.event[0].at_episode=5"), or "" when it has no '='.
std::string OverrideFieldPath(std::string_view assignment);

}  // namespace rqf
