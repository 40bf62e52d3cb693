#include "biax/dem/vtk.h"

#include <iomanip>

#include "biax/common/atomic_file.h"
#include "biax/dem/measure.h"
#include "world_internal.h"

namespace biax::dem {
namespace {

template <class F>
void data_array(std::ostream& o, const char* type, const char* name, int components, std::size_t n, F value) {
  o << "<DataArray type=\"" << type << "\" Name=\"" << name << "\" NumberOfComponents=\"" << components
    << "\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < n; ++i) {
    value(o, i);
    o << '\n';
  }
  o << "</DataArray>\n";
}

}  // namespace

void write_vtk_particles(const World& w, const std::filesystem::path& path, int disk_sides) {
  AtomicFile f(path);
  std::ostream& o = f.stream();
  o << std::setprecision(10);
  const std::size_t n = w.size();
  std::vector<std::vector<Vec2>> outlines(n);
  std::size_t points = 0;
  for (std::size_t i = 0; i < n; ++i) {
    outlines[i] = world_outline(w.shapes[static_cast<std::size_t>(w.shape_index[i])], {w.x[i], w.y[i]}, w.angle[i], disk_sides);
    points += outlines[i].size();
  }
  o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n"
    << "<Piece NumberOfPoints=\"" << points << "\" NumberOfPolys=\"" << n << "\">\n<Points>\n";
  o << "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const auto& ol : outlines)
    for (const Vec2& p : ol) o << p.x << ' ' << p.y << " 0\n";
  o << "</DataArray>\n</Points>\n<Polys>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  std::size_t k = 0;
  for (const auto& ol : outlines) {
    for (std::size_t v = 0; v < ol.size(); ++v) o << k++ << ' ';
    o << '\n';
  }
  o << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  k = 0;
  for (const auto& ol : outlines) o << (k += ol.size()) << '\n';
  o << "</DataArray>\n</Polys>\n<CellData Scalars=\"size_class\">\n";
  data_array(o, "Int64", "id", 1, n, [&](std::ostream& s, std::size_t i) { s << i; });
  data_array(o, "Int32", "size_class", 1, n, [&](std::ostream& s, std::size_t i) { s << w.size_class[i]; });
  data_array(o, "Int32", "corners", 1, n, [&](std::ostream& s, std::size_t i) {
    s << w.shapes[static_cast<std::size_t>(w.shape_index[i])].corners;
  });
  data_array(o, "Float64", "velocity", 3, n, [&](std::ostream& s, std::size_t i) { s << w.vx[i] << ' ' << w.vy[i] << " 0"; });
  data_array(o, "Float64", "angular_velocity", 1, n, [&](std::ostream& s, std::size_t i) { s << w.omega[i]; });
  data_array(o, "Float64", "rotation", 1, n, [&](std::ostream& s, std::size_t i) { s << w.rotation[i]; });
  data_array(o, "Int32", "contact_count", 1, n, [&](std::ostream& s, std::size_t i) { s << w.contact_count[i]; });
  o << "</CellData>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  f.commit();
}

void write_vtk_contacts(const World& w, const std::filesystem::path& path) {
  struct Line {
    Vec2 a, b;
    double fn, fs;
    int wall;
  };
  std::vector<Line> lines;
  const PairContacts& c = w.pairs;
  for (std::size_t p = 0; p < w.neighbours.first.size(); ++p) {
    if (!c.points[p]) continue;
    const std::size_t i = w.neighbours.first[p];
    const Vec2 t = perp({c.nx[p], c.ny[p]});
    const Vec2 from{w.x[i], w.y[i]};  // to the other's centre, or its image across a periodic seam
    lines.push_back({from, from + branch_vector(w, p), c.normal_force[p], dot({c.fx[p], c.fy[p]}, t), -1});
  }
  const std::size_t n = w.size();
  for (std::size_t k = 0; k < w.walls.size(); ++k)
    for (std::uint32_t i : w.internal->wall_candidates[k]) {
      const std::size_t idx = k * n + i;
      if (!w.wall_contacts.points[idx]) continue;
      lines.push_back({{w.x[i], w.y[i]}, {w.wall_contacts.cx[idx], w.wall_contacts.cy[idx]}, w.wall_contacts.normal_force[idx],
                       w.wall_contacts.tangential_force[idx], static_cast<int>(k)});
    }
  AtomicFile f(path);
  std::ostream& o = f.stream();
  o << std::setprecision(10);
  o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n"
    << "<Piece NumberOfPoints=\"" << 2 * lines.size() << "\" NumberOfLines=\"" << lines.size() << "\">\n<Points>\n"
    << "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const Line& l : lines) o << l.a.x << ' ' << l.a.y << " 0 " << l.b.x << ' ' << l.b.y << " 0\n";
  o << "</DataArray>\n</Points>\n<Lines>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (std::size_t k = 0; k < lines.size(); ++k) o << 2 * k << ' ' << 2 * k + 1 << '\n';
  o << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t k = 0; k < lines.size(); ++k) o << 2 * (k + 1) << '\n';
  o << "</DataArray>\n</Lines>\n<CellData Scalars=\"normal_force\">\n";
  data_array(o, "Float64", "normal_force", 1, lines.size(), [&](std::ostream& s, std::size_t k) { s << lines[k].fn; });
  data_array(o, "Float64", "shear_force", 1, lines.size(), [&](std::ostream& s, std::size_t k) { s << lines[k].fs; });
  data_array(o, "Int32", "wall", 1, lines.size(), [&](std::ostream& s, std::size_t k) { s << lines[k].wall; });
  o << "</CellData>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  f.commit();
}

}  // namespace biax::dem
