// SIGINT and SIGTERM as a stop request. The handler only records the signal (all a handler may safely do);
// the process polls StopSignal() and shuts down in its own time, leaving its files complete.
#pragma once

#include <atomic>
#include <functional>
#include <thread>

namespace rqf {

// Installs the handlers for SIGINT and SIGTERM (once per process).
void InstallStopSignalHandlers();

// The signal received (SIGINT or SIGTERM), or 0 if none.
int StopSignal();

// Calls `on_stop(signal)` once, from a thread of its own, when SIGINT or SIGTERM has arrived (polled every
// 10 ms), e.g. to forward it as a stop request to a process's main loop; stops watching when destroyed.
class StopSignalWatcher {
 public:
  explicit StopSignalWatcher(std::function<void(int signal)> on_stop);
  ~StopSignalWatcher();
  StopSignalWatcher(const StopSignalWatcher&) = delete;
  StopSignalWatcher& operator=(const StopSignalWatcher&) = delete;

 private:
  std::atomic<bool> done_{false};
  std::thread thread_;
};

}  // namespace rqf
