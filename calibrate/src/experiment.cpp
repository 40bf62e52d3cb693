#include "biax/calibrate/experiment.h"

#include <cmath>
#include <map>

#include "biax/common/config.h"
#include "biax/common/csv.h"
#include "biax/common/error.h"

namespace biax::calibrate {

double stress_ratio(double s1, double s3) { return (s1 - s3) / (0.5 * (s1 + s3)); }

namespace {

ExperimentMeta load_meta(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw Error(path.string() + ": expected the experiment's meta.toml");
  ExperimentMeta m;
  ConfigSchema schema;
  schema.add("experiment.name", &m.name, "-", "label");
  schema.add("experiment.shape", &m.shape, "-", "rod cross-section").choices({"disk", "polygon"});
  schema.add("experiment.corners", &m.corners, "-", "corners of the polygonal rods (0 for disks)").range(0, 1000);
  schema.add("experiment.sigma3", &m.sigma3, "Pa", "confining pressure").positive();
  schema.add("experiment.box_width", &m.box_width, "m", "inner width").positive();
  schema.add("experiment.box_height", &m.box_height, "m", "inner height").positive();
  schema.add("experiment.rod_length", &m.rod_length, "m", "rod length").positive();
  schema.add("experiment.big_diameter", &m.big_diameter, "m", "big rod (inscribed) diameter").positive();
  schema.add("experiment.small_diameter", &m.small_diameter, "m", "small rod (inscribed) diameter").positive();
  schema.add("experiment.big_mass_fraction", &m.big_mass_fraction, "-", "mass fraction of big rods").range(0, 1, false, false);
  schema.load_file(path);
  if (m.sigma3 <= 0) throw Error(path.string() + ": key 'experiment.sigma3': expected the confining pressure in Pa");
  if (m.shape == "polygon" && m.corners < 3)
    throw Error(path.string() + ": key 'experiment.corners': expected >= 3 for shape = \"polygon\"");
  if (m.name.empty()) m.name = path.parent_path().filename().string();
  return m;
}

}  // namespace

Experiment load_experiment(const std::filesystem::path& folder) {
  if (!std::filesystem::is_directory(folder)) throw Error(folder.string() + ": expected an experiment folder");
  Experiment e;
  e.folder = folder;
  e.meta = load_meta(folder / "meta.toml");

  const auto loads_path = folder / "loads.csv";
  if (!std::filesystem::exists(loads_path)) throw Error(loads_path.string() + ": expected the load log");
  const CsvTable loads = read_csv(loads_path);
  if (loads.size() < 2) throw Error(loads_path.string() + ": expected at least two rows of shear");
  const std::size_t n = loads.size();

  std::vector<double> eps_1, eps_3;
  if (loads.has_column("eps_1") && loads.has_column("eps_3")) {
    eps_1 = loads.numbers("eps_1");
    eps_3 = loads.numbers("eps_3");
  } else if (loads.has_column("top_displacement") && loads.has_column("right_displacement")) {
    // Inward displacements shorten the sample: eps = displacement / initial length.
    const auto top = loads.numbers("top_displacement");
    const auto right = loads.numbers("right_displacement");
    for (std::size_t i = 0; i < n; ++i) {
      eps_1.push_back((top[i] - top[0]) / e.meta.box_height);
      eps_3.push_back((right[i] - right[0]) / e.meta.box_width);
    }
  } else {
    throw Error(loads_path.string() + ": expected strain columns eps_1, eps_3 or wall displacement columns "
                "top_displacement, right_displacement");
  }
  if (loads.has_column("sigma_1") && loads.has_column("sigma_3")) {
    e.sigma_1 = loads.numbers("sigma_1");
    e.sigma_3 = loads.numbers("sigma_3");
  } else if (loads.has_column("top_force") && loads.has_column("right_force")) {
    // Stress = force / loaded face area; the faces shrink as the walls move.
    const auto top = loads.numbers("top_force");
    const auto right = loads.numbers("right_force");
    for (std::size_t i = 0; i < n; ++i) {
      const double width = e.meta.box_width * (1 - eps_3[i]);
      const double height = e.meta.box_height * (1 - eps_1[i]);
      e.sigma_1.push_back(top[i] / (width * e.meta.rod_length));
      e.sigma_3.push_back(right[i] / (height * e.meta.rod_length));
    }
  } else {
    throw Error(loads_path.string() + ": expected stress columns sigma_1, sigma_3 or wall force columns "
                "top_force, right_force");
  }
  std::vector<long long> frames;
  if (loads.has_column("frame")) {
    const std::size_t c = loads.column("frame");
    for (std::size_t i = 0; i < n; ++i) frames.push_back(loads.integer(i, c));
  } else {
    for (std::size_t i = 0; i < n; ++i) frames.push_back(static_cast<long long>(i));
  }

  const auto rotation_path = folder / "rotation.csv";
  if (!std::filesystem::exists(rotation_path))
    throw Error(rotation_path.string() + ": expected the rotations tracked from the frames (run `biax track "
                "FRAMES --loads loads.csv --out DIR` and copy DIR/rotation.csv here)");
  const CsvTable rotation = read_csv(rotation_path);
  const std::size_t c_frame = rotation.column("frame"), c_rm = rotation.column("r_m");
  std::map<long long, double> r_m_by_frame;
  for (std::size_t i = 0; i < rotation.size(); ++i) r_m_by_frame[rotation.integer(i, c_frame)] = rotation.number(i, c_rm);

  for (std::size_t i = 0; i < n; ++i) {
    const auto it = r_m_by_frame.find(frames[i]);
    if (it == r_m_by_frame.end())
      throw Error(rotation_path.string() + ": column 'frame': expected a row for frame " + std::to_string(frames[i]) +
                  " of loads.csv (the two files must cover the same frames)");
    const double eps_s = eps_1[i] - eps_3[i];
    if (!e.curves.eps_s.empty() && !(eps_s > e.curves.eps_s.back())) continue;  // keep eps_s strictly increasing
    e.frames.push_back(frames[i]);
    e.curves.eps_s.push_back(eps_s);
    e.curves.eps_v.push_back(eps_1[i] + eps_3[i]);
    e.curves.q_over_p.push_back(stress_ratio(e.sigma_1[i], e.sigma_3[i]));
    e.curves.r_m_deg.push_back(it->second);
  }
  return e;
}

}  // namespace biax::calibrate
