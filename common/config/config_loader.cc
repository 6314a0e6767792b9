#include "common/config/config_loader.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include <google/protobuf/text_format.h>

#include "common/atomic_file.h"
#include "common/config/config_defaults.h"
#include "common/config/config_hash.h"
#include "common/config/config_override.h"
#include "common/config/config_validator.h"
#include "common/config/text_format_errors.h"

namespace rqf {
namespace {

// "schedule.event[0].at_episode" -> "schedule.event.at_episode".
std::string WithoutIndices(std::string_view path) {
  std::string plain;
  bool in_index = false;
  for (char c : path) {
    if (c == '[')
      in_index = true;
    else if (c == ']')
      in_index = false;
    else if (!in_index)
      plain += c;
  }
  return plain;
}

// True iff `inner` is `outer` or lies inside it ("learner.tau" is inside "learner").
bool PathWithin(const std::string& inner, const std::string& outer) {
  return inner == outer || (inner.size() > outer.size() && inner.compare(0, outer.size(), outer) == 0 &&
                            inner[outer.size()] == '.');
}

}  // namespace

StatusOr<config::RunConfig> ParseRunConfig(std::string_view text, std::string_view source_name) {
  config::RunConfig config;
  TextFormatErrorCollector errors(std::string(source_name), text, config::RunConfig::descriptor());
  google::protobuf::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  // Unknown fields and field numbers are rejected (the parser's defaults, stated here on purpose).
  parser.AllowUnknownField(false);
  parser.AllowFieldNumber(false);
  const bool parsed = parser.ParseFromString(std::string(text), &config);
  if (!parsed || errors.has_errors()) {
    std::string report = errors.Report();
    if (report.empty()) report = std::string(source_name) + ": error: not a valid rqf.config.RunConfig";
    return InvalidArgumentError(std::move(report));
  }
  return config;
}

StatusOr<config::RunConfig> ReadRunConfigFile(const std::filesystem::path& path) {
  std::error_code error;
  if (!std::filesystem::exists(path, error)) {
    return NotFoundError("config file '" + path.string() + "' does not exist");
  }
  if (std::filesystem::is_directory(path, error)) {
    return InvalidArgumentError("config file '" + path.string() + "' is a folder");
  }
  std::ifstream input(path, std::ios::binary);
  if (!input) return IoError("cannot open config file '" + path.string() + "': " + std::strerror(errno));
  std::ostringstream contents;
  contents << input.rdbuf();
  if (input.bad()) return IoError("cannot read config file '" + path.string() + "'");
  return ParseRunConfig(contents.str(), path.string());
}

StatusOr<config::RunConfig> LoadRunConfig(const std::filesystem::path& path,
                                          const std::vector<std::string>& overrides) {
  RQF_ASSIGN_OR_RETURN(config::RunConfig config, ReadRunConfigFile(path));
  RQF_RETURN_IF_ERROR(ApplyConfigOverrides(overrides, &config));
  ResolveDefaults(&config);
  const std::vector<ConfigIssue> issues = FindConfigIssues(config);
  if (issues.empty()) return config;
  std::string message;
  for (const ConfigIssue& issue : issues) {
    // Name where the bad value came from: the last override that touched the field, else the file.
    std::string source = path.string();
    const std::string field = WithoutIndices(issue.field);
    for (const std::string& assignment : overrides) {
      const std::string overridden = OverrideFieldPath(assignment);
      if (PathWithin(field, overridden) || PathWithin(overridden, field)) source = "--set " + assignment;
    }
    if (!message.empty()) message += '\n';
    message += issue.field + " " + issue.message + " (" + source + ")";
  }
  return InvalidArgumentError(std::move(message));
}

std::string FormatRunConfig(const config::RunConfig& config) {
  google::protobuf::TextFormat::Printer printer;
  printer.SetUseShortRepeatedPrimitives(true);
  std::string body;
  printer.PrintToString(config, &body);
  std::string text = "# proto-file: idl/config.proto\n# proto-message: rqf.config.RunConfig\n";
  text += "# config_hash: " + ConfigHashHex(ConfigHash(config)) + "\n\n";
  text += body;
  return text;
}

std::filesystem::path RunDirectory(const config::RunConfig& config) {
  return std::filesystem::path(config.run().root_dir()) / config.run().name();
}

Status WriteResolvedConfig(const config::RunConfig& config, const std::filesystem::path& run_dir) {
  std::error_code error;
  std::filesystem::create_directories(run_dir, error);
  if (error) return IoError("create run directory '" + run_dir.string() + "': " + error.message());
  return WriteFileAtomically(run_dir / kResolvedConfigFileName, FormatRunConfig(config));
}

}  // namespace rqf
