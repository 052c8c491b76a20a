#pragma once
/// Starting and stopping the project's programs from integration tests (posix_spawn).

#include <sys/types.h>

#include <optional>
#include <string>
#include <vector>

namespace bldc::test {

/// A child process, killed (SIGKILL) and reaped by the destructor if still running.
class ChildProcess {
 public:
  /// Starts argv[0] with the arguments; stdout/stderr go to `log_path` when not empty.
  explicit ChildProcess(const std::vector<std::string>& argv, const std::string& log_path = "");
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  /// Sends a signal (no-op once reaped).
  void Signal(int sig) const;
  /// Waits up to timeout_s for the exit; returns the exit code (128 + signal if killed), or
  /// nullopt on time-out.
  std::optional<int> WaitExit(double timeout_s);

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
};

/// Reads a whole file ("" if missing).
std::string ReadFile(const std::string& path);

/// Waits up to timeout_s for a path to exist.
bool WaitForPath(const std::string& path, double timeout_s);

/// A fresh temporary directory, removed with its contents by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace bldc::test
