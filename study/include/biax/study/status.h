#pragma once
// `biax study status S`: where each cell of a study stands, from its run folder and, when the
// study went to Slurm (S/slurm/jobs.json) and the Slurm tools are here, from squeue and sacct.
#include <filesystem>
#include <string>
#include <vector>

namespace biax::study {

struct CellStatus {
  std::string id;
  // "done" (summary.json), "running", "pending" (queued), "failed", "submitted" (sent to Slurm,
  // whose state cannot be read here), "not run" (never started nor submitted).
  std::string state;
  std::string job;            // its Slurm task, e.g. "12_3" ("" : never submitted)
  std::string slurm_state;    // squeue's or sacct's state, e.g. RUNNING, TIMEOUT, CANCELLED
  std::string message;        // a failed cell's reason and its log's last line
  std::filesystem::path log;  // relative to the study folder
};

struct StudyStatus {
  std::vector<CellStatus> cells;
  int done = 0, running = 0, pending = 0, failed = 0, submitted = 0, not_run = 0;
  bool squeue = false, sacct = false;  // which Slurm sources answered
  std::string brief_report() const;    // a counts line, then a line per cell not done
};

StudyStatus study_status(const std::filesystem::path& study_dir);

}  // namespace biax::study
