// biax evaluate: accuracy of a trajectories (or features) table against a render's groundtruth.csv.
#include <memory>

#include <spdlog/spdlog.h>

#include "biax/common/atomic_file.h"
#include "biax/common/csv.h"
#include "biax/common/run_info.h"
#include "biax/synthetic/evaluate.h"
#include "command.h"

namespace {

struct EvaluateArgs {
  std::string tracked, truth, out;
  biax::synthetic::EvaluateOptions options;
};

biax::cli::CommandRegistration reg(90, [](CLI::App& app) {
  auto a = std::make_shared<EvaluateArgs>();
  auto* sub = app.add_subcommand("evaluate",
                                 "Compare a trajectories.csv (or a feature table) with a groundtruth.csv of `biax render`: "
                                 "recall, precision, centre/radius/orientation errors (px, deg), identity switches, r_m and "
                                 "rotation ratio at the last frame");
  sub->add_option("TRAJECTORIES", a->tracked, "Tracked or detected table (CSV: frame, x, y [, r, size, angle, theta, particle])")->required();
  sub->add_option("GROUNDTRUTH", a->truth, "groundtruth.csv written by biax render")->required();
  sub->add_option("--out", a->out, "Write the report as JSON here");
  sub->add_option("--match-radius", a->options.match_radius_px, "Match radius in px (0 = half the smallest truth radius)")
      ->capture_default_str();
  sub->callback([a] {
    const biax::CsvTable tracked = biax::read_csv(a->tracked);
    const biax::CsvTable truth = biax::read_csv(a->truth);
    const auto report = biax::synthetic::evaluate_tracking(tracked, truth, a->options);
    std::printf("%s\n", report.brief_report().c_str());
    if (!a->out.empty()) {
      nlohmann::json j = report.to_json();
      j["tracked_file"] = a->tracked;
      j["groundtruth_file"] = a->truth;
      j["run"] = biax::run_metadata();
      biax::write_file_atomic(a->out, j.dump(2) + "\n");
    }
  });
});

}  // namespace
