#include "biax/study/study.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <mutex>
#include <optional>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "biax/biaxial/history.h"
#include "biax/common/atomic_file.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/common/progress.h"
#include "biax/common/run_info.h"
#include "biax/study/collect.h"

namespace biax::study {
namespace fs = std::filesystem;
namespace {

// An exclusive lock on the study folder for as long as this object lives (flock: released by the
// kernel if the process dies, so a killed study never leaves a stale lock).
class FolderLock {
 public:
  explicit FolderLock(const fs::path& dir) {
    const fs::path path = dir / ".study.lock";
    fd_ = open(path.c_str(), O_RDWR | O_CREAT, 0644);
    if (fd_ < 0) throw Error(path.string() + ": cannot create the study's lock file");
    if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      close(fd_);
      throw Error(dir.string() + ": another biax study is running in this folder; expected one at a time");
    }
  }
  ~FolderLock() {
    if (fd_ >= 0) close(fd_);
  }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

nlohmann::json read_json_or_null(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return nullptr;
  try {
    return nlohmann::json::parse(read_file(path));
  } catch (const std::exception&) {
    return nullptr;
  }
}

void write_run_table(const fs::path& path, const std::vector<RunRecord>& runs) {
  CsvWriter w(path, {"id", "shape", "corners", "sigma3", "boundary", "seed", "hash", "dir", "status", "seconds", "threads",
                     "message"});
  for (const auto& r : runs) {
    w << r.cell.id << r.cell.shape.name << r.cell.shape.corners << r.cell.sigma3 << r.cell.boundary << r.cell.seed
      << r.cell.hash << run_dir(r.cell).string() << to_string(r.status) << r.seconds << r.threads << r.message;
    w.end_row();
  }
  w.commit();
}

// A folder name not yet taken: runs/<id>.superseded-<hash>[-k].
fs::path superseded_name(const fs::path& dir, const std::string& old_hash) {
  fs::path candidate = dir.string() + ".superseded-" + (old_hash.empty() ? "unknown" : old_hash);
  for (int k = 2; fs::exists(candidate); ++k)
    candidate = dir.string() + ".superseded-" + (old_hash.empty() ? "unknown" : old_hash) + "-" + std::to_string(k);
  return candidate;
}

// Why a run's finished outputs cannot be reused ("" when they can): summary.json must parse as
// the summary simulate writes, history.csv must read as a history that reaches the end of shear
// the summary states. A file cut short by a full disk or edited by hand is caught here, and the
// run is run again instead of being reported as done (and left INCOMPLETE for ever).
std::string unusable_outputs(const fs::path& dir) {
  try {
    const nlohmann::json summary = nlohmann::json::parse(read_file(dir / "summary.json"));
    const double final_eps_s = summary.at("configuration").at("loading").at("final_shear_strain").get<double>();
    (void)summary.at("critical_state").at("q_over_p");
    const auto history = biaxial::read_history(dir / "history.csv");
    if (history.empty()) return "history.csv has no rows";
    if (history.back().eps_s < final_eps_s - 1e-6)
      return "history.csv ends at eps_s = " + std::to_string(history.back().eps_s) + ", before the end of shear";
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// Whether a run's checkpoint is that of a finished run (phase "done", biaxial/protocol_state.cpp).
// Unreadable: no (a resume then reports what is wrong with it).
bool checkpoint_is_complete(const fs::path& protocol_json) {
  std::error_code ec;
  if (!fs::exists(protocol_json, ec)) return false;
  try {
    const nlohmann::json j = nlohmann::json::parse(read_file(protocol_json));
    return j.is_object() && j.value("phase", std::string()) == "done";
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

const char* to_string(RunStatus s) {
  switch (s) {
    case RunStatus::pending: return "pending";
    case RunStatus::reused: return "reused";
    case RunStatus::resumed: return "resumed";
    case RunStatus::started: return "started";
    case RunStatus::submitted: return "submitted";
    case RunStatus::done: return "done";
    case RunStatus::failed: return "failed";
  }
  return "?";
}

fs::path run_dir(const RunCell& cell) { return fs::path("runs") / cell.id; }

std::string StudySummary::brief_report() const {
  char b[256];
  std::snprintf(b, sizeof b, "%zu runs: %d reused, %d resumed, %d started, %d failed%s; %s", runs.size(), reused, resumed,
                started, failed, submitted ? (", " + std::to_string(submitted) + " submitted").c_str() : "",
                format_duration(seconds).c_str());
  std::string out = b;
  for (const auto& r : runs)
    if (r.status == RunStatus::failed) out += "\n  failed: " + r.cell.id + ": " + r.message + " (log: " + (run_dir(r.cell) / "log.txt").string() + ")";
  return out;
}

namespace {

// study.toml and study.json: the configuration the study ran with.
void write_study_files(const fs::path& out, const StudyConfig& config) {
  write_file_atomic(out / "study.toml", config.to_toml());
  nlohmann::json study_json = config.to_json();
  study_json["run"] = run_metadata();
  write_file_atomic(out / "study.json", study_json.dump(2) + "\n");
}

// A cell's folder that cannot be reused is kept aside, never overwritten: one of another
// configuration, or one whose outputs cannot be used (as evidence; the cell runs afresh).
void set_aside_unusable(const fs::path& dir, const RunCell& cell, const std::string& stored_hash) {
  std::error_code ec;
  if (fs::exists(dir, ec) && stored_hash != cell.hash) {
    const fs::path aside = superseded_name(dir, stored_hash);
    fs::rename(dir, aside, ec);
    if (ec) throw Error(dir.string() + ": cannot move a run of another configuration aside to " + aside.string() + ": " + ec.message());
    spdlog::info("study: {} ran with another configuration; kept as {}", cell.id, aside.filename().string());
  }
  // A finished run's checkpoint without its summary.json (deleted, or lost with a disk): a resume
  // would be refused as complete, so it cannot continue either; it runs again.
  const bool finished_without_summary = stored_hash == cell.hash && !fs::exists(dir / "summary.json") &&
                                        checkpoint_is_complete(dir / "checkpoint" / "protocol.json");
  if (finished_without_summary || (fs::exists(dir / "summary.json") && stored_hash == cell.hash)) {
    if (const std::string why = finished_without_summary ? "its checkpoint is complete but summary.json is missing"
                                                         : unusable_outputs(dir);
        !why.empty()) {
      fs::path aside = dir.string() + ".unusable";
      for (int k = 2; fs::exists(aside); ++k) aside = dir.string() + ".unusable-" + std::to_string(k);
      fs::rename(dir, aside, ec);
      if (ec) throw Error(dir.string() + ": cannot move an unusable run aside to " + aside.string() + ": " + ec.message());
      spdlog::warn("study: {}: its outputs cannot be used ({}); kept as {}, running it again", cell.id, why,
                   aside.filename().string());
    }
  }
}

// What to do with one cell: reuse its finished run (no job), resume it, or start it; the
// record's status and the summary's counts say which.
std::optional<RunJob> plan_cell(const fs::path& out, const StudyConfig& config, RunRecord& record, StudySummary& summary) {
  const RunCell& cell = record.cell;
  const fs::path dir = out / run_dir(cell);
  const nlohmann::json stored = read_json_or_null(dir / "study_run.json");
  const std::string stored_hash = stored.is_object() ? stored.value("hash", std::string()) : std::string();
  set_aside_unusable(dir, cell, stored_hash);
  if (fs::exists(dir / "summary.json") && stored_hash == cell.hash) {
    record.status = RunStatus::reused;
    record.threads = stored.value("threads", 0);
    ++summary.reused;
    return std::nullopt;
  }
  RunJob job;
  job.id = cell.id;
  job.dir = dir;
  if (stored_hash == cell.hash && fs::exists(dir / "checkpoint" / "protocol.json") && fs::exists(dir / "config.toml")) {
    record.status = RunStatus::resumed;
    job.fixed_threads = std::max(1, stored.value("threads", 1));
    job.prepare = [dir](int) { return std::vector<std::string>{"simulate", "--resume", dir.string()}; };
    ++summary.resumed;
  } else {
    record.status = RunStatus::started;
    const std::string source = config.source;
    job.prepare = [dir, cell, source](int threads) {
      ensure_directory(dir);
      write_file_atomic(dir / "input.toml", "# biax study: cell " + cell.id + "\n" + cell_config_toml(cell, threads, source));
      const nlohmann::json j = {{"id", cell.id}, {"hash", cell.hash}, {"threads", threads}, {"run", run_metadata()}};
      write_file_atomic(dir / "study_run.json", j.dump(2) + "\n");
      return std::vector<std::string>{"simulate", (dir / "input.toml").string(), "--out", dir.string()};
    };
    ++summary.started;
  }
  return job;
}

// A finished job's record: pending (a dry run), submitted, done or failed.
void record_outcome(const JobOutcome& o, const fs::path& out, RunRecord& r, StudySummary& summary) {
  r.seconds = o.seconds;
  r.threads = o.threads;
  if (o.ok && o.dry_run) {
    r.status = RunStatus::pending;  // written, not run (a batch back end's dry run)
    r.message = o.last_log_line;
  } else if (o.ok && o.submitted) {
    r.status = RunStatus::submitted;
    ++summary.submitted;
  } else if (o.ok && fs::exists(out / run_dir(r.cell) / "summary.json")) {
    r.status = RunStatus::done;
  } else {
    r.status = RunStatus::failed;
    r.message = o.ok ? "finished without a summary.json" : o.last_log_line;
    ++summary.failed;
  }
}

// The jobs on the executor, runs.csv rewritten as each ends, a progress bar on a terminal.
void run_jobs(const std::vector<RunJob>& jobs, const std::vector<std::size_t>& job_run, Executor& executor,
              const StudyOptions& options, StudySummary& summary) {
  const fs::path& out = options.out_dir;
  ProgressBar bar("study", static_cast<double>(jobs.size()), options.progress && isatty(STDERR_FILENO));
  std::mutex table_mutex;
  auto on_end = [&](const JobOutcome& o) {
    std::lock_guard<std::mutex> guard(table_mutex);
    for (std::size_t k = 0; k < jobs.size(); ++k) {
      if (jobs[k].id != o.id) continue;
      RunRecord& r = summary.runs[job_run[k]];
      record_outcome(o, out, r, summary);
      if (!bar.enabled())
        spdlog::info("study: {} {} ({}){}", r.cell.id, to_string(r.status), format_duration(o.seconds),
                     r.status == RunStatus::failed ? ": " + r.message : "");
    }
    try {
      write_run_table(out / "runs.csv", summary.runs);
    } catch (const std::exception& e) {
      spdlog::warn("study: {}", e.what());
    }
  };
  auto on_status = [&](const ExecutorStatus& s) {
    char text[160];
    std::snprintf(text, sizeof text, "%d/%d done, %d running, %d failed%s%s", s.done, s.total, s.running, s.failed,
                  s.eta_seconds >= 0 ? ", ETA " : "", s.eta_seconds >= 0 ? format_duration(s.eta_seconds).c_str() : "");
    bar.update(s.done, text);
  };
  spdlog::info("study: running {} run(s) on {}", jobs.size(), executor.name());
  executor.run(jobs, on_end, on_status);
  bar.finish();
}

}  // namespace

StudySummary run_study(const StudyConfig& config, const StudyOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const fs::path& out = options.out_dir;
  if (out.empty()) throw Error("biax study: --out: expected the study folder");
  // The grid is built (every cell's configuration checked) before anything is written.
  const std::vector<RunCell> cells = build_run_table(config);
  ensure_directory(out / "runs");
  const FolderLock lock(out);
  write_study_files(out, config);

  StudySummary summary;
  summary.runs.resize(cells.size());
  std::vector<RunJob> jobs;
  std::vector<std::size_t> job_run;  // jobs[k] runs summary.runs[job_run[k]]
  for (std::size_t i = 0; i < cells.size(); ++i) {
    summary.runs[i].cell = cells[i];
    if (std::optional<RunJob> job = plan_cell(out, config, summary.runs[i], summary)) {
      jobs.push_back(std::move(*job));
      job_run.push_back(i);
    }
  }
  write_run_table(out / "runs.csv", summary.runs);
  spdlog::info("study {}: {} cells ({} reused, {} to resume, {} to start) in {}", config.name, cells.size(), summary.reused,
               summary.resumed, summary.started, out.string());

  std::unique_ptr<Executor> local;
  Executor* executor = options.executor;
  if (!executor) {
    LocalExecutorOptions lo;
    lo.cores = options.cores;
    local = make_local_executor(lo);
    executor = local.get();
  }
  if (!jobs.empty()) run_jobs(jobs, job_run, *executor, options, summary);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // A batch back end has only submitted the runs: its own dependent job collects.
  summary.collected = options.collect && (jobs.empty() || executor->waits_for_jobs());
  if (summary.collected) (void)collect_study(out);
  return summary;
}

StoredStudy read_study(const fs::path& study_dir) {
  StoredStudy s;
  const fs::path json_path = study_dir / "study.json";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(json_path));
  } catch (const nlohmann::json::exception& e) {
    throw Error(json_path.string() + ": expected the study.json that biax study writes (" + e.what() + ")");
  }
  try {
    StudyConfig& c = s.config;
    c.name = j.at("name").get<std::string>();
    for (const auto& name : j.at("shapes")) c.shapes.push_back(parse_shape(name.get<std::string>(), json_path.string(), "shapes"));
    c.sigma3 = j.at("sigma3").get<std::vector<double>>();
    c.boundaries = j.at("boundaries").get<std::vector<std::string>>();
    c.seeds = j.at("seeds").get<std::vector<long long>>();
    if (const auto r = j.find("replicates"); r != j.end() && !r->empty()) {  // absent before replicates
      for (const auto& name : r->at("shapes"))
        c.replicates.shapes.push_back(parse_shape(name.get<std::string>(), json_path.string(), "replicates.shapes"));
      c.replicates.sigma3 = r->at("sigma3").get<std::vector<double>>();
      c.replicates.seeds = r->at("seeds").get<std::vector<long long>>();
    }
    c.box_size = j.at("box_size").get<double>();
    c.band_sigma3 = j.at("band_sigma3").get<double>();
    c.band_from = j.at("band_from").get<double>();
    c.band_to = j.at("band_to").get<double>();
    c.band_threshold = j.at("band_threshold").get<double>();
    c.simulate_overrides = j.at("simulate_overrides").get<std::vector<std::string>>();
    const auto& g = j.at("shear_modulus");
    c.shear_modulus.kind = g.at("source").get<std::string>();
    c.shear_modulus.calibration_dir = g.at("calibration_dir").get<std::string>();
    c.shear_modulus.value = g.at("value").get<double>();
    c.shear_modulus.sigma = g.at("sigma").get<double>();
    c.source = j.value("study_file", json_path.string());
  } catch (const nlohmann::json::exception& e) {
    throw Error(json_path.string() + ": a field is missing or of the wrong type (" + e.what() + ")");
  }
  // The cells as they were run (runs.csv), not rebuilt: a later biax with other defaults would
  // hash them differently.
  const CsvTable t = read_csv(study_dir / "runs.csv");
  const std::size_t c_id = t.column("id"), c_shape = t.column("shape"), c_sigma3 = t.column("sigma3"),
                    c_boundary = t.column("boundary"), c_seed = t.column("seed"), c_hash = t.column("hash");
  for (std::size_t i = 0; i < t.size(); ++i) {
    RunCell cell;
    cell.id = t.rows[i][c_id];
    cell.shape = parse_shape(t.rows[i][c_shape], t.source, "shape");
    cell.sigma3 = t.number(i, c_sigma3);
    cell.boundary = t.rows[i][c_boundary];
    cell.seed = t.integer(i, c_seed);
    cell.hash = t.rows[i][c_hash];
    s.cells.push_back(std::move(cell));
  }
  return s;
}

}  // namespace biax::study
