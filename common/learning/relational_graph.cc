#include "common/learning/relational_graph.h"

#include <cmath>
#include <cstdlib>
#include <set>
#include <utility>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

namespace rqf {

RelationalGraph::RelationalGraph(int num_agents, std::vector<RelationalEdge> edges)
    : num_agents_(num_agents), edges_(std::move(edges)), team_weights_(num_agents, 0.0) {
  for (const RelationalEdge& e : edges_) team_weights_[e.to] += e.weight;
}

std::optional<RelationalGraph> RelationalGraph::Create(int num_agents, std::vector<RelationalEdge> edges,
                                                       std::string* error) {
  auto fail = [&](std::string message) -> std::optional<RelationalGraph> {
    if (error) *error = std::move(message);
    return std::nullopt;
  };
  if (num_agents < 1) return fail(fmt::format("graph: num_agents must be >= 1, got {}", num_agents));
  std::set<std::pair<int, int>> seen;
  for (size_t k = 0; k < edges.size(); ++k) {
    const RelationalEdge& e = edges[k];
    if (e.from < 0 || e.from >= num_agents || e.to < 0 || e.to >= num_agents) {
      return fail(fmt::format("graph: edge {} ({} -> {}) names an unknown agent; agents are 0..{}", k, e.from, e.to,
                              num_agents - 1));
    }
    if (!std::isfinite(e.weight) || e.weight < 0.0 || e.weight > 1.0) {
      return fail(fmt::format("graph: edge {} ({} -> {}) has weight {}, which is not in [0, 1]", k, e.from, e.to,
                              e.weight));
    }
    if (!seen.emplace(e.from, e.to).second) {
      return fail(fmt::format("graph: edge {} ({} -> {}) appears more than once", k, e.from, e.to));
    }
  }
  RelationalGraph graph(num_agents, std::move(edges));
  double total = 0.0;
  for (double c : graph.team_weights_) total += c;
  if (total <= 0.0) {
    return fail("graph: every agent's team weight c_j = sum_i w_ij is zero, so the team value and its loss "
                "would be identically zero");
  }
  return graph;
}

RelationalGraph RelationalGraph::Identity(int num_agents) {
  std::vector<RelationalEdge> edges;
  for (int i = 0; i < num_agents; ++i) edges.push_back({i, i, 1.0});
  return RelationalGraph(num_agents, std::move(edges));
}

RelationalGraph RelationalGraph::PaperBefore(int num_agents) {
  std::vector<RelationalEdge> edges;
  for (int i = 0; i < num_agents; ++i) {
    for (int j = 0; j < num_agents; ++j) edges.push_back({i, j, 1.0});
  }
  return RelationalGraph(num_agents, std::move(edges));
}

RelationalGraph RelationalGraph::PaperAfter(int num_agents, int malfunctioning, double diminished_weight) {
  if (malfunctioning < 0 || malfunctioning >= num_agents || !(diminished_weight >= 0.0 && diminished_weight <= 1.0)) {
    spdlog::critical("RelationalGraph::PaperAfter: agent {} of {} with weight {}", malfunctioning, num_agents,
                     diminished_weight);
    std::abort();
  }
  std::vector<RelationalEdge> edges;
  for (int i = 0; i < num_agents; ++i) {
    for (int j = 0; j < num_agents; ++j) edges.push_back({i, j, j == malfunctioning ? diminished_weight : 1.0});
  }
  return RelationalGraph(num_agents, std::move(edges));
}

std::string RelationalGraph::ToString() const {
  std::string out;
  for (const RelationalEdge& e : edges_) {
    if (!out.empty()) out += ", ";
    out += fmt::format("{}->{}:{:g}", e.from, e.to, e.weight);
  }
  return out;
}

}  // namespace rqf
