// ExperimentSchedule: what changes during a run, by the learner's global training episode count — the
// config's `schedule.event`s. At an event's at_episode the listed malfunctions start (or are repaired)
// and/or the relational graph is replaced, e.g. the paper's "at episode 30,000 agent k breaks and the
// graph becomes paper_after(k)". The schedule only keeps the position and what is in force; when to
// apply an event (e.g. after the end-of-phase test) is the learner's decision.
//
// Phase: 0 before the first event that changes a malfunction, +1 per such event applied.
//
// Thread safety: none (the learner guards it).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "common/learning/relational_graph.h"
#include "common/status.h"
#include "idl/config.pb.h"

namespace rqf {

// The graph a GraphConfig describes: a preset or an explicit edge list. kInvalidArgument if it names an
// agent outside [0, num_agents), has a bad weight, or has neither a preset nor edges.
StatusOr<RelationalGraph> GraphFromConfig(const config::GraphConfig& graph, int num_agents);

class ExperimentSchedule {
 public:
  // Resolves the initial graph and every event's graph up front, so that a bad graph is a startup error.
  // REQUIRES: `config` resolved and validated (events in non-decreasing at_episode order).
  static StatusOr<ExperimentSchedule> Create(const config::RunConfig& config, int num_agents);

  int num_events() const { return static_cast<int>(events_.size()); }
  // Index of the next event not yet applied (num_events() when all are).
  int next_event() const { return next_event_; }
  int phase() const { return phase_; }

  // True iff the next event exists and its at_episode <= global_episodes.
  bool NextEventDue(int64_t global_episodes) const;
  // The next event. REQUIRES: next_event() < num_events().
  const config::ScheduleEvent& NextEvent() const { return events_[next_event_]; }
  // True iff the next event starts or repairs a malfunction (it ends a phase).
  bool NextEventChangesMalfunctions() const;
  // Applies the next event: malfunctions, graph, phase. REQUIRES: next_event() < num_events().
  void ApplyNextEvent();

  // Replaces the graph in force from outside the schedule (a detection, learner/malfunction_watch.h); a later
  // event's graph replaces it in turn.
  void ReplaceGraph(RelationalGraph graph) { graph_ = std::move(graph); }

  // Starts (active) or repairs one agent's malfunction from outside the schedule (an operator's rqf-ctl command):
  // like an event of that one malfunction, it begins the next phase. REQUIRES: the agent is in the team.
  void ChangeMalfunction(const config::MalfunctionConfig& malfunction);

  // The graph in force (the initial one until an event replaces it).
  const RelationalGraph& graph() const { return graph_; }
  // Malfunctions in force, by agent.
  const std::map<int, config::MalfunctionConfig>& malfunctions() const { return malfunctions_; }

  // For a resumed learner. kInvalidArgument if next_event is outside [0, num_events()].
  Status Restore(int next_event, int phase, const std::vector<config::MalfunctionConfig>& malfunctions,
                 const RelationalGraph& graph);

 private:
  ExperimentSchedule(RelationalGraph initial_graph) : graph_(std::move(initial_graph)) {}

  std::vector<config::ScheduleEvent> events_;
  std::vector<std::optional<RelationalGraph>> event_graphs_;  // one per event; nullopt = graph unchanged
  int next_event_ = 0;
  int phase_ = 0;
  RelationalGraph graph_;
  std::map<int, config::MalfunctionConfig> malfunctions_;
};

}  // namespace rqf
