// The config hash: a 64-bit fingerprint of a run's resolved config, carried by every sample, checkpoint
// and recording so that data of a differently configured run is recognised and rejected.
//
// It is FNV-1a (64-bit) over protobuf's deterministic binary serialization of the config after
// ResolveDefaults, so a file that writes a default explicitly and one that leaves it out hash alike, and
// a config survives load -> save -> load with its hash. Every field counts, the run name and the
// transport included. The hash depends on the schema's field numbers: adding a field with a default
// changes the hash of every config (deliberately: the resolved config then says more).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "idl/config.pb.h"

namespace rqf {

// The hash of `config` with its defaults resolved (a copy is resolved; `config` itself may be either).
uint64_t ConfigHash(const config::RunConfig& config);

// 16 lowercase hex digits, e.g. "9f3a0c2d11e4b7a8".
std::string ConfigHashHex(uint64_t hash);

// FNV-1a 64 of raw bytes (exposed for tests and for fingerprints of other data).
uint64_t Fnv1a64(std::string_view bytes);

}  // namespace rqf
