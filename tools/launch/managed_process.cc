#include "tools/launch/managed_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

extern char** environ;

namespace rqf {

std::string ProcessExit::ToString() const {
  if (!signalled) return "exit code " + std::to_string(code);
  return "signal " + std::to_string(signal) + " (" + strsignal(signal) + ")";
}

StatusOr<std::unique_ptr<ManagedProcess>> ManagedProcess::Start(const std::vector<std::string>& argv,
                                                                 const std::filesystem::path& log_file) {
  if (argv.empty()) return InvalidArgumentError("no program to start");
  std::error_code error;
  if (log_file.has_parent_path()) std::filesystem::create_directories(log_file.parent_path(), error);
  const int log_fd = open(log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (log_fd < 0) return IoError("cannot open " + log_file.string() + ": " + std::strerror(errno));
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    close(log_fd);
    return IoError(std::string("pipe: ") + std::strerror(errno));
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, log_fd, STDERR_FILENO);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attributes, 0);  // a group of its own, led by the child
  std::vector<char*> args;
  for (const std::string& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int spawned = posix_spawn(&pid, args[0], &actions, &attributes, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  close(fds[1]);
  if (spawned != 0) {
    close(fds[0]);
    close(log_fd);
    return NotFoundError("cannot start " + argv[0] + ": " + std::strerror(spawned));
  }
  return std::unique_ptr<ManagedProcess>(new ManagedProcess(pid, fds[0], log_fd));
}

ManagedProcess::ManagedProcess(pid_t pid, int stdout_fd, int log_fd)
    : pid_(pid), stdout_fd_(stdout_fd), log_fd_(log_fd) {
  reader_ = std::thread([this] { ReadLoop(); });
}

ManagedProcess::~ManagedProcess() {
  if (!exit_) StopWithin(std::chrono::milliseconds(0));
  if (reader_.joinable()) reader_.join();  // ends at EOF, once the child (and its group) closed stdout
  close(stdout_fd_);
  close(log_fd_);
}

void ManagedProcess::ReadLoop() {
  std::string pending;
  char buffer[4096];
  while (true) {
    const ssize_t n = read(stdout_fd_, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // the child closed stdout
    (void)!write(log_fd_, buffer, size_t(n));
    pending.append(buffer, size_t(n));
    size_t newline;
    while ((newline = pending.find('\n')) != std::string::npos) {
      std::lock_guard<std::mutex> lock(lines_mu_);
      lines_.push_back(pending.substr(0, newline));
      pending.erase(0, newline + 1);
    }
  }
}

std::optional<ProcessExit> ManagedProcess::Poll() {
  if (exit_) return exit_;
  int status = 0;
  const pid_t done = waitpid(pid_, &status, WNOHANG);
  if (done != pid_) return std::nullopt;
  ProcessExit e;
  if (WIFSIGNALED(status)) {
    e.signalled = true;
    e.signal = WTERMSIG(status);
  } else {
    e.code = WEXITSTATUS(status);
  }
  exit_ = e;
  return exit_;
}

void ManagedProcess::Signal(int signal) const {
  if (!exit_) kill(-pid_, signal);
}

ProcessExit ManagedProcess::StopWithin(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto e = Poll()) return *e;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (auto e = Poll()) return *e;
  kill(-pid_, SIGKILL);
  int status = 0;
  waitpid(pid_, &status, 0);
  ProcessExit e;
  e.signalled = true;
  e.signal = SIGKILL;
  exit_ = e;
  return e;
}

std::optional<std::string> ManagedProcess::FindLine(const std::string& prefix) const {
  std::lock_guard<std::mutex> lock(lines_mu_);
  for (const std::string& line : lines_) {
    if (line.rfind(prefix, 0) == 0) return line;
  }
  return std::nullopt;
}

std::optional<std::string> ManagedProcess::WaitForLine(const std::string& prefix,
                                                       std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto line = FindLine(prefix)) return line;
    if (Poll()) return FindLine(prefix);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return FindLine(prefix);
}

}  // namespace rqf
