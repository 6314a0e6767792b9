// The fingerprint of a team's weights that rqf-learner and rqf-replay print at the end, so that two ways of
// feeding a learner the same recording can be compared bit for bit with one number.
#pragma once

#include <cstdint>

#include "idl/params.h"

namespace rqf {

// FNV-1a 64 (offset basis 0xcbf29ce484222325, prime 0x100000001b3) over the IEEE-754 bytes, little-endian,
// of every float of params.agents()[0].values(), then agents()[1].values(), ... in order. Nothing else
// (run id, version, layer sizes) counts. The hash of no weights is the offset basis.
uint64_t WeightsHash(const Params& params);

}  // namespace rqf
