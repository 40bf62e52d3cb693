// biax link FEATURES.csv --search-range R --memory M --out TRACKS.csv : trackpy's link on any
// feature table (columns frame, x, y; others carried through), adding `particle`.
#include <spdlog/spdlog.h>

#include "biax/common/csv.h"
#include "biax/common/progress.h"
#include "biax/tracking/feature_io.h"
#include "biax/tracking/link.h"
#include "command.h"

namespace {

struct LinkArgs {
  std::string features, out;
  biax::tracking::LinkOptions options;
  bool no_predict = false, no_bootstrap = false;
};

biax::cli::CommandRegistration reg(30, [](CLI::App& app) {
  auto args = std::make_shared<LinkArgs>();
  auto* sub = app.add_subcommand(
      "link", "Link a feature table (CSV with columns frame, x, y; others carried through) into "
              "trajectories with the Crocker-Grier algorithm, adding a 'particle' column");
  sub->add_option("features", args->features, "Feature table (CSV: frame, x [px], y [px], ...)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--search-range", args->options.search_range_px,
                  "Largest displacement between a particle's predicted and found position [px]")
      ->required();
  sub->add_option("--memory", args->options.memory,
                  "Frames a particle may be missing and keep its id [frames] (default 0)");
  sub->add_flag("--no-predict", args->no_predict,
                "Predict zero motion instead of each particle's (or its neighbours') velocity");
  sub->add_flag("--no-bootstrap", args->no_bootstrap,
                "Do not re-link the first step with the neighbours' displacements (see link.h)");
  sub->add_option("--max-exact-subnet", args->options.max_exact_subnet_tracks,
                  "Subnetworks with more tracks go to the assignment solver [tracks] (default 8)");
  sub->add_option("--out", args->out, "Output table (CSV: the input columns plus particle)")->required();
  sub->callback([args] {
    args->options.predict = !args->no_predict;
    args->options.bootstrap = !args->no_bootstrap;
    args->options.validate("biax link");
    const biax::CsvTable table = biax::read_csv(args->features);
    // Long links (hundreds of thousands of points per frame) show their progress on a terminal.
    biax::ProgressBar bar("link", 1);
    args->options.on_step = [&bar](std::size_t done, std::size_t steps) {
      bar.update(static_cast<double>(done) / static_cast<double>(steps), std::to_string(done) + " of " + std::to_string(steps) + " frames");
    };
    biax::tracking::LinkSummary summary;
    const biax::CsvTable linked = biax::tracking::link_table(table, args->options, &summary);
    bar.finish();
    biax::tracking::write_csv_table(args->out, linked);
    spdlog::info("{}", summary.brief_report());
    spdlog::info("wrote {} ({} rows, {} particles, {:.1f} % of the points after the first frame linked)",
                 args->out, linked.size(), summary.tracks, 100.0 * summary.linked_fraction());
  });
});

}  // namespace
