#include "tools/launch/launcher.h"

#include <signal.h>

#include <cstdio>
#include <fstream>
#include <set>
#include <string>
#include <thread>

#include <spdlog/spdlog.h>

#include "common/atomic_file.h"
#include "common/config/config_loader.h"
#include "common/transport/heartbeat.h"
#include "common/transport/reader.h"
#include "idl/control.h"

namespace rqf {
namespace {

// A learner that dies with less free space than this on its run directory's disk died of a full disk (or would die
// again of it): it is not restarted.
constexpr int64_t kDiskFullBytes = 1 << 20;

using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

// The string after "key":" in a one-line JSON object, or "".
std::string JsonStringField(const std::string& line, const std::string& key) {
  const std::string needle = "\"" + key + "\":\"";
  const size_t at = line.find(needle);
  if (at == std::string::npos) return "";
  const size_t start = at + needle.size();
  std::string value;
  for (size_t i = start; i < line.size() && line[i] != '"'; ++i) {
    if (line[i] == '\\' && i + 1 < line.size()) ++i;
    value += line[i];
  }
  return value;
}

// The text after "[error] " of the last such line of a log file, or "".
std::string LastErrorLine(const std::filesystem::path& log) {
  std::ifstream in(log);
  std::string line, last;
  const std::string mark = "[error] ";
  while (std::getline(in, line)) {
    const size_t at = line.find(mark);
    if (at != std::string::npos) last = line.substr(at + mark.size());
  }
  return last;
}

}  // namespace

// The launcher's view of the run over DDS: the newest control state and learner heartbeat.
class Launcher::Monitor {
 public:
  static std::unique_ptr<Monitor> Create(const transport::ParticipantOptions& options) {
    auto monitor = std::make_unique<Monitor>();
    monitor->where_ = "DDS domain " + std::to_string(options.domain_id) + ", topic prefix '" + options.topic_prefix + "'";
    if (!transport::Participant::Create(options, &monitor->participant_).ok() ||
        !transport::Reader<Control>::Create(*monitor->participant_, &monitor->control_).ok() ||
        !HeartbeatReader::Create(*monitor->participant_, &monitor->status_).ok()) {
      return nullptr;
    }
    return monitor;
  }

  // Takes what arrived (never waits) into *snapshot.
  void Update(const std::string& run_id, ProgressSnapshot* snapshot) {
    if (control_->Take(16, milliseconds(0), &controls_).ok()) {
      for (const Control& c : controls_) {
        if (c.run_id() != run_id) {
          WarnOfAnotherRun(c.run_id(), run_id);
          continue;
        }
        snapshot->global_episodes = int64_t(c.global_episodes());
        snapshot->global_env_steps = int64_t(c.global_env_steps());
        if (snapshot->launch_env_steps_base < 0) snapshot->launch_env_steps_base = snapshot->global_env_steps;
        snapshot->phase = c.phase();
        snapshot->epsilon = c.epsilon();
        snapshot->episode_reports = int64_t(c.episode_reports());
      }
    }
    if (status_->Take(64, milliseconds(0), &beats_).ok()) {
      for (const Heartbeat& beat : beats_) {
        if (beat.process_kind != uint8_t(ProcessKind::kLearner)) continue;
        if (beat.run_id != run_id) {
          WarnOfAnotherRun(beat.run_id, run_id);
          continue;
        }
        snapshot->env_steps_per_s = beat.env_steps_per_s;
        snapshot->updates_per_s = beat.updates_per_s;
        snapshot->paused = beat.state == uint8_t(ProcessState::kPaused);
      }
    }
  }

 private:
  // Once per other run: a learner of another run shares the domain and prefix, so each learner rejects the
  // other's actors' samples (both runs go on, each with fewer samples than its actors sent).
  void WarnOfAnotherRun(const std::string& other, const std::string& own) {
    constexpr size_t kMaxRuns = 16;
    if (own.empty() || other.empty() || other_runs_.size() >= kMaxRuns || !other_runs_.insert(other).second) return;
    spdlog::warn("rqf-launch: another run (run id '{}') is on {}, the same as this run '{}': the two learners "
                 "reject each other's actors' samples. Give each run its own --dds-domain or --dds-prefix.",
                 other, where_, own);
  }

