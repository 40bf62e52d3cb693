#include "biax/biaxial/history.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "biax/common/csv.h"
#include "biax/common/error.h"
#include "biax/common/figure.h"

namespace biax::biaxial {
// step is written separately (an integer).
const std::vector<HistoryColumn>& history_numeric_columns() {
  static const std::vector<HistoryColumn> columns{
      {"time", &HistoryRow::time},
      {"eps_1", &HistoryRow::eps_1},
      {"eps_3", &HistoryRow::eps_3},
      {"eps_v", &HistoryRow::eps_v},
      {"eps_s", &HistoryRow::eps_s},
      {"sigma_1", &HistoryRow::sigma_1},
      {"sigma_3", &HistoryRow::sigma_3},
      {"p", &HistoryRow::p},
      {"q", &HistoryRow::q},
      {"q_over_p", &HistoryRow::q_over_p},
      {"void_ratio", &HistoryRow::void_ratio},
      {"r_m", &HistoryRow::r_m},
      {"z_m", &HistoryRow::z_m},
      {"rotation_ratio", &HistoryRow::rotation_ratio},
      {"inertial_number", &HistoryRow::inertial_number},
      {"unbalanced_force", &HistoryRow::unbalanced_force},
      {"kinetic_energy", &HistoryRow::kinetic_energy},
      {"lw_sigma_xx", &HistoryRow::lw_sigma_xx},
      {"lw_sigma_yy", &HistoryRow::lw_sigma_yy},
      {"lw_sigma_xy", &HistoryRow::lw_sigma_xy},
      {"bottom_normal_force", &HistoryRow::bottom_normal_force},
      {"bottom_tangential_force", &HistoryRow::bottom_tangential_force},
      {"right_normal_force", &HistoryRow::right_normal_force},
      {"right_tangential_force", &HistoryRow::right_tangential_force},
      {"top_normal_force", &HistoryRow::top_normal_force},
      {"top_tangential_force", &HistoryRow::top_tangential_force},
      {"left_normal_force", &HistoryRow::left_normal_force},
      {"left_tangential_force", &HistoryRow::left_tangential_force},
      {"damping_force_x", &HistoryRow::damping_force_x},
      {"damping_force_y", &HistoryRow::damping_force_y},
  };
  return columns;
}

const std::vector<std::string>& history_columns() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n{"step"};
    for (const auto& c : history_numeric_columns()) n.emplace_back(c.name);
    return n;
  }();
  return names;
}

void write_history(const std::filesystem::path& path, const std::vector<HistoryRow>& rows) {
  CsvWriter w(path, history_columns(), 10);
  for (const auto& r : rows) {
    w << r.step;
    for (const auto& c : history_numeric_columns()) w << r.*(c.member);
    w.end_row();
  }
  w.commit();
}

std::vector<HistoryRow> read_history(const std::filesystem::path& path) {
  const CsvTable t = read_csv(path);
  const std::size_t c_step = t.column("step");
  std::vector<std::size_t> index;
  for (const auto& c : history_numeric_columns()) index.push_back(t.column(c.name));
  std::vector<HistoryRow> rows(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    rows[i].step = t.integer(i, c_step);
    for (std::size_t k = 0; k < index.size(); ++k) rows[i].*(history_numeric_columns()[k].member) = t.number(i, index[k]);
  }
  return rows;
}

CriticalStateMeans critical_state(const std::vector<HistoryRow>& rows, double start, double end) {
  CriticalStateMeans cs;
  if (rows.empty()) return cs;
  const double reached = rows.back().eps_s;
  if (reached < end - 1e-9) {
    // The test ended early: the last quarter of what it reached stands in for the window.
    start = 0.75 * reached;
    end = reached;
  }
  cs.window_start = start;
  cs.window_end = end;
  for (const auto& r : rows)
    if (r.eps_s >= start - 1e-12 && r.eps_s <= end + 1e-12) {
      cs.q_over_p += r.q_over_p;
      cs.eps_v += r.eps_v;
      cs.z_m += r.z_m;
      cs.rotation_ratio += r.rotation_ratio;
      cs.r_m += r.r_m;
      ++cs.points;
    }
  if (cs.points > 0) {
    cs.q_over_p /= cs.points;
    cs.eps_v /= cs.points;
    cs.z_m /= cs.points;
    cs.rotation_ratio /= cs.points;
    cs.r_m /= cs.points;
  }
  return cs;
}

double history_at(const std::vector<HistoryRow>& rows, double eps_s, double HistoryRow::*member) {
  if (rows.empty() || eps_s < rows.front().eps_s - 1e-12 || eps_s > rows.back().eps_s + 1e-12)
    return std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 1; i < rows.size(); ++i)
    if (rows[i].eps_s >= eps_s) {
      const double span = rows[i].eps_s - rows[i - 1].eps_s;
      const double t = span > 0 ? (eps_s - rows[i - 1].eps_s) / span : 1.0;
      return rows[i - 1].*member + t * (rows[i].*member - rows[i - 1].*member);
    }
  return rows.back().*member;
}

std::vector<std::filesystem::path> write_history_figures(const std::filesystem::path& dir,
                                                         const std::vector<HistoryRow>& rows,
                                                         const std::string& title) {
  auto series = [&](const std::string& name, double HistoryRow::*member, double scale, bool y2 = false) {
    PlotSeries s;
    s.title = name;
    s.second_axis = y2;
    for (const auto& r : rows) {
      s.x.push_back(100 * r.eps_s);
      s.y.push_back(scale * (r.*member));
    }
    return s;
  };
  std::vector<std::filesystem::path> out;
  PlotSpec stress;
  stress.title = title + ": stress ratio and volumetric strain";
  stress.xlabel = "deviatoric strain {/Symbol e}_s (%)";
  stress.ylabel = "stress ratio q/p";
  stress.y2label = "volumetric strain {/Symbol e}_v (%, compression positive)";
  stress.series = {series("q/p", &HistoryRow::q_over_p, 1.0), series("{/Symbol e}_v", &HistoryRow::eps_v, 100.0, true)};
  out.push_back(write_figure(dir, "stress_strain", stress).png);

  PlotSpec micro;
  micro.title = title + ": rotation and coordination";
  micro.xlabel = "deviatoric strain {/Symbol e}_s (%)";
  micro.ylabel = "r_m (deg)";
  micro.y2label = "Z^m, rotation ratio small/big";
  micro.series = {series("r_m", &HistoryRow::r_m, 1.0), series("Z^m", &HistoryRow::z_m, 1.0, true),
                  series("rotation ratio", &HistoryRow::rotation_ratio, 1.0, true)};
  out.push_back(write_figure(dir, "micromechanics", micro).png);
  return out;
}

nlohmann::json to_json(const CriticalStateMeans& cs) {
  return {{"window_eps_s", {cs.window_start, cs.window_end}}, {"points", cs.points},
          {"q_over_p", cs.q_over_p},   {"eps_v", cs.eps_v},
          {"z_m", cs.z_m},             {"rotation_ratio", cs.rotation_ratio},
          {"r_m", cs.r_m}};
}

}  // namespace biax::biaxial
