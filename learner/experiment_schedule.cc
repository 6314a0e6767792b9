#include "learner/experiment_schedule.h"

#include <string>

#include <spdlog/spdlog.h>

namespace rqf {

StatusOr<RelationalGraph> GraphFromConfig(const config::GraphConfig& graph, int num_agents) {
  if (graph.has_preset()) {
    switch (graph.preset()) {
      case config::GraphConfig::IDENTITY:
        return RelationalGraph::Identity(num_agents);
      case config::GraphConfig::PAPER_BEFORE:
        return RelationalGraph::PaperBefore(num_agents);
      case config::GraphConfig::PAPER_AFTER:
        if (!graph.has_agent() || graph.agent() < 0 || graph.agent() >= num_agents) {
          return InvalidArgumentError("graph preset PAPER_AFTER needs an agent in [0, " +
                                      std::to_string(num_agents - 1) + "]");
        }
        return RelationalGraph::PaperAfter(num_agents, graph.agent());
    }
    return InvalidArgumentError("unknown graph preset " + std::to_string(int(graph.preset())));
  }
  if (graph.edge_size() == 0) return InvalidArgumentError("graph has neither a preset nor edges");
  std::vector<RelationalEdge> edges;
  for (const config::GraphEdge& edge : graph.edge()) edges.push_back({edge.i(), edge.j(), edge.w()});
  std::string error;
  auto created = RelationalGraph::Create(num_agents, std::move(edges), &error);
  if (!created) return InvalidArgumentError("graph: " + error);
  return *std::move(created);
}

StatusOr<ExperimentSchedule> ExperimentSchedule::Create(const config::RunConfig& config, int num_agents) {
  auto initial = GraphFromConfig(config.initial_graph(), num_agents);
  if (!initial.ok()) return initial.status().Annotate("initial_graph");
  ExperimentSchedule schedule(std::move(initial).value());
  for (int e = 0; e < config.schedule().event_size(); ++e) {
    const config::ScheduleEvent& event = config.schedule().event(e);
    if (e > 0 && event.at_episode() < config.schedule().event(e - 1).at_episode()) {
      return InvalidArgumentError("schedule.event[" + std::to_string(e) +
                                  "].at_episode is before the previous event's");
    }
    for (const config::MalfunctionConfig& m : event.malfunction()) {
      if (m.agent() < 0 || m.agent() >= num_agents) {
        return InvalidArgumentError("schedule.event[" + std::to_string(e) + "].malfunction.agent " +
                                    std::to_string(m.agent()) + " is not an agent");
      }
    }
    schedule.events_.push_back(event);
    if (event.has_graph()) {
      auto graph = GraphFromConfig(event.graph(), num_agents);
      if (!graph.ok()) return graph.status().Annotate("schedule.event[" + std::to_string(e) + "].graph");
      schedule.event_graphs_.emplace_back(std::move(graph).value());
    } else {
      schedule.event_graphs_.emplace_back(std::nullopt);
    }
  }
  return schedule;
}

bool ExperimentSchedule::NextEventDue(int64_t global_episodes) const {
  return next_event_ < num_events() && events_[next_event_].at_episode() <= global_episodes;
}

bool ExperimentSchedule::NextEventChangesMalfunctions() const {
  return next_event_ < num_events() && events_[next_event_].malfunction_size() > 0;
}

void ExperimentSchedule::ApplyNextEvent() {
  const config::ScheduleEvent& event = events_[next_event_];
  for (const config::MalfunctionConfig& m : event.malfunction()) {
    if (m.active()) {
      malfunctions_[m.agent()] = m;
    } else {
      malfunctions_.erase(m.agent());
    }
  }
  if (event.malfunction_size() > 0) ++phase_;
  if (event_graphs_[next_event_]) graph_ = *event_graphs_[next_event_];
  spdlog::info("learner: schedule event {} at episode {}: {} malfunction(s) in force, phase {}, graph {}",
               next_event_, event.at_episode(), malfunctions_.size(), phase_, graph_.ToString());
  ++next_event_;
}

void ExperimentSchedule::ChangeMalfunction(const config::MalfunctionConfig& malfunction) {
  if (malfunction.active()) {
    malfunctions_[malfunction.agent()] = malfunction;
  } else {
    malfunctions_.erase(malfunction.agent());
  }
  ++phase_;
}

Status ExperimentSchedule::Restore(int next_event, int phase,
                                   const std::vector<config::MalfunctionConfig>& malfunctions,
                                   const RelationalGraph& graph) {
  if (next_event < 0 || next_event > num_events()) {
    return InvalidArgumentError("schedule position " + std::to_string(next_event) + " outside [0, " +
                                std::to_string(num_events()) + "]");
  }
  if (graph.num_agents() != graph_.num_agents()) {
    return InvalidArgumentError("graph of " + std::to_string(graph.num_agents()) + " agents, expected " +
                                std::to_string(graph_.num_agents()));
  }
  next_event_ = next_event;
  phase_ = phase;
  graph_ = graph;
  malfunctions_.clear();
  for (const config::MalfunctionConfig& m : malfunctions) malfunctions_[m.agent()] = m;
  return Status::Ok();
}

}  // namespace rqf
