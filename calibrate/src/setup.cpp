#include "biax/calibrate/setup.h"

#include <cmath>
#include <cstdio>

#include "biax/common/error.h"

namespace biax::calibrate {

void bind_calibration_config(ConfigSchema& s, CalibrationSetup& c) {
  biaxial::bind_biaxial_config(s, c.model);
  CalibrationOptions& o = c.calibration;
  s.add("calibration.parameters", &c.parameter_keys, "-", "model keys to fit, comma separated");
  s.add("calibration.initial", &c.initial, "(key's unit)", "initial value of each fitted parameter").positive();
  s.add("calibration.lower", &c.lower, "(key's unit)", "lower bound of each fitted parameter").positive();
  s.add("calibration.upper", &c.upper, "(key's unit)", "upper bound of each fitted parameter").positive();
  s.add("calibration.initial_design_runs", &o.initial_design_runs, "-", "model runs of the first design").range(2, 50);
  s.add("calibration.initial_spread", &o.initial_spread, "-", "factor between first-design points").range(1, 100, false);
  s.add("calibration.max_runs", &o.max_runs, "-", "budget of model runs").range(2, 1000);
  s.add("calibration.tolerance", &o.tolerance, "-", "stop when parameters move by less than this fraction").positive();
  s.add("calibration.parallel_runs", &o.parallel_runs, "-", "model runs at once").range(1, 64);
  s.add("calibration.packing_replicates", &o.packing_replicates, "-",
        "runs (within max_runs) at the estimate on other packing seeds; their spread joins G_sigma").range(0, 50);
  s.add("calibration.packings", &o.packings, "-",
        "packings (sample seeds) the design runs cycle through; > 1 fits the typical packing, not one").range(1, 50);
  s.add("calibration.threads_per_run", &c.threads_per_run, "-", "OpenMP threads of each run; 0 = cores / parallel_runs")
      .non_negative();
  s.add("calibration.loss", o.loss.text(), "-", "robust loss on each residual").choices(Choice<Loss>::names());
  s.add("calibration.loss_scale", &o.loss_scale, "sigma", "residual size where the robust loss sets in").positive();
  s.add("calibration.grid_start", &c.grid_start, "-", "first eps_s of the comparison grid").non_negative();
  s.add("calibration.grid_end", &c.grid_end, "-", "last eps_s of the comparison grid").positive();
  s.add("calibration.grid_points", &c.grid_points, "-", "points of the comparison grid").range(3, 10000);
  s.add("calibration.grid_spacing", c.grid_spacing.text(), "-", "sqrt: denser at small strains where G acts; linear")
      .choices(Choice<GridSpacing>::names());
  ResidualOptions& r = o.residual;
  s.add("residual.sigma_q_over_p", &r.sigma_q_over_p, "-", "measurement uncertainty of q/p").positive();
  s.add("residual.sigma_eps_v", &r.sigma_eps_v, "-", "measurement uncertainty of eps_v").positive();
  s.add("residual.sigma_r_m_deg", &r.sigma_r_m_deg, "deg", "measurement uncertainty of r_m").positive();
  s.add("residual.weight_q_over_p", &r.weight_q_over_p, "-", "weight of the q/p residuals").non_negative();
  s.add("residual.weight_eps_v", &r.weight_eps_v, "-", "weight of the eps_v residuals").non_negative();
  s.add("residual.weight_r_m", &r.weight_r_m, "-", "weight of the r_m residuals").non_negative();
  ValidationOptions& v = c.validation;
  s.add("validation.cs_window_start", &v.cs_window_start, "-", "eps_s where the critical-state window starts").range(0, 1);
  s.add("validation.cs_window_end", &v.cs_window_end, "-", "eps_s where the critical-state window ends").range(0, 1);
  s.add("validation.tolerance_cs_q_over_p", &v.tolerance_cs_q_over_p, "-", "relative tolerance on CS q/p").positive();
  s.add("validation.tolerance_final_eps_v", &v.tolerance_final_eps_v, "-", "absolute tolerance on the final eps_v").positive();
  s.add("validation.tolerance_r_m_at_20", &v.tolerance_r_m_at_20, "-", "relative tolerance on r_m at eps_s = 20 %").positive();
  s.add("validation.tolerance_rms_q_over_p", &v.tolerance_rms_q_over_p, "-", "RMS tolerance on the q/p curve").positive();
  s.add("validation.tolerance_rms_eps_v", &v.tolerance_rms_eps_v, "-", "RMS tolerance on the eps_v curve").positive();
  s.add("validation.tolerance_rms_r_m_deg", &v.tolerance_rms_r_m_deg, "deg", "RMS tolerance on the r_m curve").positive();
  s.add("validation.curve_smoothing", &v.curve_smoothing, "-",
        "eps_s window of the moving average on both curves before the RMS comparisons (stick-slip of one packing is not the other's)")
      .non_negative();
}

std::vector<std::string> split_keys(const std::string& keys) {
  std::vector<std::string> out;
  std::string current;
  for (char ch : keys + ",") {
    if (ch == ',') {
      const auto b = current.find_first_not_of(' '), e = current.find_last_not_of(' ');
      if (b != std::string::npos) out.push_back(current.substr(b, e - b + 1));
      current.clear();
    } else {
      current += ch;
    }
  }
  return out;
}

void finish_calibration_setup(CalibrationSetup& c, const std::string& source) {
  const auto keys = split_keys(c.parameter_keys);
  if (keys.empty()) throw Error(source + ": key 'calibration.parameters': expected at least one model key");
  if (c.initial.size() != keys.size() || c.lower.size() != keys.size() || c.upper.size() != keys.size())
    throw Error(source + ": keys 'calibration.initial', 'lower', 'upper': expected one value per parameter (" +
                std::to_string(keys.size()) + ")");
  // Each key must be a numeric model key.
  biaxial::BiaxialConfig probe;
  ConfigSchema schema;
  biaxial::bind_biaxial_config(schema, probe);
  c.calibration.parameters.clear();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const ConfigKey* key = schema.find(keys[i]);
    if (!key || key->target.index() != 0)
      throw Error(source + ": key 'calibration.parameters': '" + keys[i] + "' is not a numeric key of the model");
    Parameter p;
    p.name = keys[i];
    p.unit = key->unit;
    p.initial = c.initial[i];
    p.lower = c.lower[i];
    p.upper = c.upper[i];
    c.calibration.parameters.push_back(p);
  }
  if (c.grid_end <= c.grid_start) throw Error(source + ": key 'calibration.grid_end': expected above grid_start");
  if (c.grid_end > c.model.final_shear_strain + 1e-12)
    throw Error(source + ": key 'calibration.grid_end': expected at most loading.final_shear_strain (" +
                format_number(c.model.final_shear_strain) + ")");
  c.calibration.validate();
  c.validation.validate();
}

