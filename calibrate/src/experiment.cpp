#include "biax/calibrate/experiment.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "biax/biaxial/config.h"
#include "biax/biaxial/history.h"
#include "biax/common/atomic_file.h"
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
  schema.add("experiment.shape", m.shape.text(), "-", "rod cross-section").choices(Choice<biaxial::RodShape>::names());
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
  if (m.shape == biaxial::RodShape::polygon && m.corners < 3)
    throw Error(path.string() + ": key 'experiment.corners': expected >= 3 for shape = \"polygon\"");
  if (m.name.empty()) m.name = path.parent_path().filename().string();
  return m;
}

// The principal strains from eps_1, eps_3 or from the wall displacements.
void load_strains(const CsvTable& loads, const std::string& loads_path, const ExperimentMeta& meta,
                  std::vector<double>& eps_1, std::vector<double>& eps_3) {
  const std::size_t n = loads.size();
  if (loads.has_column("eps_1") && loads.has_column("eps_3")) {
    eps_1 = loads.numbers("eps_1");
    eps_3 = loads.numbers("eps_3");
  } else if (loads.has_column("top_displacement") && loads.has_column("right_displacement")) {
    // Inward displacements shorten the sample: eps = displacement / initial length.
    const auto top = loads.numbers("top_displacement");
    const auto right = loads.numbers("right_displacement");
    for (std::size_t i = 0; i < n; ++i) {
      eps_1.push_back((top[i] - top[0]) / meta.box_height);
      eps_3.push_back((right[i] - right[0]) / meta.box_width);
    }
  } else {
    throw Error(loads_path + ": expected strain columns eps_1, eps_3 or wall displacement columns "
                "top_displacement, right_displacement");
  }
}

// The principal stresses from sigma_1, sigma_3 or from the wall forces, into e.sigma_1, sigma_3.
void load_stresses(const CsvTable& loads, const std::string& loads_path, const std::vector<double>& eps_1,
                   const std::vector<double>& eps_3, Experiment& e) {
  const std::size_t n = loads.size();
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
    throw Error(loads_path + ": expected stress columns sigma_1, sigma_3 or wall force columns "
                "top_force, right_force");
  }
}

// The frame column, or the row numbers.
std::vector<long long> load_frames(const CsvTable& loads) {
  const std::size_t n = loads.size();
  std::vector<long long> frames;
  if (loads.has_column("frame")) {
    const std::size_t c = loads.column("frame");
    for (std::size_t i = 0; i < n; ++i) frames.push_back(loads.integer(i, c));
  } else {
    for (std::size_t i = 0; i < n; ++i) frames.push_back(static_cast<long long>(i));
  }
  return frames;
}

// rotation.csv's r_m by frame.
std::map<long long, double> load_rotations(const std::filesystem::path& rotation_path) {
  if (!std::filesystem::exists(rotation_path))
    throw Error(rotation_path.string() + ": expected the rotations tracked from the frames (run `biax track "
                "FRAMES --loads loads.csv --out DIR` and copy DIR/rotation.csv here)");
  const CsvTable rotation = read_csv(rotation_path);
  const std::size_t c_frame = rotation.column("frame"), c_rm = rotation.column("r_m");
  std::map<long long, double> r_m_by_frame;
  for (std::size_t i = 0; i < rotation.size(); ++i) r_m_by_frame[rotation.integer(i, c_frame)] = rotation.number_or_missing(i, c_rm);
  return r_m_by_frame;
}

// One row of the load log on the way to the curves (r_m NaN where not photographed).
struct CurveRow {
  double eps_s, eps_v, q_over_p, r_m;
  long long frame;
};

// Rows with frame >= 0 were photographed and must have a rotation; the others are load-log
// entries between photographs. eps_s kept strictly increasing.
std::vector<CurveRow> curve_rows(const std::vector<double>& eps_1, const std::vector<double>& eps_3, const Experiment& e,
                                 const std::vector<long long>& frames, const std::map<long long, double>& r_m_by_frame,
                                 const std::filesystem::path& rotation_path) {
  std::vector<CurveRow> rows;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    double r_m = std::nan("");
    if (frames[i] >= 0) {
      const auto it = r_m_by_frame.find(frames[i]);
      if (it == r_m_by_frame.end())
        throw Error(rotation_path.string() + ": column 'frame': expected a row for frame " + std::to_string(frames[i]) +
                    " of loads.csv (every photographed frame needs its rotation)");
      r_m = it->second;
    }
    const double eps_s = eps_1[i] - eps_3[i];
    if (!rows.empty() && !(eps_s > rows.back().eps_s)) continue;  // keep eps_s strictly increasing
    rows.push_back({eps_s, eps_1[i] + eps_3[i], stress_ratio(e.sigma_1[i], e.sigma_3[i]), r_m, frames[i]});
  }
  return rows;
}

