#include "biax/analysis/state_pairs.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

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

namespace {

// The table's columns for match_states: a particle state file (m, y up, angle in rad) or a
// trajectory table (px, theta in deg), into m's kind, unit, y_up and has_rotation.
struct StateColumns {
  std::size_t frame, particle, x, y;
  bool state_file;
  std::optional<std::size_t> radius, rotation;
};
StateColumns state_columns(const CsvTable& table, MatchedStates& m) {
  StateColumns c;
  c.frame = table.column("frame"), c.particle = table.column("particle");
  c.x = table.column("x"), c.y = table.column("y");
  c.state_file = table.has_column("corners") && table.has_column("inscribed_radius") && table.has_column("angle");
  m.kind = c.state_file ? "particle state file" : "trajectory table";
  m.unit = c.state_file ? "m" : "px";
  m.y_up = c.state_file;
  c.radius = table.find_column(c.state_file ? "inscribed_radius" : "r");
  if (c.state_file)
    c.rotation = table.column("angle");
  else
    c.rotation = table.find_column("theta");
  m.has_rotation = c.rotation.has_value();
  return c;
}

// The rows of frames from and to by particle (one per particle and frame).
void rows_of_frames(const CsvTable& table, const StateColumns& c, long long from, long long to, std::map<long long, Row>& first,
                    std::map<long long, Row>& second) {
  for (std::size_t i = 0; i < table.size(); ++i) {
    const long long f = table.integer(i, c.frame);
    if (f != from && f != to) continue;
    Row r;
    r.p = {table.number(i, c.x), table.number(i, c.y)};
    if (!std::isfinite(r.p.x) || !std::isfinite(r.p.y))
      throw Error(table.source + ": line " + std::to_string(table.line_numbers[i]) + ": x, y: expected finite numbers");
    if (c.rotation) r.rotation = table.number(i, *c.rotation);
    if (c.radius) r.radius = table.number(i, *c.radius);
    const long long id = table.integer(i, c.particle);
    auto& into = f == from ? first : second;
    if (!into.emplace(id, r).second)
      throw Error(table.source + ": line " + std::to_string(table.line_numbers[i]) + ": particle " + std::to_string(id) +
                  " appears twice in frame " + std::to_string(f) + "; expected one row per particle and frame");
    if (from == to) second.emplace(id, r);
  }
  if (first.empty()) throw Error(table.source + ": frame " + std::to_string(from) + ": expected in the table, it has no rows");
  if (second.empty()) throw Error(table.source + ": frame " + std::to_string(to) + ": expected in the table, it has no rows");
}

// The particles of both frames, in id order, with their turn between them (deg); the others counted.
void pair_rows(const std::map<long long, Row>& first, const std::map<long long, Row>& second, const StateColumns& c,
               MatchedStates& m) {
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
    if (c.state_file) {
      turn = std::remainder(s->second.rotation - r.rotation, 2 * kPi) * 180 / kPi;
      if (turn <= -180) turn += 360;
    } else if (c.rotation) {
      turn = s->second.rotation - r.rotation;
    }
    m.rotation_deg.push_back(turn);
  }
  for (const auto& [id, r] : second)
    if (!first.count(id)) ++m.only_in_one;
}

}  // namespace

MatchedStates match_states(const CsvTable& table, long long from, long long to) {
  MatchedStates m;
  m.frame_from = from, m.frame_to = to;
  const StateColumns columns = state_columns(table, m);
  std::map<long long, Row> first, second;
  rows_of_frames(table, columns, from, to, first, second);
  pair_rows(first, second, columns, m);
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
