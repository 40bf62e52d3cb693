// biax study STUDY.toml --out S: the roundness study end to end (study/study.h), on this machine
// or on a Slurm cluster (--backend slurm, study/executor.h); biax study collect S: its results
// rebuilt from the finished runs (study/collect.h); biax study status S: where each cell stands
// (study/status.h).
#include <cmath>
#include <cstdio>
#include <regex>

#include <spdlog/spdlog.h>

#include "biax/common/error.h"
#include "biax/study/collect.h"
#include "biax/study/executor.h"
#include "biax/study/status.h"
#include "biax/study/run_table.h"
#include "biax/study/study.h"
#include "command.h"

namespace {

// Where the runs execute (--backend).
enum class Backend { local, slurm };
inline constexpr biax::ChoiceName<Backend> kBackendNames[] = {{Backend::local, "local"}, {Backend::slurm, "slurm"}};
constexpr std::span<const biax::ChoiceName<Backend>> choice_names(Backend) { return kBackendNames; }

struct StudyArgs {
  std::string study_file, out, calibration, collect_dir, status_dir;
  std::vector<std::string> overrides, boundaries;
  int cores = 0;
  bool no_collect = false, force = false;
  biax::Choice<Backend> backend = Backend::local;
  biax::study::SlurmOptions slurm;
  bool slurm_option_given = false;
};

void print_results(const biax::study::StudyResults& r, const std::string& dir) {
  for (const auto& s : r.shapes)
  {
    char m[80] = "-", rm[32] = "-", band[32] = "-";
    if (s.m_cs_fitted && std::isfinite(s.m_cs.slope_standard_error))
      std::snprintf(m, sizeof m, "%.3f ± %.3f", s.m_cs.slope, s.m_cs.slope_standard_error);
    else if (s.m_cs_fitted)
      std::snprintf(m, sizeof m, "%.3f (one run: no standard error)", s.m_cs.slope);
    if (std::isfinite(s.r_m30)) std::snprintf(rm, sizeof rm, "%.1f deg", s.r_m30);
    if (s.band.measured) std::snprintf(band, sizeof band, "%.0f %%", 100 * s.band.band_fraction);
    std::printf("  %-11s %-8s R = %.3f  M_cs = %s  r_m(30 %%) = %s  Z^m = %.2f  band %s\n", s.shape.c_str(), s.boundary.c_str(),
                s.roundness, m, rm, s.z_m_cs, band);
  }
  for (const auto& a : r.across) {
    if (!a.fitted) {
      std::printf("  %s: %d shape(s) with M_cs, too few for the fits across shapes\n", a.boundary.c_str(), a.shapes);
      continue;
    }
    const auto& f = a.m_cs_vs_r.chosen();
    if (f.form == biax::analysis::PowerLawForm::offset)
      std::printf("  %s: M_cs = %.3f + %.3f R^%.3f (R^2 = %.3f)\n", a.boundary.c_str(), f.c, f.a, f.b, f.r_squared);
    else
      std::printf("  %s: M_cs = %.3f R^%.3f (R^2 = %.3f)\n", a.boundary.c_str(), f.a, f.b, f.r_squared);
  }
  if (!r.missing.empty()) {
    std::printf("  INCOMPLETE: %zu cell(s) without a complete run (see runs.csv); exit status %d\n", r.missing.size(),
                biax::cli::kExitIncomplete);
    biax::cli::set_exit_status(biax::cli::kExitIncomplete);
  }
  std::printf("results in %s (study.csv, shapes.csv, summary.json, report.html, figures/)\n", dir.c_str());
}

void run(const StudyArgs& a) {
  if (a.study_file.empty()) throw biax::Error("biax study: expected a study file (e.g. examples/study.toml), or `biax study collect DIR`");
  if (a.out.empty()) throw biax::Error("biax study: --out: expected the study folder");
  const biax::study::StudyConfig config = biax::study::load_study_config(a.study_file, a.overrides, a.calibration, a.boundaries);
  (void)biax::study::build_run_table(config);  // its checks too, before any folder is made
  if (a.backend == Backend::slurm) biax::study::validate_slurm_options(a.slurm, std::filesystem::absolute(a.out));
  // After the study file and the options are known good: bad ones start nothing.
  const auto folder = biax::cli::take_output_folder(a.out, "study", a.force, biax::cli::Outputs::continue_existing);
  biax::study::StudyOptions options;
  options.out_dir = a.out;
  options.cores = a.cores;
  options.collect = false;
  if (a.backend == Backend::local) {
    if (a.slurm_option_given) throw biax::Error("biax study: --partition, --time, --cpus-per-task, --max-parallel, --requeue, --dry-run: only with --backend slurm");
    const biax::study::StudySummary summary = biax::study::run_study(config, options);
    std::printf("%s\n", summary.brief_report().c_str());
    if (summary.failed > 0) biax::cli::set_exit_status(biax::cli::kExitIncomplete);
    if (a.no_collect || summary.submitted > 0) return;
    print_results(biax::study::collect_study(a.out), a.out);
    return;
  }
  // Slurm: the tasks run elsewhere, so every path they are given is absolute.
  if (a.cores != 0) throw biax::Error("biax study: -j/--cores: not with --backend slurm (each run gets --cpus-per-task)");
  if (a.no_collect) throw biax::Error("biax study: --no-collect: not with --backend slurm (its collect job runs after the runs)");
  options.out_dir = std::filesystem::absolute(a.out);
  biax::study::SlurmSubmission submission;
  const auto executor = biax::study::make_slurm_executor(a.slurm, options.out_dir, &submission);
  options.executor = executor.get();
  const biax::study::StudySummary summary = biax::study::run_study(config, options);
  if (a.slurm.dry_run)  // nothing started: the runs that would start went into the scripts
    std::printf("%zu runs: %d reused, %d resumed and %d new written into the scripts (dry run: nothing started)\n",
                summary.runs.size(), summary.reused, summary.resumed, summary.started);
  else
    std::printf("%s\n", summary.brief_report().c_str());
  if (!submission.still_queued.empty())
    std::printf("%zu cell(s) still in Slurm's queue from an earlier submission, left to it\n", submission.still_queued.size());
  if (submission.submitted) {
    std::printf("submitted array job %s (%d task(s), %s) and collect job %s (after it)\n", submission.array_job.c_str(), submission.tasks,
                submission.array_script.c_str(), submission.collect_job.c_str());
    std::printf("watch: squeue -j %s,%s   sacct -j %s,%s   biax study status %s\n", submission.array_job.c_str(),
                submission.collect_job.c_str(), submission.array_job.c_str(), submission.collect_job.c_str(), a.out.c_str());
  } else if (submission.tasks > 0) {
    std::printf("dry run: wrote %s and %s, submitted nothing (sbatch %s, then sbatch --dependency=afterany:<its id> %s)\n",
                submission.array_script.c_str(), submission.collect_script.c_str(), submission.array_script.c_str(),
                submission.collect_script.c_str());
  } else if (summary.submitted == 0 && summary.failed == 0 && !a.slurm.dry_run) {
    print_results(biax::study::collect_study(a.out), a.out);  // nothing left to run
  }
}

void print_status(const std::string& dir) {
  const biax::study::StudyStatus status = biax::study::study_status(dir);
  std::printf("%s: %s\n", dir.c_str(), status.brief_report().c_str());
  if (status.failed > 0 || status.not_run > 0) {
    std::printf("INCOMPLETE: %d failed, %d not run; `biax study` again runs them (exit status %d)\n", status.failed,
                status.not_run, biax::cli::kExitIncomplete);
    biax::cli::set_exit_status(biax::cli::kExitIncomplete);
  }
}

biax::cli::CommandRegistration registration(60, [](CLI::App& app) {
  auto args = std::make_shared<StudyArgs>();
  CLI::App* sub = app.add_subcommand(
      "study",
      "The roundness study: every shape x pressure x boundary x seed of a study file run as a biaxial test (whole runs in "
      "parallel), finished runs reused and interrupted ones resumed, then the tables, fits, figures and report.html. "
      "`biax study collect DIR` rebuilds the results from the finished runs.");
  sub->add_option("study_file", args->study_file, "Study file (TOML: [study] shapes, sigma3, boundaries, seeds; [simulate] overrides)");
  sub->add_option("--out", args->out, "Study folder (created; the same command again finishes an interrupted study)");
  sub->add_option("-j,--cores", args->cores, "Cores in all (whole runs in parallel, threads per run from the grid; 0: all)")
      ->check(biax::cli::non_negative_number());
  sub->add_option("--set", args->overrides, "A biax simulate key for every run, e.g. --set material.shear_modulus=26e9 (repeatable)")
      ->type_name("KEY=VALUE");
  sub->add_option("--calibration", args->calibration, "Take G from this biax calibrate folder's calibration.json")
      ->check(CLI::ExistingDirectory);
  sub->add_option("--boundary", args->boundaries, "Boundaries to run, replacing the study file's: walls, periodic (comma separated)")
      ->delimiter(',');
  biax::cli::add_force_flag(sub, &args->force);
  sub->add_flag("--no-collect", args->no_collect, "Run only; collect later with biax study collect DIR");
  biax::cli::add_choice_option(sub, "--backend", &args->backend,
                               "Where the runs execute: local (this machine, default) or slurm (a job array and a collect job, submitted with sbatch)");
  auto slurm_given = [args](const auto&) { args->slurm_option_given = true; };
  sub->add_option("--partition", args->slurm.partition, "Slurm: the partition (default: the cluster's)")->each(slurm_given);
  sub->add_option("--time", args->slurm.time, "Slurm: the time limit of each run's task, HH:MM:SS (or M, M:S, D-H, D-H:M, D-HH:MM:SS); a task killed at it resumes when resubmitted")
      ->each(slurm_given);  // checked with every value written into the scripts (slurm_executor.cpp)
  sub->add_option("--cpus-per-task", args->slurm.cpus_per_task, "Slurm: cpus of each task, which are the threads of its run (default 1)")
      ->check(biax::cli::positive_number())
      ->each(slurm_given);
  sub->add_option("--max-parallel", args->slurm.max_parallel, "Slurm: tasks running at once (the array's %K; 0: no limit)")
      ->check(biax::cli::non_negative_number())
      ->each(slurm_given);
  sub->add_flag("--requeue", args->slurm.requeue, "Slurm: a preempted task requeues itself and resumes from its checkpoint")->each(slurm_given);
  sub->add_flag("--dry-run", args->slurm.dry_run, "Slurm: write the sbatch scripts (S/slurm/) and submit nothing")->each(slurm_given);
  CLI::App* collect = sub->add_subcommand("collect", "Rebuild study.csv, shapes.csv, summary.json, figures and report.html from the finished runs");
  collect->add_option("dir", args->collect_dir, "Study folder")->required()->check(CLI::ExistingDirectory);
  collect->callback([args] { print_results(biax::study::collect_study(args->collect_dir), args->collect_dir); });
  CLI::App* status = sub->add_subcommand("status", "Where each cell stands: done, running, pending, failed (from the run folders, and squeue/sacct for a study sent to Slurm)");
  status->add_option("dir", args->status_dir, "Study folder")->required()->check(CLI::ExistingDirectory);
  status->callback([args] { print_status(args->status_dir); });
  sub->callback([args, collect, status] {
    if (collect->parsed() || status->parsed()) return;
    run(*args);
  });
});

}  // namespace
