#include "common/config/config_validator.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <set>
#include <utility>

#include "common/config/name_suggestion.h"

namespace rqf {
namespace {

using config::GraphConfig;
using config::MalfunctionConfig;

// Shortest text that reads back as `value` ("2", "0.0001", "inf").
std::string FormatNumber(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}
std::string FormatNumber(int64_t value) { return std::to_string(value); }
std::string FormatNumber(int32_t value) { return std::to_string(value); }

bool IsNameChar(char c, std::string_view extra) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
         extra.find(c) != std::string_view::npos;
}

// Collects issues with helpers for the common shapes of rule.
class Checker {
 public:
  void Add(std::string field, std::string message) {
    issues_.push_back({std::move(field), std::move(message)});
  }

  // lo <= value <= hi for integers.
  template <typename Int>
  void IntInRange(const std::string& field, Int value, int64_t lo, int64_t hi) {
    if (value < lo || value > hi) {
      Add(field,
          "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + FormatNumber(value));
    }
  }
  template <typename Int>
  void IntAtLeast(const std::string& field, Int value, int64_t lo) {
    if (value < lo) Add(field, "must be >= " + std::to_string(lo) + ", got " + FormatNumber(value));
  }

  // A finite double inside an interval; `lo_open`/`hi_open` exclude the bound. An infinite bound is open.
  void DoubleInRange(const std::string& field, double value, double lo, bool lo_open, double hi,
                     bool hi_open) {
    const bool ok =
        std::isfinite(value) && (lo_open ? value > lo : value >= lo) && (hi_open ? value < hi : value <= hi);
    if (ok) return;
    std::string interval = lo_open ? "(" : "[";
    interval += std::isinf(lo) ? "-inf" : FormatNumber(lo);
    interval += ", ";
    interval += std::isinf(hi) ? "inf" : FormatNumber(hi);
    interval += hi_open ? ")" : "]";
    Add(field, "must be in " + interval + ", got " + FormatNumber(value));
  }
  void Finite(const std::string& field, double value) {
    if (!std::isfinite(value)) Add(field, "must be a finite number, got " + FormatNumber(value));
  }

  std::vector<ConfigIssue> Take() { return std::move(issues_); }

 private:
  std::vector<ConfigIssue> issues_;
};

constexpr double kInf = std::numeric_limits<double>::infinity();

void CheckAgent(Checker& check, const std::string& field, bool present, int32_t agent) {
  if (!present) {
    check.Add(field, "must be set (an agent index in [0, " + std::to_string(kAntAgents - 1) + "])");
  } else {
    check.IntInRange(field, agent, 0, kAntAgents - 1);
  }
}

// A graph must say something: a preset or edges, not both (the initial graph has PAPER_BEFORE by default).
void CheckGraph(Checker& check, const std::string& prefix, const GraphConfig& graph) {
  if (graph.has_preset() && graph.edge_size() > 0) {
    check.Add(prefix, "has both a preset and edges; give one of them");
  } else if (!graph.has_preset() && graph.edge_size() == 0) {
    check.Add(prefix, "needs a preset (" + EnumValueNames(*GraphConfig::Preset_descriptor()) + ") or edges");
  }
  if (graph.has_preset() && graph.preset() == GraphConfig::PAPER_AFTER) {
    CheckAgent(check, prefix + ".agent", graph.has_agent(), graph.agent());
  } else if (graph.has_agent()) {
    check.Add(prefix + ".agent", "is only used with preset PAPER_AFTER");
  }
  std::set<std::pair<int, int>> seen;
  for (int k = 0; k < graph.edge_size(); ++k) {
    const config::GraphEdge& edge = graph.edge(k);
    const std::string at = prefix + ".edge[" + std::to_string(k) + "]";
    CheckAgent(check, at + ".i", edge.has_i(), edge.i());
    CheckAgent(check, at + ".j", edge.has_j(), edge.j());
    check.DoubleInRange(at + ".w", edge.w(), 0, false, 1, false);
    if (edge.has_i() && edge.has_j() && !seen.insert({edge.i(), edge.j()}).second) {
      check.Add(at, "repeats the edge (" + std::to_string(edge.i()) + ", " + std::to_string(edge.j()) + ")");
    }
  }
}

void CheckRun(Checker& check, const config::RunSection& run) {
  if (run.name().empty() || run.name() == "." || run.name() == ".." ||
      !std::all_of(run.name().begin(), run.name().end(), [](char c) { return IsNameChar(c, "._-"); })) {
    check.Add("run.name",
              "must be a non-empty name of letters, digits, '.', '_' and '-', got '" + run.name() + "'");
  }
  if (run.root_dir().empty()) check.Add("run.root_dir", "must not be empty");
}

void CheckEnv(Checker& check, const config::EnvConfig& env) {
  check.DoubleInRange("env.ctrl_cost_weight", env.ctrl_cost_weight(), 0, false, kInf, true);
  check.IntAtLeast("env.episode_steps", env.episode_steps(), 1);
  check.IntInRange("env.frame_skip", env.frame_skip(), 1, 1000);
  check.DoubleInRange("env.reset_noise", env.reset_noise(), 0, false, kInf, true);
  check.Finite("env.stable_reward", env.stable_reward());
  check.DoubleInRange("env.flip_penalty", env.flip_penalty(), 0, false, kInf, true);
  if (env.has_asset_dir() && env.asset_dir().empty()) {
    check.Add("env.asset_dir", "must not be empty when set (leave it out for the built-in model)");
  }
}

void CheckNetwork(Checker& check, const config::RunConfig& config) {
  const config::NetworkConfig& network = config.network();
  if (network.hidden_sizes_size() == 0)
    check.Add("network.hidden_sizes", "must list at least one layer width");
  for (int k = 0; k < network.hidden_sizes_size(); ++k) {
    check.IntInRange("network.hidden_sizes[" + std::to_string(k) + "]", network.hidden_sizes(k), 1, 65536);
  }
  check.IntInRange("network.basis_order", network.basis_order(), 1, 8);

  const config::ActionMaximizerConfig& maximizer = config.action_maximizer();
  switch (maximizer.method_case()) {
    case config::ActionMaximizerConfig::kRandomSearch:
      check.IntAtLeast("action_maximizer.random_search.num_samples", maximizer.random_search().num_samples(),
                       1);
      break;
    case config::ActionMaximizerConfig::kExactQuadratic:
      if (network.basis() != config::POLYNOMIAL || network.basis_order() != 2) {
        check.Add(
            "action_maximizer.exact_quadratic",
            "needs the quadratic polynomial Q: network.basis POLYNOMIAL with network.basis_order 2, got " +
                config::BasisFamily_Name(network.basis()) + " of order " +
                std::to_string(network.basis_order()));
      }
      break;
    case config::ActionMaximizerConfig::METHOD_NOT_SET:
      check.Add("action_maximizer", "needs a method: random_search or exact_quadratic");
      break;
  }
  if (config.learner().target() == config::LearnerConfig::TOP_FRACTION_MEAN &&
      maximizer.method_case() != config::ActionMaximizerConfig::kRandomSearch) {
    check.Add("learner.target", "TOP_FRACTION_MEAN averages the random search's samples: it needs "
                                "action_maximizer.random_search");
  }
}

void CheckLearner(Checker& check, const config::LearnerConfig& learner) {
  check.IntAtLeast("learner.batch_size", learner.batch_size(), 1);
  if (learner.replay_capacity() < learner.batch_size()) {
    check.Add("learner.replay_capacity", "must be >= learner.batch_size (" +
                                             std::to_string(learner.batch_size()) + "), got " +
                                             std::to_string(learner.replay_capacity()));
  } else if (learner.warmup_env_steps() < learner.batch_size() ||
             learner.warmup_env_steps() > learner.replay_capacity()) {
    check.Add("learner.warmup_env_steps", "must be in [learner.batch_size, learner.replay_capacity] = [" +
                                              std::to_string(learner.batch_size()) + ", " +
                                              std::to_string(learner.replay_capacity()) + "], got " +
                                              std::to_string(learner.warmup_env_steps()));
  }
  check.DoubleInRange("learner.learning_rate", learner.learning_rate(), 0, true, 1, false);
  check.DoubleInRange("learner.adam_beta1", learner.adam_beta1(), 0, false, 1, true);
  check.DoubleInRange("learner.adam_beta2", learner.adam_beta2(), 0, false, 1, true);
  check.DoubleInRange("learner.adam_epsilon", learner.adam_epsilon(), 0, true, kInf, true);
  check.DoubleInRange("learner.tau", learner.tau(), 0, true, 1, false);
  check.DoubleInRange("learner.gamma", learner.gamma(), 0, false, 1, true);
  check.IntAtLeast("learner.env_steps_per_update", learner.env_steps_per_update(), 1);
  check.IntAtLeast("learner.publish_every_updates", learner.publish_every_updates(), 1);
  check.IntAtLeast("learner.checkpoint_every_updates", learner.checkpoint_every_updates(), 0);
  if (learner.lockstep() && learner.asynchronous()) {
    check.Add("learner.asynchronous",
              "cannot be true together with learner.lockstep (lockstep schedules updates by insert count)");
  }
  check.IntAtLeast("learner.rate_limiter_tolerance_env_steps", learner.rate_limiter_tolerance_env_steps(), 1);
  // A qualifying field is checked whatever the choice it qualifies: a bad value is refused, never kept
  // unseen until someone switches the choice (its default is valid; an override that has no effect is
  // refused by FindOverridesWithoutEffect).
  check.DoubleInRange("learner.huber_delta", learner.huber_delta(), 0, true, kInf, true);
  check.DoubleInRange("learner.top_fraction", learner.top_fraction(), 0, true, 1, false);
  check.DoubleInRange("learner.max_gradient_norm", learner.max_gradient_norm(), 0, false, kInf, true);
  check.DoubleInRange("learner.reward_clip", learner.reward_clip(), 0, false, kInf, true);
  check.DoubleInRange("learner.reward_scale", learner.reward_scale(), 0, true, kInf, true);
  check.IntInRange("learner.n_step", learner.n_step(), 1, 100);
  check.DoubleInRange("learner.team_weight_mean", learner.team_weight_mean(), 0, false, kInf, true);
  check.DoubleInRange("learner.share_loss_weight", learner.share_loss_weight(), 0, false, kInf, true);
}

void CheckExploration(Checker& check, const config::ExplorationConfig& exploration) {
  check.DoubleInRange("exploration.epsilon_start", exploration.epsilon_start(), 0, false, 1, false);
  if (std::isfinite(exploration.epsilon_start())) {
    check.DoubleInRange("exploration.epsilon_end", exploration.epsilon_end(), 0, false,
                        std::clamp(exploration.epsilon_start(), 0.0, 1.0), false);
  }
  check.IntAtLeast("exploration.epsilon_decay_episodes", exploration.epsilon_decay_episodes(), 0);
  check.DoubleInRange("exploration.gaussian_sigma", exploration.gaussian_sigma(), 0, false, kInf, true);
  check.DoubleInRange("exploration.inverse_power", exploration.inverse_power(), 0, true, kInf, true);
}

void CheckSchedule(Checker& check, const config::RunConfig& config) {
  int64_t previous_episode = 0;
  for (int e = 0; e < config.schedule().event_size(); ++e) {
    const config::ScheduleEvent& event = config.schedule().event(e);
    const std::string at = "schedule.event[" + std::to_string(e) + "]";
    if (!event.has_at_episode()) {
      check.Add(at + ".at_episode", "must be set (the global training episode of the event)");
    } else {
      if (event.at_episode() < 0 || event.at_episode() >= config.total_training_episodes()) {
        check.Add(at + ".at_episode", "must be in [0, total_training_episodes) = [0, " +
                                          std::to_string(config.total_training_episodes()) + "), got " +
                                          std::to_string(event.at_episode()));
      } else if (event.at_episode() < previous_episode) {
        check.Add(at + ".at_episode", "must not be before the previous event's (" +
                                          std::to_string(previous_episode) + "), got " +
                                          std::to_string(event.at_episode()));
      }
      previous_episode = std::max(previous_episode, event.at_episode());
    }
    if (event.malfunction_size() == 0 && !event.has_graph()) {
      check.Add(at, "changes nothing: give a malfunction and/or a graph");
    }
    std::set<int> agents;
    for (int m = 0; m < event.malfunction_size(); ++m) {
      const MalfunctionConfig& malfunction = event.malfunction(m);
      const std::string field = at + ".malfunction[" + std::to_string(m) + "]";
      CheckAgent(check, field + ".agent", malfunction.has_agent(), malfunction.agent());
      if (malfunction.has_agent() && !agents.insert(malfunction.agent()).second) {
        check.Add(field + ".agent",
                  "names agent " + std::to_string(malfunction.agent()) + " twice in one event");
      }
      if (malfunction.active() && !malfunction.has_mode()) {
        check.Add(field + ".mode", "must be set for an active malfunction (" +
                                       EnumValueNames(*MalfunctionConfig::Mode_descriptor()) + ")");
      }
      if (malfunction.active() && malfunction.mode() == MalfunctionConfig::NOISY) {
        check.DoubleInRange(field + ".sigma", malfunction.sigma(), 0, true, kInf, true);
      }
    }
    if (event.has_graph()) CheckGraph(check, at + ".graph", event.graph());
  }
}

void CheckEvaluationAndActors(Checker& check, const config::RunConfig& config) {
  const config::EvaluationConfig& evaluation = config.evaluation();
  check.IntAtLeast("evaluation.every_episodes", evaluation.every_episodes(), 0);
  check.IntAtLeast("evaluation.episodes_per_round", evaluation.episodes_per_round(), 1);
  if (evaluation.trajectories_to_keep() < 0 ||
      evaluation.trajectories_to_keep() > evaluation.episodes_per_round()) {
    check.Add("evaluation.trajectories_to_keep", "must be in [0, evaluation.episodes_per_round] = [0, " +
                                                     std::to_string(evaluation.episodes_per_round()) +
                                                     "], got " +
                                                     std::to_string(evaluation.trajectories_to_keep()));
  }
  check.IntAtLeast("evaluation.final_test_episodes", evaluation.final_test_episodes(), 0);
  if (!(evaluation.stalled_round_timeout_s() > 0)) {
    check.Add("evaluation.stalled_round_timeout_s",
              "must be > 0, got " + std::to_string(evaluation.stalled_round_timeout_s()));
  }

  const config::ActorsConfig& actors = config.actors();
  check.IntInRange("actors.num_train_actors", actors.num_train_actors(), 1, 1024);
  check.IntInRange("actors.envs_per_actor", actors.envs_per_actor(), 1, 1024);
  const bool evaluates = evaluation.every_episodes() > 0 || evaluation.final_test_episodes() > 0;
  if (evaluates && actors.num_eval_actors() < 1) {
    check.Add(
        "actors.num_eval_actors",
        "must be >= 1 while evaluation is on (evaluation.every_episodes or final_test_episodes > 0), got " +
            std::to_string(actors.num_eval_actors()));
  } else {
    check.IntInRange("actors.num_eval_actors", actors.num_eval_actors(), 0, 1024);
  }
  if (actors.steps_per_batch() < 1 || actors.steps_per_batch() > config.env().episode_steps()) {
    check.Add("actors.steps_per_batch", "must be in [1, env.episode_steps] = [1, " +
                                            std::to_string(config.env().episode_steps()) + "], got " +
                                            std::to_string(actors.steps_per_batch()));
  }
}

void CheckTransport(Checker& check, const config::TransportConfig& transport) {
  check.IntInRange("transport.domain_id", transport.domain_id(), 0, 232);
  const std::string& prefix = transport.topic_prefix();
  if (prefix.empty() || prefix.front() == '/' || prefix.back() == '/' ||
      prefix.find("//") != std::string::npos ||
      !std::all_of(prefix.begin(), prefix.end(), [](char c) { return IsNameChar(c, "_/"); })) {
    check.Add("transport.topic_prefix",
              "must be letters, digits, '_' and inner single '/', got '" + prefix + "'");
  }
  if (transport.has_discovery_server()) {
    const std::string& server = transport.discovery_server();
    if (transport.profile() != config::TransportConfig::MULTIHOST) {
      check.Add("transport.discovery_server", "is only used with transport.profile MULTIHOST");
    }
    const size_t colon = server.rfind(':');
    int port = 0;
    const bool port_ok =
        colon != std::string::npos &&
        std::from_chars(server.data() + colon + 1, server.data() + server.size(), port).ptr ==
            server.data() + server.size() &&
        colon + 1 < server.size() && port >= 1 && port <= 65535;
    if (colon == std::string::npos || colon == 0 || !port_ok) {
      check.Add("transport.discovery_server",
                "must be host:port with port in [1, 65535], got '" + server + "'");
    }
  }
}

// The detector's options, and a graph_on_detection whose PAPER_AFTER takes the agent the detector names.
void CheckDetection(Checker& check, const config::DetectionConfig& detection) {
  if (detection.has_graph_on_detection()) {
    const std::string prefix = "detection.graph_on_detection";
    GraphConfig graph = detection.graph_on_detection();
    if (graph.has_preset() && graph.preset() == GraphConfig::PAPER_AFTER) {
      if (graph.has_agent()) {
        check.Add(prefix + ".agent", "must be left out: PAPER_AFTER takes the agent the detector names");
      }
      graph.set_agent(0);  // any agent: the rest of the graph is checked as written
    }
    CheckGraph(check, prefix, graph);
  }
  check.DoubleInRange("detection.threshold", detection.threshold(), 0, true, kInf, true);
  check.DoubleInRange("detection.drift", detection.drift(), 0, false, kInf, true);
  check.IntAtLeast("detection.warmup_episodes", detection.warmup_episodes(), 1);
  check.DoubleInRange("detection.baseline_episodes", detection.baseline_episodes(), 1, false, kInf, true);
  check.DoubleInRange("detection.fast_samples", detection.fast_samples(), 1, false, kInf, true);
  if (!(detection.slow_samples() > detection.fast_samples())) {
    check.Add("detection.slow_samples", "must be > detection.fast_samples (" +
                                            std::to_string(detection.fast_samples()) + "), got " +
                                            std::to_string(detection.slow_samples()));
  }
  check.DoubleInRange("detection.min_evidence", detection.min_evidence(), 1, false, kInf, true);
  check.DoubleInRange("detection.min_margin", detection.min_margin(), 1, false, kInf, true);
  if (!(detection.strong_evidence() >= detection.min_evidence())) {
    check.Add("detection.strong_evidence", "must be >= detection.min_evidence (" +
                                               std::to_string(detection.min_evidence()) + "), got " +
                                               std::to_string(detection.strong_evidence()));
  }
  check.IntAtLeast("detection.strong_episodes", detection.strong_episodes(), 1);
  check.IntAtLeast("detection.identify_within_episodes", detection.identify_within_episodes(), 1);
  check.DoubleInRange("detection.noise_rise", detection.noise_rise(), 0, true, kInf, true);
}

}  // namespace

std::vector<ConfigIssue> FindConfigIssues(const config::RunConfig& config) {
  Checker check;
  CheckRun(check, config.run());
  CheckEnv(check, config.env());
  CheckNetwork(check, config);
  CheckLearner(check, config.learner());
  CheckExploration(check, config.exploration());
  CheckGraph(check, "initial_graph", config.initial_graph());
  check.IntAtLeast("total_training_episodes", config.total_training_episodes(), 1);
  CheckSchedule(check, config);
  CheckEvaluationAndActors(check, config);
  CheckTransport(check, config.transport());
  CheckDetection(check, config.detection());
  return check.Take();
}

Status ValidateRunConfig(const config::RunConfig& config, std::string_view source_name) {
  const std::vector<ConfigIssue> issues = FindConfigIssues(config);
  if (issues.empty()) return Status::Ok();
  std::string message;
  for (const ConfigIssue& issue : issues) {
    if (!message.empty()) message += '\n';
    message += issue.field + " " + issue.message + " (" + std::string(source_name) + ")";
  }
  return InvalidArgumentError(std::move(message));
}

}  // namespace rqf
