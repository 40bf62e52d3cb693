#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <deque>
#include <fstream>
#include <map>
#include <thread>

#include "biax/common/error.h"
#include "biax/study/executor.h"

namespace biax::study {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;

struct Running {
  std::size_t index = 0;
  Clock::time_point start;
  int threads = 1;
};

fs::path own_program() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("biax study: cannot find its own executable (/proc/self/exe): " + ec.message());
  return p;
}

// fork + exec with the log as stdout and stderr. Returns the child's pid.
pid_t spawn(const fs::path& program, const std::vector<std::string>& arguments, const fs::path& log) {
  std::vector<std::string> argv_text = {program.string()};
  argv_text.insert(argv_text.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (auto& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string log_path = log.string();
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw Error("biax study: fork failed: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    // The child dies with the study: a killed study must not leave a run writing on.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    const int null_in = open("/dev/null", O_RDONLY);
    if (null_in >= 0) dup2(null_in, STDIN_FILENO);
    execv(argv[0], argv.data());
    const char* message = "biax study: exec failed\n";
    (void)!write(STDERR_FILENO, message, std::strlen(message));
    _exit(127);
  }
  return pid;
}

// One call of LocalExecutor::run: the jobs waiting and running, the outcomes and the status.
class LocalRun {
 public:
  LocalRun(const LocalExecutorOptions& options, const std::vector<RunJob>& jobs, const std::function<void(const JobOutcome&)>& on_end)
      : options_(options), jobs_(jobs), on_end_(on_end), outcomes_(jobs.size()) {
    for (std::size_t i = 0; i < jobs.size(); ++i) waiting_.push_back(i);
    status_.total = static_cast<int>(jobs.size());
  }

  bool done() const { return waiting_.empty() && running_.empty(); }
  bool any_running() const { return !running_.empty(); }
  ExecutorStatus& status() { return status_; }
  std::vector<JobOutcome>& outcomes() { return outcomes_; }

  // Starts waiting jobs while cores are free, each with its share of them (a resumed run with
  // the threads it started with).
  void start_waiting() {
    int busy = 0;
    for (const auto& [pid, r] : running_) busy += r.threads;
    int free_cores = options_.cores - busy;
    while (!waiting_.empty() && free_cores > 0) {
      const std::size_t index = waiting_.front();
      const RunJob& job = jobs_[index];
      const int share = std::max(1, free_cores / std::max<int>(1, std::min<int>(free_cores, static_cast<int>(waiting_.size()))));
      const int threads = job.fixed_threads > 0 ? job.fixed_threads : share;
      if (threads > free_cores && !running_.empty()) break;  // a resumed wide run waits for its cores
      waiting_.pop_front();
      JobOutcome outcome;
      outcome.id = job.id;
      outcome.threads = threads;
      try {
        std::error_code ec;
        fs::create_directories(job.dir, ec);
        const std::vector<std::string> arguments = job.prepare(threads);
        const pid_t pid = spawn(options_.program, arguments, job.dir / "log.txt");
        running_[pid] = {index, Clock::now(), threads};
        outcomes_[index] = outcome;
        free_cores -= threads;
      } catch (const std::exception& e) {
        outcome.last_log_line = e.what();
        finish(index, outcome);
      }
    }
  }

  // Reaps every child that has ended.
  void reap_ended() {
    for (;;) {
      int wstatus = 0;
      const pid_t pid = waitpid(-1, &wstatus, WNOHANG);
      if (pid <= 0) break;
      const auto it = running_.find(pid);
      if (it == running_.end()) continue;
      const Running r = it->second;
      running_.erase(it);
      JobOutcome outcome = outcomes_[r.index];
      outcome.seconds = std::chrono::duration<double>(Clock::now() - r.start).count();
      if (WIFEXITED(wstatus)) outcome.exit_code = WEXITSTATUS(wstatus);
      if (WIFSIGNALED(wstatus)) outcome.signal = WTERMSIG(wstatus);
      outcome.ok = WIFEXITED(wstatus) && outcome.exit_code == 0;
      outcome.last_log_line = last_log_line(jobs_[r.index].dir / "log.txt");
      if (outcome.signal) outcome.last_log_line = "killed by signal " + std::to_string(outcome.signal) + "; log: " + outcome.last_log_line;
      finished_thread_seconds_ += outcome.seconds * r.threads;
      ++finished_here_;
      finish(r.index, outcome);
    }
  }

  // The running count, the elapsed time and the ETA: core-seconds still to spend (the waiting
  // runs at the mean so far, the running ones at what the mean leaves of them) over the cores.
  void update_status() {
    status_.running = static_cast<int>(running_.size());
    status_.elapsed_seconds = std::chrono::duration<double>(Clock::now() - start_).count();
    if (finished_here_ == 0) return;
    const double mean = finished_thread_seconds_ / finished_here_;
    double left = mean * static_cast<double>(waiting_.size());
    for (const auto& [pid, r] : running_)
      left += std::max(0.0, mean - std::chrono::duration<double>(Clock::now() - r.start).count() * r.threads);
    status_.eta_seconds = left / options_.cores;
  }

 private:
  void finish(std::size_t index, const JobOutcome& outcome) {
    outcomes_[index] = outcome;
    ++status_.done;
    if (!outcome.ok) ++status_.failed;
    if (on_end_) on_end_(outcome);
  }

  const LocalExecutorOptions& options_;
  const std::vector<RunJob>& jobs_;
  const std::function<void(const JobOutcome&)>& on_end_;
  std::vector<JobOutcome> outcomes_;
  std::deque<std::size_t> waiting_;
  std::map<pid_t, Running> running_;
  ExecutorStatus status_;
  const Clock::time_point start_ = Clock::now();
  double finished_thread_seconds_ = 0;  // core-seconds of the runs finished, for the ETA
  int finished_here_ = 0;
};

class LocalExecutor final : public Executor {
 public:
  explicit LocalExecutor(const LocalExecutorOptions& o) : options_(o) {
    if (options_.cores <= 0) options_.cores = std::max(1u, std::thread::hardware_concurrency());
    if (options_.program.empty()) options_.program = own_program();
  }
  std::string name() const override { return "local (" + std::to_string(options_.cores) + " cores)"; }

  std::vector<JobOutcome> run(const std::vector<RunJob>& jobs, const std::function<void(const JobOutcome&)>& on_end,
                              const std::function<void(const ExecutorStatus&)>& on_status) override {
    LocalRun run(options_, jobs, on_end);
    auto last_status = Clock::now() - std::chrono::hours(1);
    while (!run.done()) {
      run.start_waiting();
      run.reap_ended();
      run.update_status();
      if (on_status && Clock::now() - last_status >= std::chrono::duration<double>(options_.status_interval_seconds)) {
        on_status(run.status());
        last_status = Clock::now();
      }
      if (run.any_running()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    run.status().running = 0;
    run.status().eta_seconds = 0;
    if (on_status) on_status(run.status());
    return run.outcomes();
  }

 private:
  LocalExecutorOptions options_;
};

}  // namespace

std::unique_ptr<Executor> make_local_executor(const LocalExecutorOptions& options) {
  return std::make_unique<LocalExecutor>(options);
}

std::string last_log_line(const fs::path& log) {
  std::ifstream in(log, std::ios::binary);
  if (!in) return "";
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  const std::streamoff from = std::max<std::streamoff>(0, size - 8192);
  in.seekg(from);
  std::string tail(static_cast<std::size_t>(size - from), '\0');
  in.read(tail.data(), static_cast<std::streamsize>(tail.size()));
  std::string line, last;
  for (char ch : tail) {
    if (ch == '\n' || ch == '\r') {
      if (line.find_first_not_of(" \t") != std::string::npos) last = line;
      line.clear();
    } else {
      line += ch;
    }
  }
  if (line.find_first_not_of(" \t") != std::string::npos) last = line;
  return last;
}

}  // namespace biax::study
