#include "common/config/config_loader.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <optional>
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

// Fills *locations from the parser's tree for `message` (whose fields the tree describes), with paths
// under `prefix`.
void CollectLocations(const google::protobuf::Message& message, const google::protobuf::TextFormat::ParseInfoTree& tree,
                      const std::string& prefix, ConfigLocations* locations) {
  const google::protobuf::Reflection* reflection = message.GetReflection();
  std::vector<const google::protobuf::FieldDescriptor*> fields;
  reflection->ListFields(message, &fields);
  for (const google::protobuf::FieldDescriptor* field : fields) {
    const int count = field->is_repeated() ? reflection->FieldSize(message, field) : 1;
    for (int i = 0; i < count; ++i) {
      const int index = field->is_repeated() ? i : -1;
      const google::protobuf::TextFormat::ParseLocation at = tree.GetLocation(field, index);
      std::string path = prefix + field->name();
      // A repeated scalar written as [a, b] has one location for the list: name the field itself too.
      if (field->is_repeated() && at.line >= 0) locations->emplace(path, std::make_pair(at.line + 1, at.column + 1));
      if (field->is_repeated()) path += "[" + std::to_string(i) + "]";
      if (at.line >= 0) locations->emplace(path, std::make_pair(at.line + 1, at.column + 1));
      if (field->cpp_type() != google::protobuf::FieldDescriptor::CPPTYPE_MESSAGE) continue;
      const google::protobuf::TextFormat::ParseInfoTree* nested = tree.GetTreeForNested(field, index);
      if (nested == nullptr) continue;
      const google::protobuf::Message& child = field->is_repeated() ? reflection->GetRepeatedMessage(message, field, i)
                                                                      : reflection->GetMessage(message, field);
      CollectLocations(child, *nested, path + ".", locations);
    }
  }
}

// The location of `field` or of the innermost enclosing path the file sets ("a.b[1].c" -> "a.b[1]" -> "a").
std::optional<std::pair<int, int>> LocationOf(const ConfigLocations& locations, std::string field) {
  while (!field.empty()) {
    if (auto it = locations.find(field); it != locations.end()) return it->second;
    const size_t cut = field.find_last_of(".[");
    if (cut == std::string::npos) break;
    field.resize(cut);
  }
  return std::nullopt;
}

// An empty `network { hidden_sizes: [] }` parses to the same message as none written, and ResolveDefaults
// then gives the paper's widths: the file's value would be ignored without a word. The parser records where
// the list was written even when it is empty; an error there, in the parse errors' format.
Status RefuseAnEmptyHiddenSizes(const config::RunConfig& config,
                                const google::protobuf::TextFormat::ParseInfoTree& tree,
                                std::string_view source_name) {
  const google::protobuf::FieldDescriptor* network =
      config::RunConfig::descriptor()->FindFieldByName("network");
  const google::protobuf::FieldDescriptor* hidden_sizes =
      config::NetworkConfig::descriptor()->FindFieldByName("hidden_sizes");
  const google::protobuf::TextFormat::ParseInfoTree* nested = tree.GetTreeForNested(network, -1);
  if (nested == nullptr || config.network().hidden_sizes_size() > 0) return Status::Ok();
  const google::protobuf::TextFormat::ParseLocation at = nested->GetLocation(hidden_sizes, 0);
  if (at.line < 0) return Status::Ok();  // not written
  std::string widths;
  for (int width : kPaperHiddenSizes) widths += (widths.empty() ? "" : ", ") + std::to_string(width);
  return InvalidArgumentError(std::string(source_name) + ":" + std::to_string(at.line + 1) + ":" +
                              std::to_string(at.column + 1) +
                              ": error: field 'network.hidden_sizes': an empty list means the default [" +
                              widths + "]; give at least one layer width, or leave the field out");
}

}  // namespace

StatusOr<config::RunConfig> ParseRunConfig(std::string_view text, std::string_view source_name,
                                           ConfigLocations* locations) {
  config::RunConfig config;
  TextFormatErrorCollector errors(std::string(source_name), text, config::RunConfig::descriptor());
  google::protobuf::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  // Unknown fields and field numbers are rejected (the parser's defaults, stated here on purpose).
  parser.AllowUnknownField(false);
  parser.AllowFieldNumber(false);
  google::protobuf::TextFormat::ParseInfoTree tree;
  parser.WriteLocationsTo(&tree);
  const bool parsed = parser.ParseFromString(std::string(text), &config);
  if (!parsed || errors.has_errors()) {
    std::string report = errors.Report();
    if (report.empty()) report = std::string(source_name) + ": error: not a valid rqf.config.RunConfig";
    return InvalidArgumentError(std::move(report));
  }
  RQF_RETURN_IF_ERROR(RefuseAnEmptyHiddenSizes(config, tree, source_name));
  if (locations != nullptr) CollectLocations(config, tree, "", locations);
  return config;
}

StatusOr<config::RunConfig> ReadRunConfigFile(const std::filesystem::path& path, ConfigLocations* locations) {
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
  return ParseRunConfig(contents.str(), path.string(), locations);
}

StatusOr<config::RunConfig> LoadRunConfig(const std::filesystem::path& path,
                                          const std::vector<std::string>& overrides) {
  ConfigLocations locations;
  RQF_ASSIGN_OR_RETURN(config::RunConfig config, ReadRunConfigFile(path, &locations));
  RQF_RETURN_IF_ERROR(ApplyConfigOverrides(overrides, &config));
  ResolveDefaults(&config);
  const std::vector<ConfigIssue> issues = FindConfigIssues(config);
  if (issues.empty()) {
    RQF_RETURN_IF_ERROR(FindOverridesWithoutEffect(config, overrides));
    return config;
  }
  std::string message;
  for (const ConfigIssue& issue : issues) {
    // Name where the bad value came from: the last override that touched the field, else the file.
    std::string source = path.string();
    if (const auto at = LocationOf(locations, issue.field)) {
      source += ":" + std::to_string(at->first) + ":" + std::to_string(at->second);
    }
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
