// Reading a RunConfig from a Protobuf text-format file and writing the resolved config of a run.
//
// The pipeline every process runs on startup is LoadRunConfig: read and parse the file (errors name the
// file, line, column and field; unknown fields are errors), apply `--set` overrides in order, resolve the
// defaults, validate. The learner then writes the result into its run directory with WriteResolvedConfig,
// and everything downstream (hash, checkpoints, recordings) uses that resolved config.
#pragma once

#include <filesystem>
#include <string>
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
StatusOr<config::RunConfig> ParseRunConfig(std::string_view text, std::string_view source_name);

// Reads and parses the file at `path` (named as given in errors). kNotFound if it does not exist,
// kIoError if it cannot be read, kInvalidArgument for parse errors.
StatusOr<config::RunConfig> ReadRunConfigFile(const std::filesystem::path& path);

// ReadRunConfigFile, then each override in order (see config_override.h), ResolveDefaults and
// ValidateRunConfig. A validation error names the file, or the override when the field was overridden.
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
