// What rqf-ctl's command line asks, as the OperatorCommand it sends (idl/command.idl). Only the syntax is checked
// here (a mode's name, an edge list's form); whether agent 7 exists or a run id is right is the learner's to say.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "idl/command.h"
#include "idl/control.h"  // kMalfunction*

namespace rqf::ctl {

struct CommandArgs {
  std::string kind;   // status, malfunction, repair, graph, checkpoint, pause, resume, stop
  int agent = -1;     // --agent; -1 = not given
  std::string mode;   // --mode: zero_action, locked_joint, noisy, inverted
  double sigma = 0;   // --sigma (noisy)
  std::string preset; // --preset: identity, paper_before, paper_after
  std::string edges;  // --edges "i:j:w,i:j:w,..."
};

// kInvalidArgument naming the flag for: an unknown kind, mode or preset; --sigma with another mode than noisy or
// noisy without --sigma; --preset together with --edges, or neither for graph; a malformed --edges entry.
StatusOr<OperatorCommand> BuildCommand(const CommandArgs& args, const std::string& run_id,
                                       const std::string& command_id, const std::string& operator_name);

// "i:j:w,..." as edges. kInvalidArgument naming the entry that is not i:j:w with integers i, j and a number w.
StatusOr<std::vector<CommandEdge>> ParseEdges(const std::string& text);

}  // namespace rqf::ctl
