// biax study STUDY.toml --out S: the roundness study end to end (study/study.h); biax study
// collect S: its results rebuilt from the finished runs (study/collect.h).
#include <cmath>
#include <cstdio>

#include <spdlog/spdlog.h>

#include "biax/common/error.h"
#include "biax/study/collect.h"
#include "biax/study/study.h"
#include "command.h"

namespace {

struct StudyArgs {
  std::string study_file, out, calibration, collect_dir;
  std::vector<std::string> overrides, boundaries;
  int cores = 0;
  bool no_collect = false;
};

void print_results(const biax::study::StudyResults& r, const std::string& dir) {
  for (const auto& s : r.shapes)
  {
    char m[64] = "-", rm[32] = "-", band[32] = "-";
    if (s.m_cs_fitted) std::snprintf(m, sizeof m, "%.3f ± %.3f", s.m_cs.slope, s.m_cs.slope_standard_error);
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
  if (!r.missing.empty()) std::printf("  INCOMPLETE: %zu cell(s) without a complete run (see runs.csv)\n", r.missing.size());
  std::printf("results in %s (study.csv, shapes.csv, summary.json, report.html, figures/)\n", dir.c_str());
}

void run(const StudyArgs& a) {
  if (a.study_file.empty()) throw biax::Error("biax study: expected a study file (e.g. examples/study.toml), or `biax study collect DIR`");
  if (a.out.empty()) throw biax::Error("biax study: --out: expected the study folder");
  const biax::study::StudyConfig config = biax::study::load_study_config(a.study_file, a.overrides, a.calibration, a.boundaries);
  biax::study::StudyOptions options;
  options.out_dir = a.out;
  options.cores = a.cores;
  options.collect = false;
  const biax::study::StudySummary summary = biax::study::run_study(config, options);
  std::printf("%s\n", summary.brief_report().c_str());
  if (a.no_collect || summary.submitted > 0) return;
  print_results(biax::study::collect_study(a.out), a.out);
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
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--set", args->overrides, "A biax simulate key for every run, e.g. --set material.shear_modulus=26e9 (repeatable)")
      ->type_name("KEY=VALUE");
  sub->add_option("--calibration", args->calibration, "Take G from this biax calibrate folder's calibration.json")
      ->check(CLI::ExistingDirectory);
  sub->add_option("--boundary", args->boundaries, "Boundaries to run, replacing the study file's: walls, periodic (comma separated)")
      ->delimiter(',');
  sub->add_flag("--no-collect", args->no_collect, "Run only; collect later with biax study collect DIR");
  CLI::App* collect = sub->add_subcommand("collect", "Rebuild study.csv, shapes.csv, summary.json, figures and report.html from the finished runs");
  collect->add_option("dir", args->collect_dir, "Study folder")->required()->check(CLI::ExistingDirectory);
  collect->callback([args] { print_results(biax::study::collect_study(args->collect_dir), args->collect_dir); });
  sub->callback([args, collect] {
    if (collect->parsed()) return;
    run(*args);
  });
});

}  // namespace
