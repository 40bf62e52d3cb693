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
  bool dry_run = false;      // what would run was written but neither run nor submitted (ok is then true)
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

struct SlurmOptions {
  std::string partition;           // #SBATCH --partition ("" : the cluster's default)
  std::string time;                // #SBATCH --time, per task, e.g. "02:00:00" ("" : the partition's default)
  int cpus_per_task = 1;           // #SBATCH --cpus-per-task, and the threads of each run started
  int max_parallel = 0;            // tasks at once, the array's %K (0: no limit)
  bool requeue = false;            // #SBATCH --requeue: a preempted task requeues and resumes
  bool dry_run = false;            // write the scripts, submit nothing
  std::filesystem::path program;   // the biax executable the tasks run (empty: this process's own)
};

// What a Slurm executor did (filled in by run()).
struct SlurmSubmission {
  bool submitted = false;          // the array and its collect job went to sbatch
  std::string array_job, collect_job;   // their job ids
  int tasks = 0;                   // array tasks written (one per cell to run)
  std::vector<std::string> still_queued;  // cells left alone: their task of an earlier array is queued or running
  std::filesystem::path array_script, collect_script;
};

// The jobs as one Slurm job array (study_dir/slurm/study_array.sbatch, a task per job) and a
// collect job that runs `biax study collect` after it (--dependency=afterany), submitted with
// sbatch; the ids go to study_dir/slurm/jobs.json. A task resumes its run from its checkpoint when
// it has one (a task killed at its time limit, or requeued, picks up where it was). A cell whose
// task of an earlier submission is still pending or running (squeue) is not submitted again.
// `study_dir` should be absolute: the tasks run on other machines. `submission` (may be null)
// receives what was submitted.
// Every value the scripts will hold, checked before anything is written: partition names in
// Slurm's charset, the time in one of Slurm's formats, paths on one line without spaces or
// quotes (a newline in any would put a shell command into the scripts). Throws biax::Error.
void validate_slurm_options(const SlurmOptions& options, const std::filesystem::path& study_dir);
std::unique_ptr<Executor> make_slurm_executor(const SlurmOptions& options, const std::filesystem::path& study_dir,
                                              SlurmSubmission* submission = nullptr);

// The last non-empty line of a log file ("" when there is none); \r progress redraws split lines.
std::string last_log_line(const std::filesystem::path& log);

}  // namespace biax::study
