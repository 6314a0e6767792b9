// OperatorCommand (idl/command.idl) checked against the run it reaches: what an operator's rqf-ctl asks of a
// running learner, as the learner acts on it. Pure: no DDS, no engine; LearnerEngine::ApplyCommand applies the
// request, and the CommandLedger keeps each command id's reply so that a retransmission is applied once.
//
// Thread safety: none (the engine guards the ledger).
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "common/learning/relational_graph.h"
#include "common/status.h"
#include "idl/command.h"
#include "idl/config.pb.h"

namespace rqf {

struct OperatorRequest {
  enum class Kind { kStatus, kMalfunction, kRepair, kGraph, kCheckpoint, kPause, kResume, kStop };
  Kind kind = Kind::kStatus;
  // kMalfunction: agent, mode, sigma, active = true. kRepair: agent, active = false.
  config::MalfunctionConfig malfunction;
  // kGraph: the graph and its name ("PAPER_AFTER(2)", "IDENTITY", "edges").
  std::optional<RelationalGraph> graph;
  std::string graph_name;

  // "malfunction agent 1 NOISY sigma 0.3", "graph PAPER_AFTER(2)", "pause", ...: for logs and events.csv.
  std::string Describe() const;
};

// "applied", "duplicate", "rejected", "failed" (kReply*); "unknown" for any other value.
const char* ReplyResultName(uint8_t result);

// "status", "malfunction", ...; "unknown" for any other value.
std::string_view CommandKindName(uint8_t kind);

// The request `command` makes of the run `run_id` with `num_agents` agents. kInvalidArgument, with a message an
// operator can act on, for: another run's id, an empty command id, an unknown kind, an agent outside
// [0, num_agents), an unknown or absent malfunction mode, a noise sigma that is not finite and > 0, an agent given
// to a command that takes none, a graph whose preset is unknown or whose edges are invalid (a weight outside
// [0, 1], an agent outside the team, a pair twice).
StatusOr<OperatorRequest> ParseOperatorCommand(const OperatorCommand& command, std::string_view run_id,
                                               int num_agents);

// The replies sent so far, by command id: the newest `capacity` are kept (an rqf-ctl retransmits for seconds,
// not for hundreds of commands).
class CommandLedger {
 public:
  explicit CommandLedger(size_t capacity = 1024) : capacity_(capacity) {}

  struct Entry {
    CommandReply reply;   // the first reply to the command id
    std::string request;  // OperatorRequest::Describe() of the command it answered
  };

  // The first reply to `command_id` and the request it answered, if it was seen.
  const Entry* Find(const std::string& command_id) const;
  void Remember(const CommandReply& reply, const std::string& request);

 private:
  size_t capacity_;
  std::map<std::string, Entry> replies_;
  std::deque<std::string> order_;  // oldest first
};

}  // namespace rqf
