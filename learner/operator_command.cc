#include "learner/operator_command.h"

#include <cmath>
#include <string>

#include <spdlog/fmt/fmt.h>

#include "idl/control.h"
#include "learner/experiment_schedule.h"

namespace rqf {
namespace {

std::string AgentRange(int num_agents) { return "[0, " + std::to_string(num_agents - 1) + "]"; }

StatusOr<config::MalfunctionConfig::Mode> ModeOfWire(uint8_t mode) {
  switch (mode) {
    case kMalfunctionZeroAction:
      return config::MalfunctionConfig::ZERO_ACTION;
    case kMalfunctionLockedJoint:
      return config::MalfunctionConfig::LOCKED_JOINT;
    case kMalfunctionActionNoise:
      return config::MalfunctionConfig::NOISY;
    case kMalfunctionInverted:
      return config::MalfunctionConfig::INVERTED;
  }
  return InvalidArgumentError("malfunction mode " + std::to_string(mode) +
                              " is not one of zero_action (1), locked_joint (2), noisy (3), inverted (4)");
}

}  // namespace

const char* ReplyResultName(uint8_t result) {
  switch (result) {
    case kReplyApplied:
      return "applied";
    case kReplyDuplicate:
      return "duplicate";
    case kReplyRejected:
      return "rejected";
    case kReplyFailed:
      return "failed";
  }
  return "unknown";
}

std::string_view CommandKindName(uint8_t kind) {
  switch (kind) {
    case kCommandStatus:
      return "status";
    case kCommandMalfunction:
      return "malfunction";
    case kCommandRepair:
      return "repair";
    case kCommandGraph:
      return "graph";
    case kCommandCheckpoint:
      return "checkpoint";
    case kCommandPause:
      return "pause";
    case kCommandResume:
      return "resume";
    case kCommandStop:
      return "stop";
  }
  return "unknown";
}

std::string OperatorRequest::Describe() const {
  switch (kind) {
    case Kind::kStatus:
      return "status";
    case Kind::kMalfunction: {
      std::string text = fmt::format("malfunction agent {} {}", malfunction.agent(),
                                     config::MalfunctionConfig::Mode_Name(malfunction.mode()));
      if (malfunction.mode() == config::MalfunctionConfig::NOISY) text += fmt::format(" sigma {:g}", malfunction.sigma());
      return text;
    }
    case Kind::kRepair:
      return fmt::format("repair agent {}", malfunction.agent());
    case Kind::kGraph:
      return "graph " + graph_name;
    case Kind::kCheckpoint:
      return "checkpoint";
    case Kind::kPause:
      return "pause";
    case Kind::kResume:
      return "resume";
    case Kind::kStop:
      return "stop";
  }
  return "unknown";
}

StatusOr<OperatorRequest> ParseOperatorCommand(const OperatorCommand& command, std::string_view run_id,
                                               int num_agents) {
  if (command.run_id() != run_id) {
    return InvalidArgumentError("the command is for run '" + command.run_id() + "', this learner runs '" +
                                std::string(run_id) + "'");
  }
  if (command.command_id().empty()) return InvalidArgumentError("the command has no command_id");
  const int agent = command.agent();
  const bool has_agent = agent != -1;
  auto check_agent = [&]() -> Status {
    if (agent < 0 || agent >= num_agents) {
      return InvalidArgumentError(has_agent ? "agent " + std::to_string(agent) + " is not an agent of this team " +
                                                  AgentRange(num_agents)
                                            : "the command needs an agent in " + AgentRange(num_agents));
    }
    return Status::Ok();
  };
  auto no_agent = [&](std::string_view kind) -> Status {
    if (has_agent) return InvalidArgumentError(std::string(kind) + " takes no agent (got agent " + std::to_string(agent) + ")");
    return Status::Ok();
  };

  OperatorRequest request;
  switch (command.kind()) {
    case kCommandStatus:
    case kCommandCheckpoint:
    case kCommandPause:
    case kCommandResume:
    case kCommandStop:
      RQF_RETURN_IF_ERROR(no_agent(CommandKindName(command.kind())));
      request.kind = command.kind() == kCommandStatus       ? OperatorRequest::Kind::kStatus
                     : command.kind() == kCommandCheckpoint ? OperatorRequest::Kind::kCheckpoint
                     : command.kind() == kCommandPause      ? OperatorRequest::Kind::kPause
                     : command.kind() == kCommandResume     ? OperatorRequest::Kind::kResume
                                                            : OperatorRequest::Kind::kStop;
      return request;
    case kCommandMalfunction: {
      RQF_RETURN_IF_ERROR(check_agent());
      RQF_ASSIGN_OR_RETURN(config::MalfunctionConfig::Mode mode, ModeOfWire(command.mode()));
      request.kind = OperatorRequest::Kind::kMalfunction;
      request.malfunction.set_agent(agent);
      request.malfunction.set_mode(mode);
      request.malfunction.set_active(true);
      if (mode == config::MalfunctionConfig::NOISY) {
        if (!std::isfinite(command.sigma()) || command.sigma() <= 0) {
          return InvalidArgumentError(fmt::format("noisy needs a sigma > 0, got {:g}", command.sigma()));
        }
        request.malfunction.set_sigma(command.sigma());
      }
      return request;
    }
    case kCommandRepair:
      RQF_RETURN_IF_ERROR(check_agent());
      request.kind = OperatorRequest::Kind::kRepair;
      request.malfunction.set_agent(agent);
      request.malfunction.set_active(false);
      return request;
    case kCommandGraph: {
      config::GraphConfig graph;
      switch (command.graph_preset()) {
        case kGraphPresetEdges:
          RQF_RETURN_IF_ERROR(no_agent("a graph of edges"));
          if (command.graph_edges().empty()) return InvalidArgumentError("a graph command needs a preset or edges");
          for (const CommandEdge& wire : command.graph_edges()) {
            if (!std::isfinite(wire.w()) || wire.w() < 0 || wire.w() > 1) {
              return InvalidArgumentError(fmt::format("edge {}:{} has weight {:g}; weights are in [0, 1]", wire.i(),
                                                      wire.j(), wire.w()));
            }
            if (wire.i() >= uint32_t(num_agents) || wire.j() >= uint32_t(num_agents)) {
              return InvalidArgumentError(fmt::format("edge {}:{} names an agent outside the team {}", wire.i(),
                                                      wire.j(), AgentRange(num_agents)));
            }
            config::GraphEdge* edge = graph.add_edge();
            edge->set_i(int32_t(wire.i()));
            edge->set_j(int32_t(wire.j()));
            edge->set_w(wire.w());
          }
          request.graph_name = "edges";
          break;
        case kGraphPresetIdentity:
          RQF_RETURN_IF_ERROR(no_agent("IDENTITY"));
          graph.set_preset(config::GraphConfig::IDENTITY);
          request.graph_name = "IDENTITY";
          break;
        case kGraphPresetPaperBefore:
          RQF_RETURN_IF_ERROR(no_agent("PAPER_BEFORE"));
          graph.set_preset(config::GraphConfig::PAPER_BEFORE);
          request.graph_name = "PAPER_BEFORE";
          break;
        case kGraphPresetPaperAfter:
          RQF_RETURN_IF_ERROR(check_agent());
          graph.set_preset(config::GraphConfig::PAPER_AFTER);
          graph.set_agent(agent);
          request.graph_name = "PAPER_AFTER(" + std::to_string(agent) + ")";
          break;
        default:
          return InvalidArgumentError("graph preset " + std::to_string(command.graph_preset()) +
                                      " is not one of edges (0), IDENTITY (1), PAPER_BEFORE (2), PAPER_AFTER (3)");
      }
      StatusOr<RelationalGraph> built = GraphFromConfig(graph, num_agents);
      if (!built.ok()) return built.status();
      request.kind = OperatorRequest::Kind::kGraph;
      request.graph = std::move(built).value();
      return request;
    }
  }
  return InvalidArgumentError("command kind " + std::to_string(command.kind()) + " is unknown");
}

const CommandLedger::Entry* CommandLedger::Find(const std::string& command_id) const {
  auto it = replies_.find(command_id);
  return it == replies_.end() ? nullptr : &it->second;
}

void CommandLedger::Remember(const CommandReply& reply, const std::string& request) {
  if (!replies_.emplace(reply.command_id(), Entry{reply, request}).second) return;
  order_.push_back(reply.command_id());
  while (order_.size() > capacity_) {
    replies_.erase(order_.front());
    order_.pop_front();
  }
}

}  // namespace rqf
