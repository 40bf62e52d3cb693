#include "biax/common/particle_state.h"

#include <algorithm>
#include <optional>

#include <cmath>

#include "biax/common/csv.h"
#include "biax/common/error.h"

namespace biax {

std::vector<Point2> regular_polygon_vertices(int corners, double inscribed_radius, double angle,
                                             double center_x, double center_y) {
  std::vector<Point2> vertices(static_cast<std::size_t>(corners));
  const double circumradius = inscribed_radius / std::cos(M_PI / corners);
  for (int k = 0; k < corners; ++k) {
    const double a = angle + (2 * k + 1) * M_PI / corners;
    vertices[static_cast<std::size_t>(k)] = {center_x + circumradius * std::cos(a),
                                             center_y + circumradius * std::sin(a)};
  }
  return vertices;
}

void write_particle_states(const std::filesystem::path& path, const std::vector<ParticleState>& states) {
  // The contacts column only when the source knows them (the DEM does, a tracker does not).
  const bool contacts = std::any_of(states.begin(), states.end(), [](const ParticleState& s) { return s.contacts >= 0; });
  std::vector<std::string> columns = {"frame", "particle", "x", "y", "angle", "corners", "inscribed_radius", "size"};
  if (contacts) columns.push_back("contacts");
  CsvWriter w(path, columns, 12);
  for (const auto& s : states) {
    w << s.frame << s.particle << s.x << s.y << s.angle << s.corners << s.inscribed_radius << s.size;
    if (contacts) w << static_cast<long long>(s.contacts);
    w.end_row();
  }
  w.commit();
}

std::vector<ParticleState> read_particle_states(const std::filesystem::path& path) {
  const CsvTable t = read_csv(path);
  const std::size_t c_frame = t.column("frame"), c_particle = t.column("particle"), c_x = t.column("x"),
                    c_y = t.column("y"), c_angle = t.column("angle"), c_corners = t.column("corners"),
                    c_radius = t.column("inscribed_radius"), c_size = t.column("size");
  const std::optional<std::size_t> c_contacts = t.find_column("contacts");
  std::vector<ParticleState> states(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    ParticleState& s = states[i];
    s.frame = t.integer(i, c_frame);
    s.particle = t.integer(i, c_particle);
    s.x = t.number(i, c_x);
    s.y = t.number(i, c_y);
    s.angle = t.number(i, c_angle);
    const long long corners = t.integer(i, c_corners);
    // A polygon of more corners than this is a disk for every purpose of biax (the study's
    // shapes have 5 to 20), and a reader of the file allocates by it: 1e9 corners is refused.
    constexpr long long kMaxCorners = 1000;
    if (corners != 0 && (corners < 3 || corners > kMaxCorners))
      throw Error(path.string() + ":" + std::to_string(t.line_numbers[i]) +
                  ": column 'corners': expected 0 (disk) or 3 to " + std::to_string(kMaxCorners) + ", got " +
                  std::to_string(corners));
    s.corners = static_cast<int>(corners);
    s.inscribed_radius = t.number(i, c_radius);
    s.size = static_cast<int>(t.integer(i, c_size));
    if (c_contacts) s.contacts = static_cast<int>(t.integer(i, *c_contacts));
    const std::string where = path.string() + ":" + std::to_string(t.line_numbers[i]);
    if (!(s.inscribed_radius > 0)) throw Error(where + ": column 'inscribed_radius': expected a positive radius in m");
    if (c_contacts && s.contacts < 0) throw Error(where + ": column 'contacts': expected a contact count >= 0");
    if (s.size != 0 && s.size != 1) throw Error(where + ": column 'size': expected 0 (small) or 1 (big)");
    if (!std::isfinite(s.x) || !std::isfinite(s.y) || !std::isfinite(s.angle)) throw Error(where + ": expected finite x, y and angle");
  }
  return states;
}

}  // namespace biax