  std::string where_;
  std::set<std::string> other_runs_;
  std::unique_ptr<transport::Participant> participant_;
  std::unique_ptr<transport::Reader<Control>> control_;
  std::unique_ptr<HeartbeatReader> status_;
  std::vector<Control> controls_;
  std::vector<Heartbeat> beats_;
};

Launcher::Launcher(config::RunConfig config, LauncherOptions options, transport::ParticipantOptions monitor_dds)
    : config_(std::move(config)), options_(std::move(options)), monitor_dds_(std::move(monitor_dds)) {
  run_dir_ = options_.run_dir.empty() ? RunDirectory(config_) : options_.run_dir;
}

Launcher::~Launcher() {
  StopActors(milliseconds(0));
  if (learner_.process) learner_.process->StopWithin(milliseconds(0));
}

Status Launcher::StartChild(Child& child) {
  RQF_ASSIGN_OR_RETURN(child.process, ManagedProcess::Start(child.argv, child.log_file));
  spdlog::info("rqf-launch: started {} (pid {}), log {}", child.name, child.process->pid(),
               child.log_file.string());
  return Status::Ok();
}

Status Launcher::StartLearner(bool resume) {
  learner_.name = "learner";
  learner_.log_file = run_dir_ / "logs" / "learner.stderr.log";
  learner_.argv = {options_.learner_binary, "--run-dir", run_dir_.string(), "--log-level", options_.log_level};
  if (resume) {
    learner_.argv.push_back("--resume");
  } else {
    learner_.argv.push_back("--config");
    learner_.argv.push_back(options_.config_path.string());
    for (const std::string& o : options_.config_overrides) {
      learner_.argv.push_back("--set");
      learner_.argv.push_back(o);
    }
  }
  learner_.argv.insert(learner_.argv.end(), options_.dds_flags.begin(), options_.dds_flags.end());
  learner_.argv.insert(learner_.argv.end(), options_.learner_flags.begin(), options_.learner_flags.end());
  RQF_RETURN_IF_ERROR(StartChild(learner_));
  const auto ready = learner_.process->WaitForLine("{\"event\":\"ready\"", options_.ready_timeout);
  if (!ready) {
    const std::optional<ProcessExit> exit = learner_.process->Poll();
    const std::string why = exit ? "it ended with " + exit->ToString() : "it was not ready in time";
    std::string message = "the learner did not start: " + why + " (see " + learner_.log_file.string() + ")";
    // Its own words, when it gave a reason (another run on the same domain and prefix, a config error).
    if (const std::string reason = LastErrorLine(learner_.log_file); !reason.empty()) message += ": " + reason;
    if (exit && !exit->signalled && exit->code == 2) return InvalidArgumentError(message);
    return InternalError(message);
  }
  const std::string run_id = JsonStringField(*ready, "run_id");
  if (!summary_.run_id.empty() && run_id != summary_.run_id) {
    return InternalError("the resumed learner has run id '" + run_id + "', not '" + summary_.run_id + "'");
  }
  summary_.run_id = run_id;
  spdlog::info("rqf-launch: learner ready, run '{}' in {}", run_id, run_dir_.string());
  return Status::Ok();
}

std::vector<std::string> Launcher::ActorArgv(bool train, int index) const {
  std::vector<std::string> argv = {options_.actor_binary, "--run-dir",   run_dir_.string(),
                                   "--role",              train ? "train" : "eval",
                                   "--index",             std::to_string(index),
                                   "--run-id",            summary_.run_id,
                                   "--log-level",         options_.log_level};
  argv.insert(argv.end(), options_.dds_flags.begin(), options_.dds_flags.end());
  return argv;
}

int Launcher::LiveActors() {
  int live = 0;
  for (Child& a : actors_) {
    if (a.process && !a.process->Poll()) ++live;
  }
  return live;
}

Status Launcher::SuperviseActors(Clock::time_point now) {
  for (Child& actor : actors_) {
    if (actor.done) continue;
    if (!actor.process) {  // waiting for its restart
      if (now >= actor.restart_at) {
        RQF_RETURN_IF_ERROR(StartChild(actor));
        spdlog::warn("rqf-launch: {} restarted (restart {} of at most {})", actor.name, actor.restarts,
                     options_.max_restarts);
      }
      continue;
    }
    const std::optional<ProcessExit> exit = actor.process->Poll();
    if (!exit) continue;
    if (!exit->signalled && exit->code == 0) {
      actor.done = true;
      spdlog::info("rqf-launch: {} finished", actor.name);
      continue;
    }
    if (!exit->signalled && exit->code == 2) {
      return InvalidArgumentError(actor.name + " failed with a usage or config error (see " +
                                  actor.log_file.string() + ")");
    }
    if (actor.restarts >= options_.max_restarts) {
      return InternalError(actor.name + " died (" + exit->ToString() + ") and was restarted " +
                           std::to_string(actor.restarts) + " times already; giving up (see " +
                           actor.log_file.string() + ")");
    }
    ++actor.restarts;
    ++summary_.actor_restarts;
    actor.process.reset();
    actor.restart_at = now + options_.restart_delay;
    spdlog::warn("rqf-launch: {} died ({}); restarting it in {} ms", actor.name, exit->ToString(),
                 options_.restart_delay.count());
  }
  return Status::Ok();
}

void Launcher::StopActors(milliseconds grace) {
  // They normally exit by themselves once the control state says stop; then SIGTERM, then SIGKILL.
  const auto deadline = Clock::now() + grace;
  for (Child& a : actors_) {
    if (!a.process) continue;
    while (!a.process->Poll() && Clock::now() < deadline) std::this_thread::sleep_for(milliseconds(20));
  }
  for (Child& a : actors_) {
    if (a.process && !a.process->Poll()) a.process->Signal(SIGTERM);
  }
  for (Child& a : actors_) {
    if (a.process) a.process->StopWithin(grace.count() > 0 ? milliseconds(5000) : milliseconds(0));
  }
}

void Launcher::ReadLastEval() {
  if (auto row = ReadLastEvalRow(run_dir_ / "eval.csv")) {
    summary_.last_progress.last_eval_mean = row->mean_return;
    summary_.last_progress.last_eval_ci95 = row->ci95;
    summary_.last_progress.last_eval_round = row->round;
  }
}

void Launcher::ShowProgress(bool final_line) {
  if (!options_.show_progress) return;
  ProgressSnapshot& s = summary_.last_progress;
  const std::string line = FormatProgress(s, eta_.SecondsLeft(s.total_episodes));
  if (options_.progress_in_place) {
    std::fprintf(stderr, "\r\033[K%s%s", line.c_str(), final_line ? "\n" : "");
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
  progress_shown_ = !final_line;
}

bool Launcher::WatchForStall(Clock::time_point now, Status* failure) {
  if (!stall_watch_) return true;
  const ProgressSnapshot& s = summary_.last_progress;
  const RunCounters counters{s.global_env_steps, s.global_episodes, s.episode_reports};
  const StallWatch::Verdict verdict = stall_watch_->Observe(counters, s.paused, now);
  const double stalled_s = std::chrono::duration<double>(options_.stall_warning).count();
  if (verdict == StallWatch::Verdict::kWarn) {
    spdlog::warn("rqf-launch: the run has made no progress for {:.0f} s while not paused (episodes {}/{}, {} env "
                 "steps, {} episode reports; {} actors alive): the learner and the actors may be waiting for each "
                 "other (see {}){}",
                 stalled_s, s.global_episodes, s.total_episodes, s.global_env_steps, s.episode_reports, s.live_actors,
                 (run_dir_ / "learner.log").string(),
                 options_.stall_restart.count() > 0
                     ? fmt::format("; the learner is restarted from its newest checkpoint if nothing moves for {:.0f} "
                                   "s",
                                   std::chrono::duration<double>(options_.stall_restart).count())
                     : "");
    return true;
  }
  if (verdict != StallWatch::Verdict::kRecover) return true;
  if (summary_.learner_restarts >= options_.max_learner_restarts) {
    spdlog::error("rqf-launch: the run is still stalled, and the learner was restarted {} times already; not again",
                  summary_.learner_restarts);
    return true;
  }
  ++summary_.learner_restarts;
  spdlog::warn("rqf-launch: no progress for {:.0f} s: restarting the learner from its newest checkpoint (restart {} "
               "of at most {})",
               std::chrono::duration<double>(options_.stall_restart).count(), summary_.learner_restarts,
               options_.max_learner_restarts);
  // Killed, not stopped: a learner that stops cleanly tells the actors that the run is over.
  learner_.process->Signal(SIGCONT);  // a stopped (SIGSTOP) learner takes no other signal until it runs
  learner_.process->Signal(SIGKILL);
  (void)learner_.process->StopWithin(milliseconds(5000));
  if (Status status = StartLearner(/*resume=*/true); !status.ok()) {
    *failure = status;
    return false;
  }
  stall_watch_->Restart(Clock::now());
  return true;
}

Status Launcher::Run() {
  started_ = Clock::now();
  if (options_.stall_warning.count() > 0) stall_watch_.emplace(options_.stall_warning, options_.stall_restart);
  summary_.run_dir = run_dir_;
  summary_.last_progress.total_episodes = config_.total_training_episodes();
  RQF_RETURN_IF_ERROR(StartLearner(options_.resume));

  auto add_actor = [&](bool train, int index) {
    Child& child = actors_.emplace_back();
    child.name = std::string(train ? "train-" : "eval-") + std::to_string(index);
    child.argv = ActorArgv(train, index);
    child.log_file = run_dir_ / "logs" / ("actor-" + child.name + ".log");
  };
  for (int i = 0; i < config_.actors().num_train_actors(); ++i) add_actor(true, i);
  for (int i = 0; i < config_.actors().num_eval_actors(); ++i) add_actor(false, i);
  // Eval actors first: an eval round pins the weights version of its request, and an eval actor that
  // joins after that version was replaced on rqf/params cannot run it (the learner then issues it again,
  // after evaluation.stalled_round_timeout_s).
  for (Child& a : actors_) {
    if (a.name.rfind("eval-", 0) == 0) RQF_RETURN_IF_ERROR(StartChild(a));
  }
  for (Child& a : actors_) {
    if (a.name.rfind("train-", 0) == 0) RQF_RETURN_IF_ERROR(StartChild(a));
  }
  monitor_ = Monitor::Create(monitor_dds_);
  if (!monitor_) spdlog::warn("rqf-launch: cannot watch the run over DDS; the progress line shows less");

  Status failure;
  while (true) {
    std::this_thread::sleep_for(milliseconds(100));
    const auto now = Clock::now();
    if (stop_requested_.load()) {
      summary_.stopped_by_request = true;
      break;
    }
    if (const std::optional<ProcessExit> exit = learner_.process->Poll()) {
      // An operator's `rqf-ctl stop` ends the learner with 0 before the run is complete: its final line says so.
      // (Its stdout is read by another thread: give the last line a moment to arrive.)
      std::optional<std::string> final_line;
      for (int i = 0; i < 50 && !exit->signalled && exit->code == 0; ++i) {
        if ((final_line = learner_.process->FindLine("{\"event\":\"final\""))) break;
        std::this_thread::sleep_for(milliseconds(10));
      }
      if (!exit->signalled && exit->code == 0 && final_line &&
          final_line->find("\"stopped_by_request\":true") != std::string::npos) {
        spdlog::info("rqf-launch: the learner stopped on request (rqf-ctl stop)");
        summary_.stopped_by_request = true;
        break;
      }
      if (!exit->signalled && exit->code == 0) {
        summary_.completed = true;
        summary_.last_progress.run_complete = true;
        summary_.last_progress.seconds = std::chrono::duration<double>(now - started_).count();
        break;
      }
      if (!exit->signalled && exit->code == 2) {
        failure = InvalidArgumentError("the learner failed with a usage or config error (see " +
                                       learner_.log_file.string() + ")");
        break;
      }
      // A full disk: a resumed learner could not write either. Its final line says so (its log may not).
      for (int i = 0; i < 50 && !exit->signalled && !final_line; ++i) {
        if ((final_line = learner_.process->FindLine("{\"event\":\"final\""))) break;
        std::this_thread::sleep_for(milliseconds(10));
      }
      const int64_t free_bytes = FreeBytes(run_dir_);
      if ((final_line && final_line->find("\"disk_full\":true") != std::string::npos) ||
          (free_bytes >= 0 && free_bytes < kDiskFullBytes)) {
        summary_.disk_full = true;
        failure = IoError("the disk holding " + run_dir_.string() + " is full (" + std::to_string(free_bytes) +
                          " bytes free): the learner stopped (" + exit->ToString() +
                          ") and is not restarted. Free space, then rqf-launch --resume --run-dir " +
                          run_dir_.string() + ": the run goes on from its newest checkpoint");
        break;
      }
      if (summary_.learner_restarts >= options_.max_learner_restarts) {
        failure = InternalError("the learner died (" + exit->ToString() + ") and was restarted " +
                                std::to_string(summary_.learner_restarts) + " times already; giving up");
        break;
      }
      ++summary_.learner_restarts;
      spdlog::warn("rqf-launch: the learner died ({}); resuming it from its newest checkpoint", exit->ToString());
      if (Status s = StartLearner(/*resume=*/true); !s.ok()) {
        failure = s;
        break;
      }
      if (stall_watch_) stall_watch_->Restart(Clock::now());
    }
    if (Status s = SuperviseActors(now); !s.ok()) {
      failure = s;
      break;
    }
    ProgressSnapshot& snapshot = summary_.last_progress;
    if (monitor_) monitor_->Update(summary_.run_id, &snapshot);
    snapshot.seconds = std::chrono::duration<double>(now - started_).count();
    snapshot.live_actors = LiveActors();
    snapshot.actor_restarts = summary_.actor_restarts;
    snapshot.learner_restarts = summary_.learner_restarts;
    eta_.Observe(snapshot.global_episodes, snapshot.seconds);
    if (!WatchForStall(now, &failure)) break;
    if (options_.on_progress) options_.on_progress(snapshot);
    if (now - last_progress_ >= options_.progress_period) {
      ReadLastEval();
      ShowProgress(false);
      last_progress_ = now;
    }
  }
  // The last line shows the last round (the final test is written just before the learner exits).
  ReadLastEval();
  if (progress_shown_) ShowProgress(true);

  if (summary_.completed) {
    spdlog::info("rqf-launch: the run is complete; waiting for the actors to finish");
    StopActors(options_.actor_stop_timeout);
  } else {
    // Learner first: it checkpoints, tells the actors to stop and exits; a dead learner tells nobody.
    if (!learner_.process->Poll()) {
      spdlog::info("rqf-launch: stopping the learner (a checkpoint is written; resume with rqf-launch --resume "
                   "--run-dir {})",
                   run_dir_.string());
      learner_.process->Signal(SIGTERM);
      const ProcessExit exit = learner_.process->StopWithin(options_.learner_stop_timeout);
      if (exit.signalled && failure.ok()) failure = InternalError("the learner did not stop in time: " + exit.ToString());
    }
    StopActors(failure.ok() ? options_.actor_stop_timeout : milliseconds(2000));
  }
  ReadLastEval();
  summary_.seconds = std::chrono::duration<double>(Clock::now() - started_).count();
  return failure;
}

}  // namespace rqf
