#include "tools/record/recording_convert.h"

#include <algorithm>
#include <string>

namespace rqf {
namespace {

template <typename Repeated, typename Vector>
void CopyInto(const Vector& from, Repeated* to) {
  to->Reserve(int(from.size()));
  for (const auto& value : from) to->Add(value);
}

template <typename Repeated, typename Vector>
void CopyOut(const Repeated& from, Vector* to) {
  to->assign(from.begin(), from.end());
}

// An enumeration value of a recording as the wire type's octet.
StatusOr<uint8_t> Octet(int value, const char* field) {
  if (value < 0 || value > 255) {
    return DataLossError(std::string("recorded ") + field + " " + std::to_string(value) +
                         " does not fit the wire type's octet");
  }
  return uint8_t(value);
}

}  // namespace

recording::TransitionBatch ToRecording(const TransitionBatch& batch) {
  recording::TransitionBatch out;
  out.set_run_id(batch.run_id());
  out.set_config_hash(batch.config_hash());
  out.set_actor_id(batch.actor_id());
  out.set_sequence_number(batch.sequence_number());
  out.set_env_steps_before(batch.env_steps_before());
  out.set_policy_version(batch.policy_version());
  out.set_num_agents(batch.num_agents());
  out.set_obs_dim(batch.obs_dim());
  out.set_action_dim(batch.action_dim());
  out.set_num_steps(batch.num_steps());
  CopyInto(batch.obs(), out.mutable_obs());
  CopyInto(batch.actions(), out.mutable_actions());
  CopyInto(batch.team_reward(), out.mutable_team_reward());
  CopyInto(batch.terminal(), out.mutable_terminal());
  CopyInto(batch.truncated(), out.mutable_truncated());
  CopyInto(batch.next_obs(), out.mutable_next_obs());
  return out;
}

StatusOr<TransitionBatch> FromRecording(const recording::TransitionBatch& batch) {
  TransitionBatch out;
  out.run_id(batch.run_id());
  out.config_hash(batch.config_hash());
  out.actor_id(batch.actor_id());
  out.sequence_number(batch.sequence_number());
  out.env_steps_before(batch.env_steps_before());
  out.policy_version(batch.policy_version());
  out.num_agents(batch.num_agents());
  out.obs_dim(batch.obs_dim());
  out.action_dim(batch.action_dim());
  out.num_steps(batch.num_steps());
  CopyOut(batch.obs(), &out.obs());
  CopyOut(batch.actions(), &out.actions());
  CopyOut(batch.team_reward(), &out.team_reward());
  CopyOut(batch.terminal(), &out.terminal());
  CopyOut(batch.truncated(), &out.truncated());
  CopyOut(batch.next_obs(), &out.next_obs());
  return out;
}

recording::EpisodeReport ToRecording(const EpisodeReport& report) {
  recording::EpisodeReport out;
  out.set_run_id(report.run_id());
  out.set_actor_id(report.actor_id());
  // proto3 enumerations are open: a role the learner rejects is kept as its number.
  out.set_role(static_cast<recording::ActorRole>(report.role()));
  out.set_policy_version(report.policy_version());
  out.set_global_episode(report.global_episode());
  out.set_eval_round_id(report.eval_round_id());
  out.set_episode_return(report.episode_return());
  out.set_length(report.length());
  out.set_flipped(report.flipped());
  out.set_malfunction_in_force(report.malfunction_in_force());
  recording::RewardTerms* terms = out.mutable_reward_terms();
  terms->set_stable(report.reward_terms().stable());
  terms->set_forward(report.reward_terms().forward());
  terms->set_control(report.reward_terms().control());
  terms->set_flip_penalty(report.reward_terms().flip_penalty());
  CopyInto(report.trajectory_xy(), out.mutable_trajectory_xy());
  return out;
}

StatusOr<EpisodeReport> FromRecording(const recording::EpisodeReport& report) {
  EpisodeReport out;
  out.run_id(report.run_id());
  out.actor_id(report.actor_id());
  RQF_ASSIGN_OR_RETURN(out.role(), Octet(report.role(), "episode role"));
  out.policy_version(report.policy_version());
  out.global_episode(report.global_episode());
  out.eval_round_id(report.eval_round_id());
  out.episode_return(report.episode_return());
  out.length(report.length());
  out.flipped(report.flipped());
  out.malfunction_in_force(report.malfunction_in_force());
  out.reward_terms().stable(report.reward_terms().stable());
  out.reward_terms().forward(report.reward_terms().forward());
  out.reward_terms().control(report.reward_terms().control());
  out.reward_terms().flip_penalty(report.reward_terms().flip_penalty());
  CopyOut(report.trajectory_xy(), &out.trajectory_xy());
  return out;
}

recording::ControlState ToRecording(const Control& control) {
  recording::ControlState out;
  out.set_run_id(control.run_id());
  out.set_config_hash(control.config_hash());
  out.set_phase(static_cast<recording::Phase>(control.phase()));
  out.set_global_episodes(control.global_episodes());
  out.set_global_env_steps(control.global_env_steps());
  out.set_epsilon(control.epsilon());
  for (const GraphEdge& edge : control.graph_edges()) {
    recording::GraphEdge* e = out.add_graph_edges();
    e->set_i(edge.i());
    e->set_j(edge.j());
    e->set_w(edge.w());
  }
  for (const Malfunction& malfunction : control.malfunctions()) {
    recording::Malfunction* m = out.add_malfunctions();
    m->set_agent(malfunction.agent());
    m->set_mode(static_cast<recording::MalfunctionMode>(malfunction.mode()));
    m->set_sigma(malfunction.sigma());
  }
  out.set_rate_limited(control.rate_limited());
  for (const InsertCredit& credit : control.insert_credit()) {
    recording::InsertCredit* c = out.add_insert_credit();
    c->set_actor_id(credit.actor_id());
    c->set_env_steps_allowed(credit.env_steps_allowed());
    c->set_env_steps_received(credit.env_steps_received());
    c->set_env_steps_lost(credit.env_steps_lost());
  }
  recording::EvalRequest* request = out.mutable_eval_request();
  request->set_round_id(control.eval_request().round_id());
  request->set_pinned_version(control.eval_request().pinned_version());
  request->set_episodes(control.eval_request().episodes());
  out.set_stop(control.stop());
  out.set_episode_reports(control.episode_reports());
  return out;
}

StatusOr<Control> FromRecording(const recording::ControlState& control) {
  Control out;
  out.run_id(control.run_id());
  out.config_hash(control.config_hash());
  RQF_ASSIGN_OR_RETURN(out.phase(), Octet(control.phase(), "control phase"));
  out.global_episodes(control.global_episodes());
  out.global_env_steps(control.global_env_steps());
  out.epsilon(control.epsilon());
  for (const recording::GraphEdge& e : control.graph_edges()) {
    GraphEdge edge;
    edge.i(e.i());
    edge.j(e.j());
    edge.w(e.w());
    out.graph_edges().push_back(edge);
  }
  for (const recording::Malfunction& m : control.malfunctions()) {
    Malfunction malfunction;
    malfunction.agent(m.agent());
    RQF_ASSIGN_OR_RETURN(malfunction.mode(), Octet(m.mode(), "malfunction mode"));
    malfunction.sigma(m.sigma());
    out.malfunctions().push_back(malfunction);
  }
  out.rate_limited(control.rate_limited());
  for (const recording::InsertCredit& c : control.insert_credit()) {
    InsertCredit credit;
    credit.actor_id(c.actor_id());
    credit.env_steps_allowed(c.env_steps_allowed());
    credit.env_steps_received(c.env_steps_received());
    credit.env_steps_lost(c.env_steps_lost());
    out.insert_credit().push_back(credit);
  }
  out.eval_request().round_id(control.eval_request().round_id());
  out.eval_request().pinned_version(control.eval_request().pinned_version());
  out.eval_request().episodes(control.eval_request().episodes());
  out.stop(control.stop());
  out.episode_reports(control.episode_reports());
  return out;
}

recording::OperatorCommand ToRecording(const OperatorCommand& command) {
  recording::OperatorCommand out;
  out.set_run_id(command.run_id());
  out.set_command_id(command.command_id());
  out.set_operator_name(command.operator_name());
  out.set_kind(command.kind());
  out.set_agent(command.agent());
  out.set_mode(command.mode());
  out.set_sigma(command.sigma());
  out.set_graph_preset(command.graph_preset());
  for (const CommandEdge& e : command.graph_edges()) {
    recording::GraphEdge* edge = out.add_graph_edges();
    edge->set_i(e.i());
    edge->set_j(e.j());
    edge->set_w(e.w());
  }
  return out;
}

StatusOr<OperatorCommand> FromRecording(const recording::OperatorCommand& command) {
  OperatorCommand out;
  out.run_id(command.run_id());
  out.command_id(command.command_id());
  out.operator_name(command.operator_name());
  RQF_ASSIGN_OR_RETURN(out.kind(), Octet(int(std::min<uint32_t>(command.kind(), 256)), "command kind"));
  out.agent(command.agent());
  RQF_ASSIGN_OR_RETURN(out.mode(), Octet(int(std::min<uint32_t>(command.mode(), 256)), "command mode"));
  out.sigma(command.sigma());
  RQF_ASSIGN_OR_RETURN(out.graph_preset(),
                       Octet(int(std::min<uint32_t>(command.graph_preset(), 256)), "command graph preset"));
  for (const recording::GraphEdge& e : command.graph_edges()) {
    CommandEdge edge;
    edge.i(e.i());
    edge.j(e.j());
    edge.w(e.w());
    out.graph_edges().push_back(edge);
  }
  return out;
}

}  // namespace rqf
