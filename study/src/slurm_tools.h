#pragma once
// What the Slurm back end (slurm_executor.cpp) and `biax study status` (study_status.cpp) share:
// running the Slurm client tools, and S/slurm/jobs.json, the record of what was submitted.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace biax::study::slurm {

struct CommandResult {
  int exit_code = -1;     // -1: could not be started
  std::string out, err;
};

// Runs a program found on PATH with these arguments (no shell), stdin from /dev/null.
CommandResult run_command(const std::vector<std::string>& argv);

// Whether `program` is on PATH.
bool on_path(const std::string& program);

// One `sbatch` of the study's array and its collect job.
struct Submission {
  std::string array_job, collect_job;
  std::vector<std::string> tasks;  // cell ids, by array index
  std::string time;                // when submitted (ISO 8601, UTC)
};

// S/slurm/jobs.json ({"submissions": [...]}, oldest first; empty when there is none).
std::vector<Submission> read_jobs(const std::filesystem::path& study_dir);
void write_jobs(const std::filesystem::path& study_dir, const std::vector<Submission>& jobs);

// For each cell, its task in the latest submission that holds it: "<array>_<index>".
std::map<std::string, std::string> latest_task_of_cells(const std::vector<Submission>& jobs);

// The jobs squeue still lists (pending, running, completing, ...), by id: "12_3" for an array
// task, "13" for a job; `ok` false when squeue is missing or failed.
struct Queue {
  bool ok = false;
  std::map<std::string, std::string> state;  // job id -> state (PENDING, RUNNING, ...)
  std::string error;
};
Queue read_queue();

// sacct's state of these jobs' tasks ("12_3" -> "TIMEOUT", ...); `ok` false when sacct is missing
// or has no accounting (a cluster without slurmdbd).
struct Accounting {
  bool ok = false;
  std::map<std::string, std::string> state, exit_code;
  std::string error;
};
Accounting read_accounting(const std::vector<std::string>& job_ids);

}  // namespace biax::study::slurm
