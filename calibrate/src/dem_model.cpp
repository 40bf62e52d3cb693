#include "biax/calibrate/dem_model.h"

#include <cstdio>

#include "biax/biaxial/protocol.h"
#include "biax/calibrate/setup.h"
#include "biax/common/error.h"

namespace biax::calibrate {

Curves curves_from_history(const std::vector<biaxial::HistoryRow>& rows) {
  Curves c;
  for (const auto& r : rows) {
    if (!c.eps_s.empty() && !(r.eps_s > c.eps_s.back())) continue;
    c.eps_s.push_back(r.eps_s);
    c.q_over_p.push_back(r.q_over_p);
    c.eps_v.push_back(r.eps_v);
    c.r_m_deg.push_back(r.r_m);
  }
  return c;
}

std::filesystem::path run_folder(const DemModel& m, const std::vector<double>& parameters, std::size_t experiment,
                                 int replicate) {
  std::string label;
  char buf[48];
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    const std::string& key = m.parameter_keys[i];
    const std::string leaf = key.substr(key.rfind('.') + 1);
    std::snprintf(buf, sizeof buf, "%.6g", parameters[i]);
    label += (label.empty() ? "" : "_") + leaf + "_" + buf;
  }
  if (replicate > 0) label += "_packing_" + std::to_string(replicate);
  return m.runs_dir / m.experiments[experiment].meta.name / label;
}

GridCurves run_dem(const DemModel& m, const std::vector<double>& parameters, std::size_t experiment, int replicate) {
  const Experiment& e = m.experiments[experiment];
  // Model runs need only the history: no figures, VTK, snapshots or frames.
  std::vector<std::string> overrides{"numerics.threads=" + std::to_string(m.threads_per_run), "output.figures=false",
                                     "output.vtk=false", "output.frame_interval=0", "output.snapshot_strains=[]"};
  ModelConfig mc = model_config(m.model_toml, e.meta, m.parameter_keys, parameters, overrides);
  if (replicate > 0) {
    overrides.push_back("sample.seed=" + std::to_string(mc.config.seed + kReplicateSeedStep * replicate));
    mc = model_config(m.model_toml, e.meta, m.parameter_keys, parameters, overrides);
  }
  biaxial::RunOptions options;
  options.out_dir = run_folder(m, parameters, experiment, replicate);
  options.progress = false;
  options.config_toml = mc.toml;
  options.config_json = mc.json;
  options.resume = std::filesystem::exists(options.out_dir / "checkpoint" / "protocol.json") &&
                   !std::filesystem::exists(options.out_dir / "summary.json");
  try {
    if (!std::filesystem::exists(options.out_dir / "summary.json")) (void)biaxial::run_biaxial(mc.config, options);
    const auto rows = biaxial::read_history(options.out_dir / "history.csv");
    return resample(curves_from_history(rows), m.grid, (options.out_dir / "history.csv").string());
  } catch (const Error& err) {
    throw Error("model run for " + e.meta.name + " at " + options.out_dir.filename().string() + ": " + err.what());
  }
}

ModelRun make_dem_model_run(const DemModel& model) {
  return [&model](const std::vector<double>& parameters, std::size_t experiment) {
    return run_dem(model, parameters, experiment);
  };
}

ReplicateRun make_dem_replicate_run(const DemModel& model) {
  return [&model](const std::vector<double>& parameters, std::size_t experiment, int replicate) {
    return run_dem(model, parameters, experiment, replicate);
  };
}

}  // namespace biax::calibrate