// The rows from the first photographed to the last, the r_m of those between photographs
// interpolated in eps_s between the photographed rows around them, into e.frames and e.curves.
void photographed_span_into(std::vector<CurveRow>& rows, const std::string& loads_path, Experiment& e) {
  std::size_t first = rows.size(), last = 0;
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (!std::isnan(rows[i].r_m)) {
      first = std::min(first, i);
      last = i;
    }
  if (first == rows.size()) throw Error(loads_path + ": column 'frame': expected photographed rows (frame >= 0)");
  for (std::size_t i = first, previous = first; i <= last; ++i) {
    if (!std::isnan(rows[i].r_m)) {
      previous = i;
      continue;
    }
    std::size_t next = i + 1;
    while (std::isnan(rows[next].r_m)) ++next;
    const double t = (rows[i].eps_s - rows[previous].eps_s) / (rows[next].eps_s - rows[previous].eps_s);
    rows[i].r_m = rows[previous].r_m + t * (rows[next].r_m - rows[previous].r_m);
  }
  for (std::size_t i = first; i <= last; ++i) {
    e.frames.push_back(rows[i].frame);
    e.curves.eps_s.push_back(rows[i].eps_s);
    e.curves.eps_v.push_back(rows[i].eps_v);
    e.curves.q_over_p.push_back(rows[i].q_over_p);
    e.curves.r_m_deg.push_back(rows[i].r_m);
  }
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
  std::vector<double> eps_1, eps_3;
  load_strains(loads, loads_path.string(), e.meta, eps_1, eps_3);
  load_stresses(loads, loads_path.string(), eps_1, eps_3, e);
  const std::vector<long long> frames = load_frames(loads);
  const auto rotation_path = folder / "rotation.csv";
  const std::map<long long, double> r_m_by_frame = load_rotations(rotation_path);
  std::vector<CurveRow> rows = curve_rows(eps_1, eps_3, e, frames, r_m_by_frame, rotation_path);
  photographed_span_into(rows, loads_path.string(), e);
  return e;
}

void write_experiment_from_simulation(const std::filesystem::path& run_dir, const std::filesystem::path& out_dir,
                                      const std::string& name, const std::filesystem::path& rotation_csv) {
  biaxial::BiaxialConfig c;
  ConfigSchema schema;
  biaxial::bind_biaxial_config(schema, c);
  schema.load_file(run_dir / "config.toml");
  const CsvTable frames = read_csv(run_dir / "frames" / "loads.csv");
  const auto history = biaxial::read_history(run_dir / "history.csv");
  ensure_directory(out_dir);
  char meta[1024];
  std::snprintf(meta, sizeof meta,
                "# Synthetic experiment made by the DEM (%s)\n[experiment]\nname = \"%s\"\nshape = \"%s\"\ncorners = %d\n"
                "sigma3 = %.10g\nrod_length = %.10g\nbig_diameter = %.10g\nsmall_diameter = %.10g\nbig_mass_fraction = %.10g\n",
                run_dir.string().c_str(), name.c_str(), c.shape.name().c_str(), c.shape == biaxial::RodShape::polygon ? c.corners : 0, c.sigma3,
                c.thickness, c.big_diameter, c.small_diameter, c.big_mass_fraction);
  write_file_atomic(out_dir / "meta.toml", meta);

  struct Row {
    long long frame;
    double eps_1, eps_3, sigma_1, sigma_3;
  };
  std::vector<Row> rows;
  for (const auto& h : history) rows.push_back({-1, h.eps_1, h.eps_3, h.sigma_1, h.sigma_3});
  const auto f_frame = frames.column("frame"), f_e1 = frames.column("eps_1"), f_e3 = frames.column("eps_3"),
             f_s1 = frames.column("sigma_1"), f_s3 = frames.column("sigma_3");
  for (std::size_t i = 0; i < frames.size(); ++i)
    rows.push_back({frames.integer(i, f_frame), frames.number(i, f_e1), frames.number(i, f_e3), frames.number(i, f_s1),
                    frames.number(i, f_s3)});
  std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
    const double ea = a.eps_1 - a.eps_3, eb = b.eps_1 - b.eps_3;
    return ea < eb || (ea == eb && a.frame > b.frame);  // a photographed row wins a tie
  });
  CsvWriter w(out_dir / "loads.csv", {"frame", "eps_1", "eps_3", "sigma_1", "sigma_3"}, 12);
  double last_eps_s = -1;
  for (const auto& r : rows) {
    const double eps_s = r.eps_1 - r.eps_3;
    if (eps_s <= last_eps_s && r.frame < 0) continue;  // duplicate strain of a photographed row
    last_eps_s = std::max(last_eps_s, eps_s);
    w << r.frame << r.eps_1 << r.eps_3 << r.sigma_1 << r.sigma_3;
    w.end_row();
  }
  w.commit();
  const std::filesystem::path source = rotation_csv.empty() ? run_dir / "frames" / "rotation_truth.csv" : rotation_csv;
  write_file_atomic(out_dir / "rotation.csv", read_file(source));
}

}  // namespace biax::calibrate
