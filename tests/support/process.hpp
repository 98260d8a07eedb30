// Starts a program as a child process for functional tests, reads its stdout line by line,
// and stops it (SIGTERM, then SIGKILL) when the handle goes away.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace armlab::test {

class ChildProcess {
 public:
  // With `with_stderr`, standard error goes into output() too (for error messages).
  ChildProcess(const std::string& program, const std::vector<std::string>& args,
               bool with_stderr = false);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // The first stdout line starting with `prefix` (the rest of the line), or nullopt on
  // timeout or exit. Lines read meanwhile stay in output().
  [[nodiscard]] std::optional<std::string> wait_for_line(const std::string& prefix,
                                                         std::chrono::milliseconds timeout);
  // Writes to the child's standard input; close_stdin() sends it end of file.
  bool write_stdin(const std::string& text);
  void close_stdin();
  // Waits for the child to exit by itself; the exit status, or nullopt on timeout.
  std::optional<int> wait_exit(std::chrono::milliseconds timeout);
  // Sends SIGTERM and waits; returns the exit status (or -signal).
  int stop(std::chrono::milliseconds grace = std::chrono::milliseconds(3000));
  [[nodiscard]] bool running();
  [[nodiscard]] pid_t pid() const noexcept { return pid_; }
  [[nodiscard]] const std::string& output() const noexcept { return output_; }

 private:
  bool read_some(std::chrono::milliseconds timeout);
  pid_t pid_ = -1;
  int out_fd_ = -1;
  int in_fd_ = -1;
  std::string output_;
  std::size_t scanned_ = 0;
  std::optional<int> status_;
};

// A fresh temporary directory, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
};

}  // namespace armlab::test
