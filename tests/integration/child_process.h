#pragma once
// A child process for the two-process tests: started with posix_spawn, its stdout read line by line
// with a deadline, killed (SIGKILL) if still running when the object goes.

#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

namespace rqf::transport::testing {

class ChildProcess {
 public:
  // Starts `argv[0]` with `argv`. Check running() afterwards.
  explicit ChildProcess(const std::vector<std::string>& argv);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool running() const { return pid_ > 0 && !exited_; }
  pid_t pid() const { return pid_; }

  // Reads stdout until a line starting with `prefix` arrives; returns that line, or "" when the
  // child closes stdout or `timeout` passes first. Lines before it are kept in output().
  std::string WaitForLine(const std::string& prefix, std::chrono::milliseconds timeout);

  // Waits for the child to exit; returns its exit status, or -1 if it did not exit within `timeout`
  // (it is then killed) or died from a signal.
  int Wait(std::chrono::milliseconds timeout);

  // Everything the child wrote to stdout so far (what WaitForLine consumed included).
  const std::string& output() const { return output_; }

 private:
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  bool exited_ = false;
  std::string output_;
  std::string pending_;  // read but not yet split into lines
};

}  // namespace rqf::transport::testing
