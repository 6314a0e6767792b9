// ManagedProcess: one child of rqf-launch. Started with posix_spawn in a process group of its own (so that
// Ctrl-C in the terminal reaches the launcher only, and the launcher decides the order of the shutdown), its
// standard error appended to a log file, its standard output read line by line by a thread (the JSON events
// of the rqf processes) and also appended to the log.
//
// Thread safety: one owner thread calls everything except Lines()/LastLine(), which any thread may call.
#pragma once

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/status.h"

namespace rqf {

// How a child ended.
struct ProcessExit {
  bool signalled = false;  // killed by a signal (then `signal`), else exited with `code`
  int code = 0;
  int signal = 0;
  std::string ToString() const;  // "exit code 1", "signal 9 (Killed)"
};

class ManagedProcess {
 public:
  // Starts argv[0] (a path) with `argv`; stderr and stdout go to `log_file` (appended, folder created).
  static StatusOr<std::unique_ptr<ManagedProcess>> Start(const std::vector<std::string>& argv,
                                                         const std::filesystem::path& log_file);
  ~ManagedProcess();  // a child still running is killed (SIGKILL) and reaped
  ManagedProcess(const ManagedProcess&) = delete;
  ManagedProcess& operator=(const ManagedProcess&) = delete;

  pid_t pid() const { return pid_; }
  // The exit, once the child has ended (reaped without blocking); nullopt while it runs.
  std::optional<ProcessExit> Poll();
  // Sends `signal` to the child's process group (the child and anything it started).
  void Signal(int signal) const;
  // Polls until the child ends or `timeout` passes; then SIGKILL if it still runs. Returns its exit.
  ProcessExit StopWithin(std::chrono::milliseconds timeout);

  // The first stdout line starting with `prefix` seen so far, if any.
  std::optional<std::string> FindLine(const std::string& prefix) const;
  // Waits (polling, up to `timeout`) for such a line; nullopt if the child ends or time runs out first.
  std::optional<std::string> WaitForLine(const std::string& prefix, std::chrono::milliseconds timeout);

 private:
  ManagedProcess(pid_t pid, int stdout_fd, int log_fd);
  void ReadLoop();

  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  int log_fd_ = -1;
  std::optional<ProcessExit> exit_;
  std::thread reader_;
  mutable std::mutex lines_mu_;
  std::vector<std::string> lines_;
};

}  // namespace rqf
