#include "learner/learner_metrics.h"

#include <string>

#include <spdlog/spdlog.h>

#include "common/atomic_file.h"

namespace rqf {
namespace {

std::vector<std::string> TrainColumns() {
  return {"global_episode", "actor",       "return",    "length",         "flipped",
          "r_stable",       "r_forward",   "r_control", "r_flip_penalty", "epsilon",
          "policy_version", "malfunction", "phase"};
}

// global_episode: the training episode the round fell due at (where Fig. 2 plots it); weights_episode: the
// training episodes when its pinned weights version was published (the episode the measured policy is of;
// later than global_episode for a round issued again with newer weights, -1 if unknown). weights_episode
// came last and later: a run started before it keeps its eval.csv without it.
std::vector<std::string> EvalColumns(bool with_weights_episode = true) {
  std::vector<std::string> columns{"round",  "global_episode",  "version",     "episodes",   "mean_return", "ci95",
                                   "stddev", "stable_fraction", "mean_length", "final_test", "phase"};
  if (with_weights_episode) columns.push_back("weights_episode");
  return columns;
}

std::vector<std::string> LearnerColumns(int num_agents, const std::vector<std::string>& reasons) {
  std::vector<std::string> columns{"updates", "env_steps",   "replay_size", "loss",
                                   "mean_q",  "mean_abs_td", "grad_norm"};
  for (int j = 0; j < num_agents; ++j) columns.push_back("c_" + std::to_string(j));
  for (int j = 0; j < num_agents; ++j) columns.push_back("q_" + std::to_string(j));
  for (int j = 0; j < num_agents; ++j) columns.push_back("target_max_" + std::to_string(j));
  for (int j = 0; j < num_agents; ++j) columns.push_back("greedy_a2_" + std::to_string(j));
  for (int j = 0; j < num_agents; ++j) columns.push_back("greedy_sat_" + std::to_string(j));
  for (int j = 0; j < num_agents; ++j) columns.push_back("applied_" + std::to_string(j));
  for (const char* c : {"updates_per_s", "policy_lag", "weights_version", "rejected_total"})
    columns.push_back(c);
  for (const std::string& reason : reasons) columns.push_back("rejected_" + reason);
  return columns;
}

std::string Int(int64_t v) { return std::to_string(v); }

}  // namespace

StatusOr<LearnerMetrics> LearnerMetrics::Open(const std::filesystem::path& run_dir, int num_agents,
                                              const std::vector<std::string>& reject_reasons) {
  std::error_code ec;
  std::filesystem::create_directories(run_dir / "trajectories", ec);
  if (ec) return IoError("cannot create " + (run_dir / "trajectories").string() + ": " + ec.message());
  RQF_ASSIGN_OR_RETURN(CsvWriter train, CsvWriter::Open(run_dir / "train.csv", TrainColumns()));
  auto eval = CsvWriter::Open(run_dir / "eval.csv", EvalColumns());
  bool eval_weights_episode = true;
  if (!eval.ok()) {
    // A resumed run whose eval.csv was begun without the column: it goes on without it.
    auto old = CsvWriter::Open(run_dir / "eval.csv", EvalColumns(/*with_weights_episode=*/false));
    if (!old.ok()) return eval.status();
    spdlog::warn("{}: begun without the weights_episode column; its rows go on without it",
                 (run_dir / "eval.csv").string());
    eval = std::move(old);
    eval_weights_episode = false;
  }
  RQF_ASSIGN_OR_RETURN(CsvWriter learner,
                       CsvWriter::Open(run_dir / "learner.csv", LearnerColumns(num_agents, reject_reasons)));
  LearnerMetrics metrics(run_dir, std::move(train), std::move(eval).value(), std::move(learner), reject_reasons);
  metrics.eval_weights_episode_ = eval_weights_episode;
  return metrics;
}

Status LearnerMetrics::AppendTrain(const TrainEpisodeRow& row) {
  RQF_RETURN_IF_ERROR(train_.AppendRow(
      {Int(row.global_episode), Int(row.actor), CsvNumber(row.episode_return), Int(row.length),
       row.flipped ? "1" : "0", CsvNumber(row.r_stable), CsvNumber(row.r_forward), CsvNumber(row.r_control),
       CsvNumber(row.r_flip_penalty), CsvNumber(row.epsilon), Int(int64_t(row.policy_version)),
       row.malfunction ? "1" : "0", Int(row.phase)}));
  const auto now = std::chrono::steady_clock::now();
  if (now - last_train_flush_ >= flush_interval_) {
    last_train_flush_ = now;
    return train_.Flush();
  }
  return Status::Ok();
}

Status LearnerMetrics::AppendEval(const EvalRoundResult& result) {
  const EvalRoundRequest& r = result.request;
  std::vector<std::string> row{Int(int64_t(r.round_id)),  Int(r.global_episode),        Int(int64_t(r.pinned_version)),
                               Int(result.episodes),        CsvNumber(result.mean_return), CsvNumber(result.ci95),
                               CsvNumber(result.stddev),    CsvNumber(result.stable_fraction),
                               CsvNumber(result.mean_length), r.final_test ? "1" : "0",    Int(r.phase)};
  if (eval_weights_episode_) row.push_back(Int(r.weights_episode));
  RQF_RETURN_IF_ERROR(eval_.AppendRow(row));
  RQF_RETURN_IF_ERROR(eval_.Flush());
  if (result.trajectories.empty()) return Status::Ok();
  std::string text = "episode,step,x,y\n";
  for (size_t e = 0; e < result.trajectories.size(); ++e) {
    const std::vector<float>& xy = result.trajectories[e];
    for (size_t t = 0; t + 1 < xy.size(); t += 2) {
      text += std::to_string(e) + "," + std::to_string(t / 2) + "," + CsvNumber(xy[t]) + "," +
              CsvNumber(xy[t + 1]) + "\n";
    }
  }
  return WriteFileAtomically(run_dir_ / "trajectories" / ("round_" + std::to_string(r.round_id) + ".csv"),
                             text);
}

Status LearnerMetrics::AppendLearner(const LearnerRow& row) {
  std::vector<std::string> fields{
      Int(row.updates),      Int(row.env_steps),         Int(row.replay_size),        CsvNumber(row.loss),
      CsvNumber(row.mean_q), CsvNumber(row.mean_abs_td), CsvNumber(row.gradient_norm)};
  for (double c : row.team_weights) fields.push_back(CsvNumber(c));
  // One field per agent whatever the row holds: a row without per-agent values gets empty fields.
  const size_t agents = row.team_weights.size();
  for (const std::vector<double>* per_agent : {&row.agent_mean_q, &row.agent_mean_target_max,
                                                &row.agent_greedy_square, &row.agent_greedy_saturation,
                                                &row.agent_applied_fraction}) {
    for (size_t j = 0; j < agents; ++j) fields.push_back(j < per_agent->size() ? CsvNumber((*per_agent)[j]) : "");
  }
  fields.push_back(CsvNumber(row.updates_per_second));
  fields.push_back(CsvNumber(row.policy_lag));
  fields.push_back(Int(int64_t(row.weights_version)));
  int64_t total = 0;
  for (const auto& [reason, count] : row.rejected_by_reason) total += count;
  fields.push_back(Int(total));
  for (const std::string& reason : reject_reasons_) {
    auto it = row.rejected_by_reason.find(reason);
    fields.push_back(Int(it == row.rejected_by_reason.end() ? 0 : it->second));
  }
  RQF_RETURN_IF_ERROR(learner_.AppendRow(fields));
  return learner_.Flush();
}

Status LearnerMetrics::Flush() {
  RQF_RETURN_IF_ERROR(train_.Flush());
  RQF_RETURN_IF_ERROR(eval_.Flush());
  return learner_.Flush();
}

Status LearnerMetrics::OpenDetections() {
  if (detections_) return Status::Ok();
  RQF_ASSIGN_OR_RETURN(CsvWriter detections,
                       CsvWriter::Open(run_dir_ / "detections.csv",
                                       {"global_episode", "alarm_episode", "agent", "statistic", "evidence",
                                        "runner_up", "by_evidence", "true_agent", "true_mode", "graph_applied"}));
  detections_.emplace(std::move(detections));
  return Status::Ok();
}

Status LearnerMetrics::AppendDetection(const DetectionRow& row) {
  RQF_RETURN_IF_ERROR(OpenDetections());
  RQF_RETURN_IF_ERROR(detections_->AppendRow(
      {Int(row.global_episode), Int(row.alarm_episode), Int(row.agent), CsvNumber(row.statistic),
       CsvNumber(row.evidence), CsvNumber(row.runner_up), row.by_evidence ? "1" : "0", row.true_agent,
       row.true_mode, row.graph_applied}));
  return detections_->Flush();
}

namespace {
constexpr char kEventsFile[] = "events.csv";
const std::vector<std::string> kEventColumns = {"global_episode", "env_steps", "updates", "command_id", "operator",
                                                "kind", "request", "result", "message"};
}  // namespace

Status LearnerMetrics::AppendEvent(const EventRow& row) {
  if (!events_) {
    RQF_ASSIGN_OR_RETURN(CsvWriter events, CsvWriter::Open(run_dir_ / kEventsFile, kEventColumns));
    events_.emplace(std::move(events));
  }
  RQF_RETURN_IF_ERROR(events_->AppendRow({Int(row.global_episode), Int(row.env_steps), Int(row.updates),
                                          row.command_id, row.operator_name, row.kind, row.request, row.result,
                                          row.message}));
  return events_->Flush();
}

namespace {
constexpr char kEvalMissedFile[] = "eval_missed.csv";
const std::vector<std::string> kEvalMissedColumns = {"global_episode", "version", "reason"};
}  // namespace

Status LearnerMetrics::AppendMissedEval(const MissedEvalRound& missed) {
  if (!eval_missed_) {
    RQF_ASSIGN_OR_RETURN(CsvWriter file, CsvWriter::Open(run_dir_ / kEvalMissedFile, kEvalMissedColumns));
    eval_missed_.emplace(std::move(file));
  }
  RQF_RETURN_IF_ERROR(eval_missed_->AppendRow(
      {Int(missed.global_episode), Int(int64_t(missed.pinned_version)), missed.reason}));
  return eval_missed_->Flush();
}

Status LearnerMetrics::DropRowsAfter(int64_t global_episodes, int64_t last_eval_round, int64_t updates,
                                     const std::set<int64_t>& unfinished_eval_rounds,
                                     const std::set<int64_t>& unfinished_due_episodes) {
  RQF_RETURN_IF_ERROR(train_.DropRowsAfter(global_episodes));
  // Rounds missed after the checkpoint fall due again.
  if (!eval_missed_ && std::filesystem::exists(run_dir_ / kEvalMissedFile)) {
    RQF_ASSIGN_OR_RETURN(CsvWriter file, CsvWriter::Open(run_dir_ / kEvalMissedFile, kEvalMissedColumns));
    eval_missed_.emplace(std::move(file));
  }
  // A periodic round falls due once per episode, so a row of an unfinished round's episode is that round's
  // (one written after the checkpoint, or by an earlier resume from it).
  if (eval_missed_) {
    RQF_RETURN_IF_ERROR(eval_missed_->DropRows([&](int64_t episode) {
      return episode > global_episodes || unfinished_due_episodes.count(episode) > 0;
    }));
  }
  // Commands taken after the checkpoint are forgotten with the state they changed.
  if (!events_ && std::filesystem::exists(run_dir_ / kEventsFile)) {
    RQF_ASSIGN_OR_RETURN(CsvWriter events, CsvWriter::Open(run_dir_ / kEventsFile, kEventColumns));
    events_.emplace(std::move(events));
  }
  if (events_) RQF_RETURN_IF_ERROR(events_->DropRowsAfter(global_episodes));
  if (detections_) {
    RQF_RETURN_IF_ERROR(detections_->DropRowsAfter(global_episodes));
  }
  RQF_RETURN_IF_ERROR(eval_.DropRows(
      [&](int64_t round) { return round > last_eval_round || unfinished_eval_rounds.count(round) > 0; }));
  return learner_.DropRowsAfter(updates);
}

}  // namespace rqf