std::vector<double> strain_grid(const CalibrationSetup& c) {
  if (c.grid_spacing == GridSpacing::linear) return make_grid(c.grid_start, c.grid_end, c.grid_points);
  std::vector<double> grid;
  const double a = std::sqrt(c.grid_start), b = std::sqrt(c.grid_end);
  for (int i = 0; i < c.grid_points; ++i) {
    const double s = a + (b - a) * i / (c.grid_points - 1);
    grid.push_back(s * s);
  }
  return grid;
}

ModelConfig model_config(const std::string& model_toml, const ExperimentMeta& e, const std::vector<std::string>& keys,
                         const std::vector<double>& values, const std::vector<std::string>& extra) {
  ModelConfig m;
  ConfigSchema schema;
  biaxial::bind_biaxial_config(schema, m.config);
  schema.load_text(model_toml, "model configuration");
  char buf[64];
  auto set = [&](const std::string& key, double v) {
    std::snprintf(buf, sizeof buf, "%.12g", v);
    schema.apply_override(key + "=" + buf, "experiment " + e.name);
  };
  schema.apply_override("sample.shape=" + e.shape.name(), "experiment " + e.name);
  if (e.shape == biaxial::RodShape::polygon) schema.apply_override("sample.corners=" + std::to_string(e.corners), "experiment " + e.name);
  set("loading.sigma3", e.sigma3);
  set("sample.big_diameter", e.big_diameter);
  set("sample.small_diameter", e.small_diameter);
  set("sample.big_mass_fraction", e.big_mass_fraction);
  for (std::size_t i = 0; i < keys.size(); ++i) set(keys[i], values[i]);
  for (const auto& o : extra) schema.apply_override(o, "model run");
  schema.validate("model configuration");
  m.config.validate("model configuration");
  m.toml = schema.to_toml();
  m.json = schema.to_json();
  return m;
}

}  // namespace biax::calibrate
