#include "common/process/stop_signal.h"

#include <chrono>
#include <csignal>

namespace rqf {
namespace {

volatile std::sig_atomic_t g_stop_signal = 0;

void OnStopSignal(int signal) { g_stop_signal = signal; }

}  // namespace

void InstallStopSignalHandlers() {
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

int StopSignal() { return g_stop_signal; }

StopSignalWatcher::StopSignalWatcher(std::function<void(int)> on_stop)
    : thread_([this, on_stop = std::move(on_stop)] {
        while (!done_.load()) {
          if (const int signal = StopSignal(); signal != 0) {
            on_stop(signal);
            return;
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
      }) {}

StopSignalWatcher::~StopSignalWatcher() {
  done_.store(true);
  thread_.join();
}

}  // namespace rqf
