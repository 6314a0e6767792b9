// Resolving a RunConfig's defaults: after ResolveDefaults every field that has a default is explicit, so
// the resolved config says everything the run used, whatever the schema's defaults become later.
#pragma once

#include "idl/config.pb.h"

namespace rqf {

// Creates every top-level section; fills every unset field that declares `[default = ...]` in
// idl/config.proto, in every message present (schedule events and edges included); and fills the
// defaults a proto cannot declare: network.hidden_sizes = [256, 256, 256] when empty, action_maximizer =
// random_search when neither method is chosen, initial_graph = preset PAPER_BEFORE when it has neither a
// preset nor edges. Fields documented "no default" stay unset (ValidateRunConfig reports the required
// ones). Idempotent.
void ResolveDefaults(config::RunConfig* config);

// The paper's hidden layer widths, the default of network.hidden_sizes.
inline constexpr int kPaperHiddenSizes[] = {256, 256, 256};

}  // namespace rqf
