#include "slurm_tools.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <sstream>

#include <nlohmann/json.hpp>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"

namespace biax::study::slurm {
namespace fs = std::filesystem;
namespace {

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, sep)) parts.push_back(part);
  return parts;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  const auto first = s.find_first_not_of(' ');
  return first == std::string::npos ? "" : s.substr(first);
}

// The first line of a tool's complaint, for messages.
std::string first_line(const std::string& text) {
  const std::string t = trim(text);
  return t.substr(0, t.find('\n'));
}

}  // namespace

CommandResult run_command(const std::vector<std::string>& argv) {
  CommandResult r;
  if (argv.empty()) return r;
  int out_pipe[2], err_pipe[2];
  if (pipe2(out_pipe, O_CLOEXEC) != 0) return r;
  if (pipe2(err_pipe, O_CLOEXEC) != 0) {
    close(out_pipe[0]);
    close(out_pipe[1]);
    return r;
  }
  std::vector<std::string> text = argv;
  std::vector<char*> args;
  for (auto& a : text) args.push_back(a.data());
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    for (int fd : {out_pipe[0], out_pipe[1], err_pipe[0], err_pipe[1]}) close(fd);
    r.err = std::strerror(errno);
    return r;
  }
  if (pid == 0) {
    dup2(out_pipe[1], STDOUT_FILENO);
    dup2(err_pipe[1], STDERR_FILENO);
    const int null_in = open("/dev/null", O_RDONLY);
    if (null_in >= 0) dup2(null_in, STDIN_FILENO);
    execvp(args[0], args.data());
    const std::string message = std::string(args[0]) + ": " + std::strerror(errno) + "\n";
    (void)!write(STDERR_FILENO, message.data(), message.size());
    _exit(127);
  }
  close(out_pipe[1]);
  close(err_pipe[1]);
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  int open_fds = 2;
  char buffer[4096];
  while (open_fds > 0) {
    if (poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t n = read(fds[k].fd, buffer, sizeof buffer);
      if (n > 0) {
        (k == 0 ? r.out : r.err).append(buffer, static_cast<std::size_t>(n));
      } else {
        close(fds[k].fd);
        fds[k].fd = -1;
        --open_fds;
      }
    }
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  return r;
}

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  for (const auto& dir : split(path, ':')) {
    if (dir.empty()) continue;
    const fs::path candidate = fs::path(dir) / program;
    if (access(candidate.c_str(), X_OK) == 0) return true;
  }
  return false;
}

std::vector<Submission> read_jobs(const fs::path& study_dir) {
  const fs::path path = study_dir / "slurm" / "jobs.json";
  std::vector<Submission> jobs;
  std::error_code ec;
  if (!fs::exists(path, ec)) return jobs;
  try {
    const nlohmann::json j = nlohmann::json::parse(read_file(path));
    for (const auto& s : j.at("submissions")) {
      Submission sub;
      sub.array_job = s.at("array_job").get<std::string>();
      sub.collect_job = s.value("collect_job", std::string());
      sub.tasks = s.at("tasks").get<std::vector<std::string>>();
      sub.time = s.value("time", std::string());
      jobs.push_back(std::move(sub));
    }
  } catch (const std::exception& e) {
    throw Error(path.string() + ": expected the jobs.json that biax study --backend slurm writes (" + e.what() + ")");
  }
  return jobs;
}

void write_jobs(const fs::path& study_dir, const std::vector<Submission>& jobs) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& s : jobs)
    list.push_back({{"array_job", s.array_job}, {"collect_job", s.collect_job}, {"tasks", s.tasks}, {"time", s.time}});
  ensure_directory(study_dir / "slurm");
  write_file_atomic(study_dir / "slurm" / "jobs.json", nlohmann::json{{"submissions", list}}.dump(2) + "\n");
}

std::map<std::string, std::string> latest_task_of_cells(const std::vector<Submission>& jobs) {
  std::map<std::string, std::string> task;
  for (const auto& s : jobs)
    for (std::size_t k = 0; k < s.tasks.size(); ++k) task[s.tasks[k]] = s.array_job + "_" + std::to_string(k);
  return task;
}

Queue read_queue() {
  Queue q;
  if (!on_path("squeue")) {
    q.error = "squeue not found";
    return q;
  }
  // -r: an array's pending tasks one per line ("12_3"), not folded into "12_[3-7]".
  const CommandResult r = run_command({"squeue", "--me", "--noheader", "--array", "--format=%i|%T"});
  if (r.exit_code != 0) {
    q.error = "squeue: " + first_line(r.err.empty() ? r.out : r.err);
    return q;
  }
  for (const auto& line : split(r.out, '\n')) {
    const auto fields = split(trim(line), '|');
    if (fields.size() >= 2) q.state[fields[0]] = fields[1];
  }
  q.ok = true;
  return q;
}

Accounting read_accounting(const std::vector<std::string>& job_ids) {
  Accounting a;
  if (job_ids.empty()) return a;
  if (!on_path("sacct")) {
    a.error = "sacct not found";
    return a;
  }
  std::string ids;
  for (const auto& id : job_ids) ids += (ids.empty() ? "" : ",") + id;
  const CommandResult r =
      run_command({"sacct", "--noheader", "--parsable2", "--allocations", "--jobs=" + ids, "--format=JobID,State,ExitCode"});
  if (r.exit_code != 0) {
    a.error = "sacct: " + first_line(r.err.empty() ? r.out : r.err);  // e.g. "Slurm accounting storage is disabled"
    return a;
  }
  for (const auto& line : split(r.out, '\n')) {
    const auto fields = split(trim(line), '|');
    if (fields.size() < 3 || fields[0].find('[') != std::string::npos) continue;  // "12_[3-7]": still pending, squeue has them
    // "CANCELLED by 0" -> "CANCELLED"
    a.state[fields[0]] = fields[1].substr(0, fields[1].find(' '));
    a.exit_code[fields[0]] = fields[2];
  }
  a.ok = true;
  return a;
}

}  // namespace biax::study::slurm
