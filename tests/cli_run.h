#pragma once
// Running the `biax` binary from a test: its exit code and what it wrote to stderr, and the
// project's rule for bad input (one line starting "biax: ", naming what was wrong, non-zero
// exit). BIAX_BINARY comes from tests/CMakeLists.txt.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

namespace biax::testing {

struct RunResult {
  int exit_code;
  std::string stderr_text;
};

// Runs `biax -q ARGS` with stdout discarded and stderr kept in DIR/stderr.txt.
inline RunResult run_biax(const std::string& args, const std::filesystem::path& dir) {
  const std::filesystem::path err = dir / "stderr.txt";
  const std::string cmd = std::string(BIAX_BINARY) + " -q " + args + " >/dev/null 2>" + err.string();
  const int status = std::system(cmd.c_str());
  std::ifstream in(err);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text};
}

// A failure as the project wants it: non-zero exit, one line "biax: ...", holding `needle`.
inline void expect_one_line_error(const RunResult& r, const std::string& needle) {
  EXPECT_NE(r.exit_code, 0);
  std::string msg = r.stderr_text;
  while (!msg.empty() && msg.back() == '\n') msg.pop_back();
  EXPECT_EQ(msg.find('\n'), std::string::npos) << "expected one line, got: " << r.stderr_text;
  EXPECT_EQ(msg.rfind("biax: ", 0), 0u) << msg;
  EXPECT_NE(msg.find(needle), std::string::npos) << "expected '" << needle << "' in: " << msg;
}

// For the crash tests: biax started in the background, killed with SIGKILL.
// Starts `biax -q -j 1 ARGS` and returns its pid (stdout and stderr discarded).
inline pid_t start_biax(const std::string& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd = "exec " + std::string(BIAX_BINARY) + " -q -j 1 " + args + " >/dev/null 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// Waits for the process; kills it with SIGKILL first if it is still running after `seconds`,
// counted from its start, or, with `after`, from when that file appears. True when it ended by
// itself with exit code 0.
inline bool wait_or_kill(pid_t pid, double seconds, const std::filesystem::path& after = {}) {
  auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  bool counting = after.empty();
  int status = 0;
  while (!counting || std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) && WEXITSTATUS(status) == 0;
    if (!counting && std::filesystem::exists(after)) {
      counting = true;
      deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return false;
}

}  // namespace biax::testing
