#include <cstdio>
#include <map>
#include <set>

#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/common/output_folder.h"
#include "biax/study/executor.h"
#include "biax/study/status.h"
#include "slurm_tools.h"

namespace biax::study {
namespace fs = std::filesystem;
namespace {

// squeue's states of a job that has not ended, split into running and waiting.
bool is_running(const std::string& s) {
  return s == "RUNNING" || s == "COMPLETING" || s == "CONFIGURING" || s == "STAGE_OUT" || s == "SIGNALING" || s == "RESIZING";
}

}  // namespace

std::string StudyStatus::brief_report() const {
  char b[256];
  std::snprintf(b, sizeof b, "%zu cells: %d done, %d running, %d pending, %d failed", cells.size(), done, running, pending, failed);
  std::string out = b;
  if (submitted) out += ", " + std::to_string(submitted) + " submitted (no squeue here to tell more)";
  if (not_run) out += ", " + std::to_string(not_run) + " not run";
  if (squeue || sacct) out += std::string(" (Slurm: ") + (squeue ? "squeue" : "") + (squeue && sacct ? ", " : "") + (sacct ? "sacct" : "") + ")";
  for (const auto& c : cells) {
    if (c.state == "done") continue;
    out += "\n  " + c.state + ": " + c.id;
    if (!c.job.empty()) out += " (task " + c.job + (c.slurm_state.empty() ? "" : ", " + c.slurm_state) + ")";
    if (!c.message.empty()) out += ": " + c.message;
    if (c.state == "failed") out += " (log: " + c.log.string() + ")";
  }
  return out;
}

namespace {

// What Slurm says of the study's submissions (nothing when it was never sent to Slurm).
struct SlurmView {
  std::map<std::string, std::string> task_of;  // cell id -> its latest task
  slurm::Queue queue;
  slurm::Accounting accounting;
};
SlurmView slurm_view(const fs::path& study_dir) {
  SlurmView v;
  const std::vector<slurm::Submission> jobs = slurm::read_jobs(study_dir);
  v.task_of = slurm::latest_task_of_cells(jobs);
  if (!jobs.empty()) {
    v.queue = slurm::read_queue();
    std::vector<std::string> arrays;
    for (const auto& s : jobs) arrays.push_back(s.array_job);
    v.accounting = slurm::read_accounting(arrays);
  }
  return v;
}

// The columns of runs.csv that the status reads.
struct RunsColumns {
  std::size_t id, dir, status, message;
};

// Row i of runs.csv: done (its summary.json), queued (running or pending), ended without
// finishing, submitted (no squeue to tell more), failed here, or not run.
CellStatus cell_status(const fs::path& study_dir, const CsvTable& runs, const RunsColumns& col, std::size_t i,
                       const SlurmView& slurm) {
  const std::size_t c_id = col.id, c_dir = col.dir, c_status = col.status, c_message = col.message;
  const slurm::Queue& queue = slurm.queue;
  const slurm::Accounting& accounting = slurm.accounting;
  CellStatus c;
  c.id = runs.rows[i][c_id];
  const fs::path dir = study_dir / runs.rows[i][c_dir];
  c.log = fs::path(runs.rows[i][c_dir]) / "log.txt";
  const auto task = slurm.task_of.find(c.id);
  if (task != slurm.task_of.end()) c.job = task->second;
  std::error_code ec;
  const auto queued = c.job.empty() ? queue.state.end() : queue.state.find(c.job);
  const auto accounted = c.job.empty() ? accounting.state.end() : accounting.state.find(c.job);
  if (fs::exists(dir / "summary.json", ec)) {
    c.state = "done";
  } else if (queued != queue.state.end()) {
    c.slurm_state = queued->second;
    c.state = is_running(queued->second) ? "running" : "pending";
  } else if (!c.job.empty() && (queue.ok || accounting.ok)) {
    // Submitted, no longer queued, and no summary: it ended without finishing.
    c.state = "failed";
    if (accounted != accounting.state.end()) c.slurm_state = accounted->second;
    const std::string last = last_log_line(dir / "log.txt");
    c.message = (c.slurm_state.empty() ? "ended without a summary.json" : c.slurm_state) + (last.empty() ? "" : "; log: " + last);
  } else if (!c.job.empty()) {
    c.state = "submitted";
  } else if (runs.rows[i][c_status] == "failed") {
    c.state = "failed";
    c.message = runs.rows[i][c_message];
  } else {
    c.state = "not run";
  }
  return c;
}

}  // namespace

StudyStatus study_status(const fs::path& study_dir) {
  StudyStatus status;
  std::error_code ec_study;
  if (!fs::exists(study_dir / "runs.csv", ec_study) || !fs::exists(study_dir / "study.json", ec_study))
    throw Error(study_dir.string() + ": expected a folder of `biax study` (runs.csv and study.json), " +
                (output_folder_command(study_dir).empty() ? std::string("it is not one")
                                                          : "it holds the outputs of `biax " + output_folder_command(study_dir) + "`"));
  const CsvTable runs = read_csv(study_dir / "runs.csv");
  const RunsColumns columns{runs.column("id"), runs.column("dir"), runs.column("status"), runs.column("message")};
  const SlurmView slurm = slurm_view(study_dir);
  status.squeue = slurm.queue.ok;
  status.sacct = slurm.accounting.ok;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    CellStatus c = cell_status(study_dir, runs, columns, i, slurm);
    status.done += c.state == "done";
    status.running += c.state == "running";
    status.pending += c.state == "pending";
    status.failed += c.state == "failed";
    status.submitted += c.state == "submitted";
    status.not_run += c.state == "not run";
    status.cells.push_back(std::move(c));
  }
  return status;
}

}  // namespace biax::study
