#include "biax/analysis/state_pairs.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "biax/common/error.h"

namespace biax::analysis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

struct Row {
  Point2 p;
  double rotation = kNaN;  // theta (deg, cumulative) or angle (rad, absolute)
  double radius = kNaN;
};

}  // namespace

std::vector<long long> table_frames(const CsvTable& table) {
  const std::size_t frame = table.column("frame");
  std::vector<long long> frames;
  for (std::size_t i = 0; i < table.size(); ++i) frames.push_back(table.integer(i, frame));
  std::sort(frames.begin(), frames.end());
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
  return frames;
}

MatchedStates match_states(const CsvTable& table, long long from, long long to) {
  MatchedStates m;
  m.frame_from = from, m.frame_to = to;
  const std::size_t frame = table.column("frame"), particle = table.column("particle");
  const std::size_t x = table.column("x"), y = table.column("y");
  const bool state_file = table.has_column("corners") && table.has_column("inscribed_radius") && table.has_column("angle");
  m.kind = state_file ? "particle state file" : "trajectory table";
  m.unit = state_file ? "m" : "px";
  m.y_up = state_file;
  const std::optional<std::size_t> radius = table.find_column(state_file ? "inscribed_radius" : "r");
  std::optional<std::size_t> rotation;
  if (state_file)
    rotation = table.column("angle");
  else
    rotation = table.find_column("theta");
  m.has_rotation = rotation.has_value();

  std::map<long long, Row> first, second;
  for (std::size_t i = 0; i < table.size(); ++i) {
    const long long f = table.integer(i, frame);
    if (f != from && f != to) continue;
    Row r;
    r.p = {table.number(i, x), table.number(i, y)};
    if (!std::isfinite(r.p.x) || !std::isfinite(r.p.y))
      throw Error(table.source + ": line " + std::to_string(table.line_numbers[i]) + ": x, y: expected finite numbers");
    if (rotation) r.rotation = table.number(i, *rotation);
    if (radius) r.radius = table.number(i, *radius);
    const long long id = table.integer(i, particle);
    auto& into = f == from ? first : second;
    if (!into.emplace(id, r).second)
      throw Error(table.source + ": line " + std::to_string(table.line_numbers[i]) + ": particle " + std::to_string(id) +
                  " appears twice in frame " + std::to_string(f) + "; expected one row per particle and frame");
    if (from == to) second.emplace(id, r);
  }
  if (first.empty()) throw Error(table.source + ": frame " + std::to_string(from) + ": expected in the table, it has no rows");
  if (second.empty()) throw Error(table.source + ": frame " + std::to_string(to) + ": expected in the table, it has no rows");
  for (const auto& [id, r] : first) {
    const auto s = second.find(id);
    if (s == second.end()) {
      ++m.only_in_one;
      continue;
    }
    m.ids.push_back(id);
    m.before.push_back(r.p);
    m.after.push_back(s->second.p);
    m.radius.push_back(r.radius);
    double turn = kNaN;
    if (state_file) {
      turn = std::remainder(s->second.rotation - r.rotation, 2 * kPi) * 180 / kPi;
      if (turn <= -180) turn += 360;
    } else if (rotation) {
      turn = s->second.rotation - r.rotation;
    }
    m.rotation_deg.push_back(turn);
  }
  for (const auto& [id, r] : second)
    if (!first.count(id)) ++m.only_in_one;
  if (m.ids.size() < 3)
    throw Error(table.source + ": frames " + std::to_string(from) + " and " + std::to_string(to) +
                ": expected at least 3 particles in both, found " + std::to_string(m.ids.size()));
  return m;
}

long long frame_nearest_strain(const CsvTable& loads, const std::vector<long long>& frames, double eps_s) {
  const std::size_t frame = loads.column("frame"), strain = loads.column("eps_s");
  long long best = 0;
  double best_gap = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < loads.size(); ++i) {
    const long long f = loads.integer(i, frame);
    if (!std::binary_search(frames.begin(), frames.end(), f)) continue;
    const double gap = std::abs(loads.number(i, strain) - eps_s);
    if (gap < best_gap) best_gap = gap, best = f;
  }
  if (!std::isfinite(best_gap))
    throw Error(loads.source + ": frame: expected at least one of the table's frames in the load log, found none");
  return best;
}

}  // namespace biax::analysis
