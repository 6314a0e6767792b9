// RelationalGraph: the directed, weighted graph G = (V, E, W) over N agents of the RQF paper.
//
// An edge i -> j with weight w_ij in [0, 1] says how much agent i cares about agent j's action value.
// The team value is Q_team = sum_i sum_{j in E_i} w_ij Q_j = sum_j c_j Q_j with the team weight
// c_j = sum_i w_ij (agent j's weighted in-degree).
//
// A graph is valid when every edge names known agents, every weight is finite and in [0, 1], no edge
// appears twice, and at least one team weight is positive (with all c_j = 0 the team value, and so the
// loss, would be identically zero). An agent with c_j = 0 is allowed: it simply receives no gradient.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace rqf {

struct RelationalEdge {
  int from = 0;  // i: the agent that cares
  int to = 0;    // j: the agent cared about
  double weight = 1.0;
  bool operator==(const RelationalEdge&) const = default;
};

class RelationalGraph {
 public:
  // Returns the graph, or nullopt with a message in *error naming the offending edge.
  static std::optional<RelationalGraph> Create(int num_agents, std::vector<RelationalEdge> edges, std::string* error);

  // Self-loops of weight 1 only: RQF becomes a plain sum of Q values (VDN, "Mixed Q-Functionals").
  static RelationalGraph Identity(int num_agents);

  // Our reading of the paper's Fig. 1(c), whose picture is missing from the source (FACTS.md §1,
  // an assumption): every agent has a self-loop of 1 and an edge of 1 to every other agent, so
  // c_j = N for all j.
  static RelationalGraph PaperBefore(int num_agents);

  // Our reading of Fig. 1(d), "diminishing the significance of the malfunctioning agent": the graph of
  // PaperBefore, but every edge INTO agent `malfunctioning` (its self-loop included) has weight
  // `diminished_weight` (0.1 by default), so c_k = 0.1 N and c_j = N for j != k.
  // REQUIRES: 0 <= malfunctioning < num_agents.
  static RelationalGraph PaperAfter(int num_agents, int malfunctioning, double diminished_weight = 0.1);

  int num_agents() const { return num_agents_; }
  const std::vector<RelationalEdge>& edges() const { return edges_; }
  // c_j = sum_i w_ij, one per agent.
  const std::vector<double>& team_weights() const { return team_weights_; }

  // "0->0:1, 0->1:1, ..." for logs.
  std::string ToString() const;

  bool operator==(const RelationalGraph& other) const {
    return num_agents_ == other.num_agents_ && edges_ == other.edges_;
  }

 private:
  RelationalGraph(int num_agents, std::vector<RelationalEdge> edges);

  int num_agents_ = 0;
  std::vector<RelationalEdge> edges_;
  std::vector<double> team_weights_;
};

}  // namespace rqf
