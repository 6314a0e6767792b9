// Launcher: rqf-launch's supervision of one run on this machine -- the learner, the config's train actors
// and eval actors as child processes, each in a process group of its own with its log in <run dir>/logs/.
//
//   start: the learner (new run, or --resume), its {"event":"ready"} line awaited; then every actor with
//          --run-dir (they read the run's resolved config, so all hash alike) and the same DDS options.
//   supervise (every 100 ms):
//     - an actor that dies (a signal, or an exit code other than 0 and 2) is restarted after
//       restart_delay, at most max_restarts times per actor; the restart is logged. Exit code 2 (a config
//       error) is not retried: the run is stopped and the launcher exits 2.
//     - a learner that dies is restarted with --resume (same run id, from its newest checkpoint) at most
//       max_learner_restarts times; the actors keep running and follow it. Not one that stopped because the
//       run directory's disk is full (its final line's disk_full, or under 1 MiB free there): the run stops at
//       once, saying so and how to resume once space is freed (exit 1).
//     - the learner exiting 0 is the end of the run: the actors (told to stop on rqf/control) are given
//       actor_stop_timeout to exit, then SIGTERM, then SIGKILL.
//   stop (RequestStop, e.g. Ctrl-C): SIGTERM to the learner first (it writes a checkpoint, tells the actors
//          to stop and exits), then the actors; the run directory is left resumable.
//     - a run that makes no progress while not paused (every process alive, each waiting for another) is
//       warned of, then recovered by a learner restart (StallWatch, tools/launch/stall_watch.h).
//   progress: a line every progress_period (rewritten in place on a terminal) -- see run_progress.h.
//
// Thread safety: Run() once from one thread; RequestStop() from any thread (not a signal handler).
#pragma once

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/status.h"
#include "common/transport/participant.h"
#include "idl/config.pb.h"
#include "tools/launch/managed_process.h"
#include "tools/launch/run_progress.h"
#include "tools/launch/stall_watch.h"

namespace rqf {

struct LauncherOptions {
  std::string learner_binary;  // path of rqf-learner
  std::string actor_binary;    // path of rqf-actor
  std::filesystem::path config_path;         // for a new run
  std::vector<std::string> config_overrides;  // --set of a new run, passed to the learner
  std::filesystem::path run_dir;             // empty: <run.root_dir>/<run.name> of the config
  bool resume = false;
  // Passed to every child (command-line DDS flags; the config's transport section otherwise).
  std::vector<std::string> dds_flags;
  std::string log_level = "info";
  std::vector<std::string> learner_flags;  // extra flags for the learner (e.g. --update-threads 2)
  std::chrono::milliseconds restart_delay{1000};
  int max_restarts = 5;          // per actor
  int max_learner_restarts = 3;
  std::chrono::milliseconds ready_timeout{60000};
  std::chrono::milliseconds learner_stop_timeout{30000};
  std::chrono::milliseconds actor_stop_timeout{15000};
  std::chrono::milliseconds progress_period{2000};
  bool progress_in_place = false;  // rewrite the line with \r (a terminal)
  bool show_progress = true;
  // A run whose learner counts no progress (env steps, episodes, episode reports) for stall_warning while it is
  // not paused gets a warning; after stall_restart the learner is killed and resumed from its newest checkpoint
  // (a learner restart: the actors follow it and their insert credit starts over). 0 = never.
  std::chrono::milliseconds stall_warning{60000};
  std::chrono::milliseconds stall_restart{300000};
  // Called on the launcher's thread after every supervision pass (~10 per second), e.g. by a benchmark.
  std::function<void(const ProgressSnapshot&)> on_progress;
};

// What happened, for the final JSON line and for tests.
struct LaunchSummary {
  std::string run_id;
  std::filesystem::path run_dir;
  bool completed = false;          // the learner finished the run (exit 0, not stopped)
  bool stopped_by_request = false;
  bool disk_full = false;  // the learner stopped because the run directory's disk is full (not restarted)
  int actor_restarts = 0;
  int learner_restarts = 0;
  ProgressSnapshot last_progress;
  double seconds = 0;
};

class Launcher {
 public:
  // `config` is the run's resolved config (for the number of actors, the episodes, the DDS domain).
  Launcher(config::RunConfig config, LauncherOptions options, transport::ParticipantOptions monitor_dds);
  ~Launcher();

  // Runs the run to its end or to RequestStop. Errors: the learner or an actor failed for good (kInternal),
  // a config error of a child (kInvalidArgument: exit 2), a binary that cannot be started (kNotFound).
  Status Run();
  void RequestStop() { stop_requested_.store(true); }
  const LaunchSummary& summary() const { return summary_; }

 private:
  struct Child {
    std::string name;  // "learner", "train-0", "eval-0"
    std::vector<std::string> argv;
    std::filesystem::path log_file;
    std::unique_ptr<ManagedProcess> process;
    int restarts = 0;
    std::chrono::steady_clock::time_point restart_at{};  // when a dead child is due to start again
    bool done = false;                                     // exited 0 (the run told it to stop)
  };
  class Monitor;

  Status StartLearner(bool resume);
  Status StartChild(Child& child);
  std::vector<std::string> ActorArgv(bool train, int index) const;
  // One supervision pass over the actors; an error ends the run.
  Status SuperviseActors(std::chrono::steady_clock::time_point now);
  void StopActors(std::chrono::milliseconds grace);
  void ShowProgress(bool final_line);
  // The newest eval.csv row into summary_.last_progress.
  void ReadLastEval();
  int LiveActors();
  // Warns of a stalled run, or restarts its learner (false: that failed, *failure says why).
  bool WatchForStall(std::chrono::steady_clock::time_point now, Status* failure);

  const config::RunConfig config_;
  const LauncherOptions options_;
  const transport::ParticipantOptions monitor_dds_;
  std::atomic<bool> stop_requested_{false};
  std::filesystem::path run_dir_;
  Child learner_;
  std::vector<Child> actors_;
  std::unique_ptr<Monitor> monitor_;
  EtaEstimator eta_;
  std::optional<StallWatch> stall_watch_;  // with options.stall_warning > 0
  std::chrono::steady_clock::time_point started_, last_progress_;
  bool progress_shown_ = false;
  LaunchSummary summary_;
};

}  // namespace rqf
