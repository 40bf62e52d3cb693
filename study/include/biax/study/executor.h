#pragma once
// Where a study's runs execute. The study driver hands an Executor a list of jobs (each one whole
// `biax` invocation, e.g. `biax simulate input.toml --out runs/<id>`) and is told as each ends.
// The local executor runs them as child processes on this machine's cores; a cluster back end
// implements the same interface by submitting them (then `biax study collect` gathers results).
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace biax::study {

struct RunJob {
  std::string id;
  std::filesystem::path dir;  // the run's folder; its log goes to <dir>/log.txt (appended)
  // Threads the job must run with (a resumed run keeps its count); 0: the executor chooses.
  int fixed_threads = 0;
  // Called just before the job starts, with the thread count chosen: writes what the job needs
  // and returns the arguments of `biax` (without the program name).
  std::function<std::vector<std::string>(int threads)> prepare;
};

struct JobOutcome {
  std::string id;
  bool ok = false;
  bool submitted = false;    // handed to a batch system that runs it later (ok is then true)
  int exit_code = 0;         // when it exited
  int signal = 0;            // when a signal ended it
  double seconds = 0;        // wall clock
  int threads = 0;
  std::string last_log_line; // the log's last non-empty line (why a run failed)
};

struct ExecutorStatus {
  int total = 0, done = 0, running = 0, failed = 0;
  double elapsed_seconds = 0;
  double eta_seconds = -1;   // < 0: not known yet (no run finished)
};

class Executor {
 public:
  virtual ~Executor() = default;
  virtual std::string name() const = 0;
  // true: run() returns when every job has ended (local). false: run() hands the jobs on and
  // returns once they are submitted (a batch system); the outcomes then say `submitted`, and the
  // results are gathered later by `biax study collect` (which such a back end schedules itself).
  virtual bool waits_for_jobs() const { return true; }
  // Runs (or submits) every job and returns the outcomes in the jobs' order. `prepare` of each
  // job is called once, before it is started or submitted. `on_end` is called as each ends (or is
  // submitted); `on_status` now and then (progress). Neither may throw.
  virtual std::vector<JobOutcome> run(const std::vector<RunJob>& jobs,
                                      const std::function<void(const JobOutcome&)>& on_end,
                                      const std::function<void(const ExecutorStatus&)>& on_status) = 0;
};

struct LocalExecutorOptions {
  int cores = 0;                   // cores in all (0: the machine's)
  std::filesystem::path program;   // the biax executable (empty: this process's own, /proc/self/exe)
  double status_interval_seconds = 1.0;
};

// Whole runs in parallel as child processes, `cores` threads in all: each job gets
// free cores / min(free cores, jobs waiting) threads (one per run while the grid is larger than
// the machine, more for the last runs). A child dies with the study (PR_SET_PDEATHSIG), so a
// killed study leaves no orphan writing into its folder.
std::unique_ptr<Executor> make_local_executor(const LocalExecutorOptions& options);

// The last non-empty line of a log file ("" when there is none); \r progress redraws split lines.
std::string last_log_line(const std::filesystem::path& log);

}  // namespace biax::study
