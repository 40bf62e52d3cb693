// The Slurm back end of `biax study`: the runs as one job array, and `biax study collect` as a
// job that depends on it. Nothing here schedules; Slurm does. What this file owns is the script:
// each task finds its cell by $SLURM_ARRAY_TASK_ID and chooses, when it starts, between starting
// the run and resuming it from its checkpoint, so a task that was killed (time limit, preemption,
// scancel) and is requeued or resubmitted picks up where it stopped.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <ctime>
#include <regex>
#include <set>
#include <vector>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/study/executor.h"
#include "slurm_tools.h"

namespace biax::study {
namespace fs = std::filesystem;
namespace {

// A word for bash, in single quotes.
std::string sh_quote(const std::string& word) {
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string now_utc() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

fs::path own_program() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("biax study: cannot find its own executable (/proc/self/exe): " + ec.message());
  return p;
}

// `value` for a message on one line: control characters as \n, \t or \xNN.
std::string printable(const std::string& value) {
  std::string out;
  for (unsigned char c : value) {
    if (c == '\n') out += "\\n";
    else if (c == '\t') out += "\\t";
    else if (std::iscntrl(c)) {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02x", c);
      out += b;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

// A value written into an sbatch script (a directive's argument, a comment) must stay on its
// line and be one word: a newline would start a shell command ahead of the #SBATCH lines, a space
// would end the directive early. Slurm's own names are letters, digits and _ . - (comma-separated
// lists for partitions).
void check_script_value(const std::string& value, const std::string& field, const std::string& allowed_extra = "") {
  for (unsigned char c : value)
    if (!(std::isalnum(c) || c == '_' || c == '.' || c == '-' || allowed_extra.find(static_cast<char>(c)) != std::string::npos))
      throw Error("biax study: " + field + ": expected letters, digits, '_', '.', '-'" +
                  (allowed_extra.empty() ? "" : " or '" + allowed_extra + "'") + " (a Slurm name), got '" + printable(value) + "'");
}

// A path written into a script (#SBATCH --output, --chdir, the program): on one line, no space.
void check_script_path(const fs::path& path, const std::string& field) {
  for (unsigned char c : path.string())
    if (std::iscntrl(c) || c == ' ' || c == '"' || c == '\'' || c == '\\' || c == '$' || c == '`')
      throw Error("biax study: " + field + ": " + printable(path.string()) +
                  ": expected a path without spaces, quotes, '$', '`' or control characters (it is written into the sbatch scripts)");
}

// Slurm's time formats (sbatch --time): M, M:S, H:M:S, D-H, D-H:M, D-H:M:S, with minutes and
// seconds below 60 and, after days, hours below 24.
bool valid_slurm_time(const std::string& t) {
  static const std::regex form(R"(^(?:(\d+)-)?(\d+)(?::(\d+))?(?::(\d+))?$)");
  std::smatch m;
  if (!std::regex_match(t, m, form)) return false;
  const bool days = m[1].matched;
  std::vector<long> parts;
  for (int k = 2; k <= 4; ++k)
    if (m[k].matched) parts.push_back(std::stol(m[k].str()));
  if (days) {
    // D-H, D-H:M, D-H:M:S
    if (parts[0] >= 24) return false;
    for (std::size_t k = 1; k < parts.size(); ++k)
      if (parts[k] >= 60) return false;
    return true;
  }
  // M, M:S, H:M:S: all but the first field below 60.
  for (std::size_t k = 1; k < parts.size(); ++k)
    if (parts[k] >= 60) return false;
  return true;
}

// A Slurm job name from the study's name: anything outside Slurm's word characters becomes '_'.
std::string job_name(const std::string& study_name) {
  std::string n = study_name;
  for (char& c : n)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-')) c = '_';
  return n;
}

// The #SBATCH lines every job of the study shares.
std::string common_directives(const SlurmOptions& o) {
  std::string s;
  if (!o.partition.empty()) s += "#SBATCH --partition=" + o.partition + "\n";
  if (!o.time.empty()) s += "#SBATCH --time=" + o.time + "\n";
  return s;
}

struct Task {
  std::string id;
  fs::path dir;                         // absolute
  std::vector<std::string> arguments;   // biax's, as prepared
};

std::string array_script(const std::string& name, const SlurmOptions& o, const fs::path& program, const fs::path& logs,
                         const std::vector<Task>& tasks) {
  std::string s = "#!/bin/bash\n";
  s += "# biax study " + job_name(name) + ": one array task per cell to run. Written by `biax study --backend slurm`, which submits\n";
  s += "# it with sbatch, and again (for what is missing or failed) when the same command is run again.\n";
  s += "#SBATCH --job-name=biax-" + job_name(name) + "\n";
  s += "#SBATCH --array=0-" + std::to_string(tasks.size() - 1) + (o.max_parallel > 0 ? "%" + std::to_string(o.max_parallel) : "") + "\n";
  s += "#SBATCH --ntasks=1\n";
  s += "#SBATCH --cpus-per-task=" + std::to_string(o.cpus_per_task) + "\n";
  s += common_directives(o);
  s += o.requeue ? "#SBATCH --requeue\n" : "#SBATCH --no-requeue\n";
  // Task k's output is logs/k.log, a link to its run folder's log.txt; appended, so a resumed or
  // requeued task adds to the log of the run's earlier parts.
  s += "#SBATCH --output=" + (logs / "%a.log").string() + "\n";
  s += "#SBATCH --open-mode=append\n";
  std::error_code ec;
  s += "#SBATCH --chdir=" + fs::current_path(ec).string() + "\n";
  s += "\nBIAX=" + sh_quote(program.string()) + "\n";
  s += "case \"$SLURM_ARRAY_TASK_ID\" in\n";
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    s += "  " + std::to_string(k) + ") DIR=" + sh_quote(tasks[k].dir.string()) + "; ARGS=(";
    for (std::size_t a = 0; a < tasks[k].arguments.size(); ++a) {
      if (a) s += ' ';
      s += sh_quote(tasks[k].arguments[a]);
    }
    s += ") ;;\n";
  }
  s += "  *) echo \"biax study: no cell for array task $SLURM_ARRAY_TASK_ID\" >&2; exit 2 ;;\n";
  s += "esac\n";
  s += "# Finished already (a requeue after the end): nothing to do. Part-way (a checkpoint and its\n";
  s += "# configuration, no summary): resume, whatever the run table said when this was written.\n";
  s += "if [ -f \"$DIR/summary.json\" ]; then echo \"biax study: $DIR is finished\"; exit 0; fi\n";
  s += "if [ -f \"$DIR/checkpoint/protocol.json\" ] && [ -f \"$DIR/config.toml\" ]; then ARGS=(simulate --resume \"$DIR\"); fi\n";
  s += "echo \"biax study: slurm task ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID} on $(hostname), ${SLURM_CPUS_PER_TASK:-1} cpu(s): biax ${ARGS[*]}\"\n";
  s += "exec \"$BIAX\" \"${ARGS[@]}\"\n";
  return s;
}

std::string collect_script(const std::string& name, const SlurmOptions& o, const fs::path& program, const fs::path& study_dir) {
  std::string s = "#!/bin/bash\n";
  s += "# biax study " + job_name(name) + ": gathers the results once the runs have ended (submitted with --dependency=afterany:<array>).\n";
  s += "#SBATCH --job-name=biax-" + job_name(name) + "-collect\n";
  s += "#SBATCH --ntasks=1\n";
  s += "#SBATCH --cpus-per-task=1\n";
  s += common_directives(o);
  s += "#SBATCH --output=" + (study_dir / "slurm" / "collect.log").string() + "\n";
  s += "#SBATCH --open-mode=append\n";
  s += "\nexec " + sh_quote(program.string()) + " study collect " + sh_quote(study_dir.string()) + "\n";
  return s;
}

// sbatch --parsable prints "<id>" or "<id>;<cluster>".
std::string submit(const std::vector<std::string>& argv) {
  const slurm::CommandResult r = slurm::run_command(argv);
  std::string id = r.out.substr(0, r.out.find_first_of(";\n"));
  if (r.exit_code != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos) {
    std::string why = r.err.empty() ? r.out : r.err;
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
    if (why.find('\n') != std::string::npos) why = why.substr(why.rfind('\n') + 1);
    throw Error("biax study: sbatch " + argv.back() + " failed" + (why.empty() ? "" : ": " + why));
  }
  return id;
}

class SlurmExecutor final : public Executor {
 public:
  SlurmExecutor(const SlurmOptions& o, const fs::path& study_dir, SlurmSubmission* submission)
      : options_(o), study_dir_(fs::absolute(study_dir)), submission_(submission) {
    if (options_.cpus_per_task < 1) throw Error("biax study: --cpus-per-task: expected at least 1");
    if (options_.max_parallel < 0) throw Error("biax study: --max-parallel: expected 0 (no limit) or more");
    if (options_.program.empty()) options_.program = own_program();
    options_.program = fs::absolute(options_.program);
  }
  std::string name() const override {
    return std::string("slurm") + (options_.dry_run ? " (dry run)" : "") + ", " + std::to_string(options_.cpus_per_task) + " cpu(s) per task";
  }
  bool waits_for_jobs() const override { return false; }

  std::vector<JobOutcome> run(const std::vector<RunJob>& jobs, const std::function<void(const JobOutcome&)>& on_end,
                              const std::function<void(const ExecutorStatus&)>&) override {
    SlurmSubmission result;
    std::vector<JobOutcome> outcomes(jobs.size());
    const fs::path slurm_dir = study_dir_ / "slurm";
    ensure_directory(slurm_dir);
    std::vector<slurm::Submission> history = slurm::read_jobs(study_dir_);
    slurm::Queue queue;
    std::set<std::string> live_arrays;
    const std::vector<std::size_t> to_submit = cells_to_submit(jobs, history, queue, outcomes, result, live_arrays);
    std::vector<std::size_t> task_job;
    const std::vector<Task> tasks = prepare_tasks(jobs, to_submit, on_end, outcomes, task_job);
    result.tasks = static_cast<int>(tasks.size());
    if (!tasks.empty()) {
      const fs::path logs = link_task_logs(slurm_dir, history.size() + 1, tasks);
      const std::string name = study_name();
      result.array_script = slurm_dir / "study_array.sbatch";
      result.collect_script = slurm_dir / "collect.sbatch";
      write_file_atomic(result.array_script, array_script(name, options_, options_.program, logs, tasks));
      write_file_atomic(result.collect_script, collect_script(name, options_, options_.program, study_dir_));
      if (options_.dry_run) {
        for (std::size_t k = 0; k < tasks.size(); ++k) {
          JobOutcome& out = outcomes[task_job[k]];
          out.ok = out.dry_run = true;
          out.last_log_line = "dry run: not submitted (array task " + std::to_string(k) + " of " + result.array_script.string() + ")";
        }
      } else {
        submit_tasks(tasks, task_job, queue, live_arrays, history, outcomes, result);
      }
    }
    for (std::size_t i = 0; i < jobs.size(); ++i)
      if (outcomes[i].ok && on_end) on_end(outcomes[i]);
    if (submission_) *submission_ = result;
    return outcomes;
  }

 private:
  // A cell whose task of an earlier submission Slurm still holds is left to it: submitting it
  // again would run two tasks on one folder. Those cells' outcomes are set (submitted, their
  // arrays into live_arrays); the others are returned. The queue is read into `queue`.
  std::vector<std::size_t> cells_to_submit(const std::vector<RunJob>& jobs, const std::vector<slurm::Submission>& history,
                                           slurm::Queue& queue, std::vector<JobOutcome>& outcomes, SlurmSubmission& result,
                                           std::set<std::string>& live_arrays) const {
    const auto task_of = slurm::latest_task_of_cells(history);
    if (!history.empty() && !options_.dry_run) {
      queue = slurm::read_queue();
      if (!queue.ok) spdlog::warn("study: cannot read the queue ({}); cells of earlier submissions may be submitted twice", queue.error);
    }
    std::vector<std::size_t> to_submit;
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      outcomes[i].id = jobs[i].id;
      const auto task = task_of.find(jobs[i].id);
      const auto queued = task == task_of.end() ? queue.state.end() : queue.state.find(task->second);
      if (queued != queue.state.end()) {
        outcomes[i].ok = outcomes[i].submitted = true;
        outcomes[i].last_log_line = "still in the queue as task " + task->second + " (" + queued->second + ")";
        result.still_queued.push_back(jobs[i].id);
        live_arrays.insert(task->second.substr(0, task->second.find('_')));
        spdlog::info("study: {} is {} as Slurm task {}; not submitted again", jobs[i].id, queued->second, task->second);
        continue;
      }
      to_submit.push_back(i);
    }
    return to_submit;
  }

  // Each run prepared (input.toml, study_run.json) with the task's cpus as its threads; a
  // resumed run keeps the count it started with. A run that cannot be prepared ends at once.
  std::vector<Task> prepare_tasks(const std::vector<RunJob>& jobs, const std::vector<std::size_t>& to_submit,
                                  const std::function<void(const JobOutcome&)>& on_end, std::vector<JobOutcome>& outcomes,
                                  std::vector<std::size_t>& task_job) const {
    std::vector<Task> tasks;
    for (std::size_t i : to_submit) {
      const RunJob& job = jobs[i];
      const int threads = job.fixed_threads > 0 ? job.fixed_threads : options_.cpus_per_task;
      if (threads > options_.cpus_per_task)
        spdlog::warn("study: {} resumes with the {} threads it started with, more than --cpus-per-task {}", job.id, threads,
                     options_.cpus_per_task);
      outcomes[i].threads = threads;
      try {
        ensure_directory(job.dir);
        tasks.push_back({job.id, fs::absolute(job.dir), job.prepare(threads)});
        task_job.push_back(i);
      } catch (const std::exception& e) {
        outcomes[i].last_log_line = e.what();
        if (on_end) on_end(outcomes[i]);
      }
    }
    return tasks;
  }

  // Task k's output: logs/<submission>/k.log -> its run's log.txt (a folder per submission, so
  // a task of an earlier array that is requeued still finds its own run's log).
  static fs::path link_task_logs(const fs::path& slurm_dir, std::size_t submission, const std::vector<Task>& tasks) {
    const fs::path logs = slurm_dir / "logs" / std::to_string(submission);
    std::error_code ec;
    fs::remove_all(logs, ec);
    ensure_directory(logs);
    for (std::size_t k = 0; k < tasks.size(); ++k) {
      fs::create_symlink(tasks[k].dir / "log.txt", logs / (std::to_string(k) + ".log"), ec);
      if (ec) throw Error((logs / (std::to_string(k) + ".log")).string() + ": cannot link it to the run's log: " + ec.message());
    }
    return logs;
  }

  // sbatch of the array, then of the collect job after it and every array still running (the
  // earlier collect jobs not yet started cancelled); jobs.json holds both.
  void submit_tasks(const std::vector<Task>& tasks, const std::vector<std::size_t>& task_job, const slurm::Queue& queue,
                    const std::set<std::string>& live_arrays, std::vector<slurm::Submission>& history,
                    std::vector<JobOutcome>& outcomes, SlurmSubmission& result) const {
    result.array_job = submit({"sbatch", "--parsable", result.array_script.string()});
    // Recorded at once: a failure of the next sbatch must not lose the array's id.
    slurm::Submission record{result.array_job, "", {}, now_utc()};
    for (const auto& t : tasks) record.tasks.push_back(t.id);
    history.push_back(record);
    slurm::write_jobs(study_dir_, history);
    std::string dependency = "afterany:" + result.array_job;
    for (const auto& a : live_arrays) dependency += ":" + a;
    result.collect_job = submit({"sbatch", "--parsable", "--dependency=" + dependency, result.collect_script.string()});
    result.submitted = true;
    // The collect jobs of earlier submissions that have not started would collect a part of
    // the study: the new one, which waits for every array still running, replaces them.
    for (const auto& s : history) {
      const auto q = queue.state.find(s.collect_job);
      if (!s.collect_job.empty() && q != queue.state.end() && q->second == "PENDING") {
        slurm::run_command({"scancel", s.collect_job});
        spdlog::info("study: cancelled the earlier collect job {} (the new one {} waits for every run)", s.collect_job, result.collect_job);
      }
    }
    history.back().collect_job = result.collect_job;
    slurm::write_jobs(study_dir_, history);
    for (std::size_t k = 0; k < tasks.size(); ++k) {
      JobOutcome& out = outcomes[task_job[k]];
      out.ok = out.submitted = true;
      out.last_log_line = "submitted as task " + result.array_job + "_" + std::to_string(k);
    }
  }

  // The study's name (study.json, which the driver has written), for the jobs' names.
  std::string study_name() const {
    try {
      return nlohmann::json::parse(read_file(study_dir_ / "study.json")).value("name", study_dir_.filename().string());
    } catch (const std::exception&) {
      return study_dir_.filename().string();
    }
  }

  SlurmOptions options_;
  fs::path study_dir_;
  SlurmSubmission* submission_;
};

}  // namespace

void validate_slurm_options(const SlurmOptions& o, const fs::path& study_dir) {
  if (!o.partition.empty()) check_script_value(o.partition, "--partition", ",");
  if (!o.time.empty() && !valid_slurm_time(o.time))
    throw Error("biax study: --time: expected Slurm's M, M:S, H:M:S, D-H, D-H:M or D-H:M:S (minutes and seconds below 60, "
                "hours below 24 after days), got '" + printable(o.time) + "'");
  check_script_path(study_dir, "--out");
  if (!o.program.empty()) check_script_path(o.program, "the biax program");
  std::error_code ec;
  check_script_path(fs::current_path(ec), "the working folder");
}

std::unique_ptr<Executor> make_slurm_executor(const SlurmOptions& options, const fs::path& study_dir, SlurmSubmission* submission) {
  validate_slurm_options(options, study_dir);
  return std::make_unique<SlurmExecutor>(options, study_dir, submission);
}

}  // namespace biax::study
