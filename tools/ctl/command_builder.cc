#include "tools/ctl/command_builder.h"

#include <cerrno>
#include <cstdlib>
#include <map>
#include <sstream>

namespace rqf::ctl {
namespace {

bool ParseNumber(const std::string& text, double* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *value = std::strtod(text.c_str(), &end);
  return errno == 0 && end == text.c_str() + text.size();
}

bool ParseIndex(const std::string& text, uint32_t* value) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos || text.size() > 9) return false;
  *value = uint32_t(std::stoul(text));
  return true;
}

}  // namespace

StatusOr<std::vector<CommandEdge>> ParseEdges(const std::string& text) {
  std::vector<CommandEdge> edges;
  std::stringstream entries(text);
  for (std::string entry; std::getline(entries, entry, ',');) {
    std::vector<std::string> parts;
    std::stringstream fields(entry);
    for (std::string part; std::getline(fields, part, ':');) parts.push_back(part);
    uint32_t i = 0, j = 0;
    double w = 0;
    if (parts.size() != 3 || !ParseIndex(parts[0], &i) || !ParseIndex(parts[1], &j) || !ParseNumber(parts[2], &w)) {
      return InvalidArgumentError("--edges: '" + entry + "' is not i:j:w (agents i and j, weight w), e.g. 0:1:0.5");
    }
    CommandEdge edge;
    edge.i(i);
    edge.j(j);
    edge.w(float(w));
    edges.push_back(edge);
  }
  if (edges.empty()) return InvalidArgumentError("--edges: no edge given");
  return edges;
}

StatusOr<OperatorCommand> BuildCommand(const CommandArgs& args, const std::string& run_id,
                                       const std::string& command_id, const std::string& operator_name) {
  static const std::map<std::string, uint8_t> kinds = {
      {"status", kCommandStatus},     {"malfunction", kCommandMalfunction}, {"repair", kCommandRepair},
      {"graph", kCommandGraph},       {"checkpoint", kCommandCheckpoint},   {"pause", kCommandPause},
      {"resume", kCommandResume},     {"stop", kCommandStop}};
  static const std::map<std::string, uint8_t> modes = {{"zero_action", kMalfunctionZeroAction},
                                                       {"locked_joint", kMalfunctionLockedJoint},
                                                       {"noisy", kMalfunctionActionNoise},
                                                       {"inverted", kMalfunctionInverted}};
  static const std::map<std::string, uint8_t> presets = {{"identity", kGraphPresetIdentity},
                                                         {"paper_before", kGraphPresetPaperBefore},
                                                         {"paper_after", kGraphPresetPaperAfter}};
  const auto kind = kinds.find(args.kind);
  if (kind == kinds.end()) return InvalidArgumentError("unknown command '" + args.kind + "'");
  OperatorCommand command;
  command.run_id(run_id);
  command.command_id(command_id);
  command.operator_name(operator_name);
  command.kind(kind->second);
  command.agent(args.agent);
  command.mode(kMalfunctionNone);
  command.graph_preset(kGraphPresetEdges);
  if (kind->second == kCommandMalfunction) {
    const auto mode = modes.find(args.mode);
    if (mode == modes.end()) {
      return InvalidArgumentError("--mode '" + args.mode + "' is not zero_action, locked_joint, noisy or inverted");
    }
    command.mode(mode->second);
    if (mode->second == kMalfunctionActionNoise) {
      if (!(args.sigma > 0)) return InvalidArgumentError("--mode noisy needs --sigma > 0");
      command.sigma(float(args.sigma));
    } else if (args.sigma != 0) {
      return InvalidArgumentError("--sigma is for --mode noisy only");
    }
  }
  if (kind->second == kCommandGraph) {
    if (args.preset.empty() == args.edges.empty()) {
      return InvalidArgumentError("graph needs either --preset or --edges (not both)");
    }
    if (!args.preset.empty()) {
      const auto preset = presets.find(args.preset);
      if (preset == presets.end()) {
        return InvalidArgumentError("--preset '" + args.preset + "' is not identity, paper_before or paper_after");
      }
      command.graph_preset(preset->second);
    } else {
      RQF_ASSIGN_OR_RETURN(std::vector<CommandEdge> edges, ParseEdges(args.edges));
      command.graph_edges(std::move(edges));
    }
  }
  return command;
}

}  // namespace rqf::ctl
