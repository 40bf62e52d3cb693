#include "biax/dem/vtk.h"

#include <cstdint>
#include <iomanip>
#include <sstream>

#include <zlib.h>

#include "biax/common/atomic_file.h"
#include "biax/dem/measure.h"
#include "world_internal.h"

namespace biax::dem {

std::string base64_encode(const void* data, std::size_t size) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* b = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= size; i += 3) {
    const std::uint32_t v = (std::uint32_t{b[i]} << 16) | (std::uint32_t{b[i + 1]} << 8) | b[i + 2];
    out += kAlphabet[v >> 18], out += kAlphabet[(v >> 12) & 63], out += kAlphabet[(v >> 6) & 63], out += kAlphabet[v & 63];
  }
  if (i < size) {
    const bool two = i + 1 < size;
    const std::uint32_t v = (std::uint32_t{b[i]} << 16) | (two ? std::uint32_t{b[i + 1]} << 8 : 0);
    out += kAlphabet[v >> 18], out += kAlphabet[(v >> 12) & 63];
    out += two ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

namespace {

static_assert(sizeof(double) == 8 && sizeof(std::int64_t) == 8 && sizeof(std::int32_t) == 4);

template <class T>
constexpr const char* vtk_type() {
  if constexpr (std::is_same_v<T, double>) return "Float64";
  else if constexpr (std::is_same_v<T, std::int64_t>) return "Int64";
  else return "Int32";
}

// Uncompressed bytes per zlib block (VTK's vtkZLibDataCompressor layout: the header lists the
// block count, the block size, the last block's size and each block's compressed size).
constexpr std::size_t kZlibBlock = 1 << 20;
// zlib level: 1 (fastest); level 6 makes the files less than 1 % smaller and takes ~1.7x as
// long (bench/README.md, "Output writing and memory").
constexpr int kZlibLevel = 1;

// One DataArray, format="binary", zlib-compressed: base64(UInt64 header) + base64(compressed
// blocks). x86-64 and every target biax builds on are little endian, as the file header says.
void binary_payload(std::ostream& o, const void* data, std::size_t bytes) {
  const auto* in = static_cast<const unsigned char*>(data);
  const std::size_t blocks = bytes == 0 ? 0 : (bytes + kZlibBlock - 1) / kZlibBlock;
  std::vector<std::uint64_t> header{blocks, kZlibBlock, bytes == 0 ? 0 : bytes - (blocks - 1) * kZlibBlock};
  std::vector<unsigned char> compressed;
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t n = std::min(kZlibBlock, bytes - b * kZlibBlock);
    uLongf size = compressBound(static_cast<uLong>(n));
    const std::size_t at = compressed.size();
    compressed.resize(at + size);
    if (compress2(compressed.data() + at, &size, in + b * kZlibBlock, static_cast<uLong>(n), kZlibLevel) != Z_OK)
      throw std::runtime_error("zlib compress2 failed");
    compressed.resize(at + size);
    header.push_back(size);
  }
  o << base64_encode(header.data(), header.size() * sizeof(std::uint64_t))
    << base64_encode(compressed.data(), compressed.size()) << "\n";
}

template <class T>
void data_array(std::ostream& o, const char* name, int components, const std::vector<T>& values) {
  o << "<DataArray type=\"" << vtk_type<T>() << '"';
  if (name) o << " Name=\"" << name << '"';
  o << " NumberOfComponents=\"" << components << "\" format=\"binary\">\n";
  binary_payload(o, values.data(), values.size() * sizeof(T));
  o << "</DataArray>\n";
}

template <class T, class F>
std::vector<T> per_item(std::size_t n, F value) {
  std::vector<T> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<T>(value(i));
  return v;
}

void xml_start(std::ostream& o) {
  o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
       "header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\">\n<PolyData>\n";
}

void field_data(std::ostream& o, const VtkFieldData& fields) {
  if (fields.empty()) return;
  o << "<FieldData>\n";
  for (const auto& [name, value] : fields) {
    o << "<DataArray type=\"Float64\" Name=\"" << name << "\" NumberOfTuples=\"1\" format=\"binary\">\n";
    binary_payload(o, &value, sizeof value);
    o << "</DataArray>\n";
  }
  o << "</FieldData>\n";
}

}  // namespace

