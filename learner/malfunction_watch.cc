#include "learner/malfunction_watch.h"

#include <spdlog/spdlog.h>

#include "learner/experiment_schedule.h"

namespace rqf {

MalfunctionDetectorOptions DetectorOptionsFromConfig(const config::DetectionConfig& detection, int num_agents) {
  MalfunctionDetectorOptions options;
  options.num_agents = num_agents;
  options.threshold = detection.threshold();
  options.drift = detection.drift();
  options.warmup_episodes = detection.warmup_episodes();
  options.baseline_episodes = detection.baseline_episodes();
  options.fast_samples = detection.fast_samples();
  options.slow_samples = detection.slow_samples();
  options.min_evidence = detection.min_evidence();
  options.min_margin = detection.min_margin();
  options.strong_evidence = detection.strong_evidence();
  options.strong_episodes = detection.strong_episodes();
  options.identify_within_episodes = detection.identify_within_episodes();
  options.noise_rise = detection.noise_rise();
  return options;
}

StatusOr<std::unique_ptr<MalfunctionWatch>> MalfunctionWatch::Create(const config::DetectionConfig& detection,
                                                                     const ReplayShape& shape) {
  if (shape.observation_dim <= kAnkleVelocityIndex || shape.action_dim != 2) {
    return InvalidArgumentError("detection: needs the Ant's observation (joint velocities at 2 and 3) and 2 "
                                "actions per agent");
  }
  std::unique_ptr<MalfunctionWatch> watch(new MalfunctionWatch(detection, shape));
  // A bad graph is a startup error, not a surprise at the detection.
  for (int agent = 0; agent < shape.num_agents; ++agent) {
    if (auto graph = watch->GraphFor(agent); !graph.ok()) {
      return InvalidArgumentError("detection.graph_on_detection: " + graph.status().message());
    }
  }
  return watch;
}

StatusOr<std::pair<RelationalGraph, std::string>> MalfunctionWatch::GraphFor(int agent) const {
  config::GraphConfig graph = graph_on_detection_;
  if (!graph.has_preset() && graph.edge_size() == 0) graph.set_preset(config::GraphConfig::PAPER_AFTER);
  std::string name = "edges";
  if (graph.has_preset()) {
    if (graph.preset() == config::GraphConfig::PAPER_AFTER && !graph.has_agent()) graph.set_agent(agent);
    name = config::GraphConfig::Preset_Name(graph.preset());
    if (graph.preset() == config::GraphConfig::PAPER_AFTER) name += "(" + std::to_string(graph.agent()) + ")";
  }
  RQF_ASSIGN_OR_RETURN(RelationalGraph built, GraphFromConfig(graph, shape_.num_agents));
  return std::pair<RelationalGraph, std::string>(std::move(built), name);
}

void MalfunctionWatch::Observe(const TransitionBatch& batch) {
  const int n = shape_.num_agents, obs_dim = shape_.observation_dim, action_dim = shape_.action_dim;
  std::lock_guard<std::mutex> lock(mu_);
  for (int64_t t = 0; t < int64_t(batch.num_steps()); ++t) {
    for (int j = 0; j < n; ++j) {
      const size_t obs = size_t((t * n + j) * obs_dim), action = size_t((t * n + j) * action_dim);
      JointTransition& joint = joints_[size_t(j)];
      joint.angle = {batch.obs()[obs + kHipAngleIndex], batch.obs()[obs + kAnkleAngleIndex]};
      joint.velocity = {batch.obs()[obs + kHipVelocityIndex], batch.obs()[obs + kAnkleVelocityIndex]};
      joint.next_velocity = {batch.next_obs()[obs + kHipVelocityIndex], batch.next_obs()[obs + kAnkleVelocityIndex]};
      joint.action = {batch.actions()[action], batch.actions()[action + 1]};
    }
    detector_.OnTransition(joints_);
  }
}

void MalfunctionWatch::Readmit(int agent) {
  std::lock_guard lock(mu_);
  detector_.Readmit(agent);
}

std::optional<MalfunctionWatch::GraphSwitch> MalfunctionWatch::OnEpisode(int64_t global_episode,
                                                                          double team_return) {
  std::optional<Detection> detection;
  {
    std::lock_guard<std::mutex> lock(mu_);
    detection = detector_.OnEpisode(global_episode, team_return);
  }
  if (!detection) return std::nullopt;
  auto graph = GraphFor(detection->agent);
  if (!graph.ok()) {  // checked at Create; kept as an error rather than an abort
    spdlog::error("learner: detection of agent {}: {}", detection->agent, graph.status().ToString());
    return std::nullopt;
  }
  return GraphSwitch{*detection, std::move(graph->first), std::move(graph->second)};
}

}  // namespace rqf
