#include "actor/actor_episode.h"

#include "idl/episode_report.h"

namespace rqf {

bool SendEpisodeReport(const ActorEpisode& episode, ActorSink& sink) {
  EpisodeReport report;
  report.run_id(episode.run_id);
  report.actor_id(episode.actor_id);
  report.role(episode.eval ? kRoleEval : kRoleTrain);
  report.policy_version(episode.policy_version);
  report.global_episode(-1);
  report.eval_round_id(episode.eval ? episode.eval_round_id : 0);
  report.episode_return(float(episode.episode_return));
  report.length(uint32_t(episode.length));
  report.flipped(episode.flipped);
  report.malfunction_in_force(episode.malfunction_in_force);
  report.reward_terms().stable(float(episode.stable));
  report.reward_terms().forward(float(episode.forward));
  report.reward_terms().control(float(episode.control_cost));
  report.reward_terms().flip_penalty(float(episode.flip_penalty));
  report.trajectory_xy(episode.trajectory_xy);
  return sink.Send(report);
}

}  // namespace rqf