void write_vtk_particles(const World& w, const std::filesystem::path& path, int disk_sides, const VtkFieldData& fields) {
  const std::size_t n = w.size();
  std::vector<double> points;
  std::vector<std::int32_t> connectivity, offsets;
  offsets.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto outline =
        world_outline(w.shapes[static_cast<std::size_t>(w.shape_index[i])], {w.x[i], w.y[i]}, w.angle[i], disk_sides);
    for (const Vec2& p : outline) {
      connectivity.push_back(static_cast<std::int32_t>(points.size() / 3));
      points.insert(points.end(), {p.x, p.y, 0.0});
    }
    offsets.push_back(static_cast<std::int32_t>(connectivity.size()));
  }
  AtomicFile f(path);
  std::ostream& o = f.stream();
  xml_start(o);
  field_data(o, fields);
  o << "<Piece NumberOfPoints=\"" << points.size() / 3 << "\" NumberOfPolys=\"" << n << "\">\n<Points>\n";
  data_array(o, nullptr, 3, points);
  o << "</Points>\n<Polys>\n";
  data_array(o, "connectivity", 1, connectivity);
  data_array(o, "offsets", 1, offsets);
  o << "</Polys>\n<CellData Scalars=\"size_class\">\n";
  data_array(o, "id", 1, per_item<std::int64_t>(n, [](std::size_t i) { return i; }));
  data_array(o, "size_class", 1, per_item<std::int32_t>(n, [&](std::size_t i) { return w.size_class[i]; }));
  data_array(o, "corners", 1, per_item<std::int32_t>(n, [&](std::size_t i) {
               return w.shapes[static_cast<std::size_t>(w.shape_index[i])].corners;
             }));
  std::vector<double> velocity(3 * n);
  for (std::size_t i = 0; i < n; ++i) velocity[3 * i] = w.vx[i], velocity[3 * i + 1] = w.vy[i], velocity[3 * i + 2] = 0;
  data_array(o, "velocity", 3, velocity);
  data_array(o, "angular_velocity", 1, per_item<double>(n, [&](std::size_t i) { return w.omega[i]; }));
  data_array(o, "rotation", 1, per_item<double>(n, [&](std::size_t i) { return w.rotation[i]; }));
  data_array(o, "contact_count", 1, per_item<std::int32_t>(n, [&](std::size_t i) { return w.contact_count[i]; }));
  o << "</CellData>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  f.commit();
}

void write_vtk_contacts(const World& w, const std::filesystem::path& path, const VtkFieldData& fields) {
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
  const std::size_t m = lines.size();
  std::vector<double> points;
  points.reserve(6 * m);
  for (const Line& l : lines) points.insert(points.end(), {l.a.x, l.a.y, 0.0, l.b.x, l.b.y, 0.0});
  AtomicFile f(path);
  std::ostream& o = f.stream();
  xml_start(o);
  field_data(o, fields);
  o << "<Piece NumberOfPoints=\"" << 2 * m << "\" NumberOfLines=\"" << m << "\">\n<Points>\n";
  data_array(o, nullptr, 3, points);
  o << "</Points>\n<Lines>\n";
  data_array(o, "connectivity", 1, per_item<std::int32_t>(2 * m, [](std::size_t k) { return k; }));
  data_array(o, "offsets", 1, per_item<std::int32_t>(m, [](std::size_t k) { return 2 * (k + 1); }));
  o << "</Lines>\n<CellData Scalars=\"normal_force\">\n";
  data_array(o, "normal_force", 1, per_item<double>(m, [&](std::size_t k) { return lines[k].fn; }));
  data_array(o, "shear_force", 1, per_item<double>(m, [&](std::size_t k) { return lines[k].fs; }));
  data_array(o, "wall", 1, per_item<std::int32_t>(m, [&](std::size_t k) { return lines[k].wall; }));
  o << "</CellData>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  f.commit();
}

void write_pvd(const std::filesystem::path& path, const std::vector<PvdEntry>& entries) {
  AtomicFile f(path);
  std::ostream& o = f.stream();
  o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n";
  o << std::setprecision(12);
  for (const PvdEntry& e : entries)
    o << "<DataSet timestep=\"" << e.time << "\" group=\"\" part=\"0\" file=\"" << e.file << "\"/>\n";
  o << "</Collection>\n</VTKFile>\n";
  f.commit();
}

}  // namespace biax::dem
