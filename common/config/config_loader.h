// Reading a RunConfig from a Protobuf text-format file and writing the resolved config of a run.
//
// The pipeline every process runs on startup is LoadRunConfig: read and parse the file (errors name the
// file, line, column and field; unknown fields are errors), apply `--set` overrides in order, resolve the
// defaults, validate. The learner then writes the result into its run directory with WriteResolvedConfig,
// and everything downstream (hash, checkpoints, recordings) uses that resolved config.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <string_view>
#include <vector>

#include "common/status.h"
#include "idl/config.pb.h"

namespace rqf {

// File name of the resolved config inside a run directory.
inline constexpr std::string_view kResolvedConfigFileName = "config.textproto";

// Parses text-format `text`; errors are kInvalidArgument with one paragraph per parse error, each
// "<source_name>:<line>:<col>: error: field '<path>': <message>" plus the source line and a caret.
// Nothing is resolved or validated.
// Where each field set in a text-format file was written: field path with indices (as ConfigIssue names it,
// e.g. "learner.batch_size", "schedule.event[0].at_episode") -> (line, column), both 1-based.
using ConfigLocations = std::map<std::string, std::pair<int, int>>;

StatusOr<config::RunConfig> ParseRunConfig(std::string_view text, std::string_view source_name,
                                           ConfigLocations* locations = nullptr);

// Reads and parses the file at `path` (named as given in errors). kNotFound if it does not exist,
// kIoError if it cannot be read, kInvalidArgument for parse errors.
StatusOr<config::RunConfig> ReadRunConfigFile(const std::filesystem::path& path,
                                              ConfigLocations* locations = nullptr);

// ReadRunConfigFile, then each override in order (see config_override.h), ResolveDefaults and
// ValidateRunConfig. A validation error names the file with the line and column of the field (or of the
// innermost message around it that the file sets), or the override when the field was overridden.
StatusOr<config::RunConfig> LoadRunConfig(const std::filesystem::path& path,
                                          const std::vector<std::string>& overrides = {});

// Text format of `config` with a comment header that gives its hash; ParseRunConfig reads it back.
std::string FormatRunConfig(const config::RunConfig& config);

// `<run.root_dir>/<run.name>`.
std::filesystem::path RunDirectory(const config::RunConfig& config);

// Writes FormatRunConfig(config) to `<run_dir>/config.textproto` atomically, creating `run_dir` if needed.
// REQUIRES: `config` resolved (the file must say everything the run used).
Status WriteResolvedConfig(const config::RunConfig& config, const std::filesystem::path& run_dir);

}  // namespace rqf
