#pragma once
// `biax study`: run every cell of a study's grid (run_table.h) through an Executor, reusing what
// is finished and resuming what was interrupted, then collect the results (collect.h).
//
// The study folder S:
//   study.toml, study.json   the study in force (grid, overrides, where G came from)
//   runs.csv                 the run table: one row per cell, with its hash and status
//   runs/<id>/               one `biax simulate` run folder per cell, plus input.toml (its
//                            configuration), study_run.json (hash, threads) and log.txt
//   study.csv, shapes.csv, summary.json, report.html, figures/   written by collect
//
// A cell's run is reused when runs/<id>/summary.json exists and its study_run.json has the cell's
// hash; resumed (`biax simulate --resume`) when it has a checkpoint; started afresh otherwise. A run
// folder whose hash differs (the configuration changed) is kept, renamed runs/<id>.superseded-<hash>.
#include <filesystem>
#include <string>
#include <vector>

#include "biax/study/executor.h"
#include "biax/study/run_table.h"
#include "biax/study/study_config.h"

namespace biax::study {

enum class RunStatus { pending, reused, resumed, started, submitted, done, failed };
const char* to_string(RunStatus status);

struct RunRecord {
  RunCell cell;
  RunStatus status = RunStatus::pending;
  double seconds = 0;         // wall clock of this invocation's run (0 when reused)
  int threads = 0;
  std::string message;        // a failed run's last log line
};

struct StudyOptions {
  std::filesystem::path out_dir;
  bool progress = true;       // a progress line on a terminal (else a log line per finished run)
  Executor* executor = nullptr;  // nullptr: the local executor with `cores`
  int cores = 0;              // for the local executor (0: all)
  bool collect = true;        // collect the results when the runs have ended
};

struct StudySummary {
  std::vector<RunRecord> runs;
  int reused = 0, resumed = 0, started = 0, failed = 0, submitted = 0;
  bool collected = false;     // false when the executor hands the runs on (a batch system)
  double seconds = 0;
  std::string brief_report() const;
};

// Plans, runs and (optionally) collects. Takes a lock on the folder (a second `biax study` on the
// same folder is refused). Failed runs do not stop the others; they are listed in the summary and
// in runs.csv. Throws biax::Error for what stops the study as a whole (bad folder, lock held).
StudySummary run_study(const StudyConfig& config, const StudyOptions& options);

// The run folder of a cell, relative to the study folder.
std::filesystem::path run_dir(const RunCell& cell);

// Reads back runs.csv and study.json of a study folder: the cells and the study in force.
struct StoredStudy {
  StudyConfig config;         // shapes, sigma3, boundaries, seeds, band settings, G source
  std::vector<RunCell> cells;
};
StoredStudy read_study(const std::filesystem::path& study_dir);

}  // namespace biax::study
