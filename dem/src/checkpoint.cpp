#include "biax/dem/checkpoint.h"

#include <cstring>
#include <sstream>
#include <type_traits>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "world_internal.h"

namespace biax::dem {
namespace {

constexpr char kMagic[8] = {'B', 'I', 'A', 'X', 'D', 'E', 'M', '1'};

std::uint64_t fnv1a(const char* data, std::size_t n) {
  std::uint64_t h = 1469598103934665603ULL;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ULL;
  }
  return h;
}

struct Writer {
  std::string out;
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <class T>
  void operator()(T& v) {
    if constexpr (std::is_trivially_copyable_v<T>) pod(v);
    else if constexpr (std::is_same_v<T, std::string>) {
      pod(static_cast<std::uint64_t>(v.size()));
      out.append(v);
    } else {  // std::vector
      pod(static_cast<std::uint64_t>(v.size()));
      for (auto& e : v) (*this)(e);
    }
  }
};

struct Reader {
  const std::string& in;
  std::size_t pos;
  std::string file;
  void need(std::size_t n) {
    if (n > in.size() - pos) throw Error(file + ": truncated checkpoint");  // pos + n may wrap
  }
  template <class T>
  void pod(T& v) {
    need(sizeof(T));
    std::memcpy(&v, in.data() + pos, sizeof(T));
    pos += sizeof(T);
  }
  template <class T>
  void operator()(T& v) {
    if constexpr (std::is_trivially_copyable_v<T>) pod(v);
    else if constexpr (std::is_same_v<T, std::string>) {
      std::uint64_t n;
      pod(n);
      need(n);
      v.assign(in.data() + pos, n);
      pos += n;
    } else {
      std::uint64_t n;
      pod(n);
      if (n > in.size()) throw Error(file + ": corrupt checkpoint (array size)");
      v.resize(n);
      for (auto& e : v) (*this)(e);
    }
  }
};

// A count read from the file bounds an allocation: no more elements than the file has bytes.
inline void check_count(Writer&, std::uint64_t) {}
inline void check_count(Reader& rd, std::uint64_t n) {
  if (n > rd.in.size()) throw Error(rd.file + ": corrupt checkpoint (array size)");
}

// Every piece of state, in one order for writing and reading.
template <class A>
void visit(A& a, World& w) {
  a(w.material);
  a(w.options);
  std::uint64_t nshapes = w.shapes.size();
  a(nshapes);
  check_count(a, nshapes);
  w.shapes.resize(nshapes);
  for (Shape& s : w.shapes) {
    a(s.kind);
    a(s.corners);
    a(s.regular);
    a(s.inscribed_radius);
    a(s.bounding_radius);
    a(s.area);
    a(s.polar_moment);
    a(s.vertices);
    a(s.normals);
  }
  a(w.all_disks);
  a(w.shape_index), a(w.size_class), a(w.x), a(w.y), a(w.angle), a(w.vx), a(w.vy), a(w.omega);
  a(w.radius), a(w.bounding_radius), a(w.mass), a(w.inertia), a(w.fx), a(w.fy), a(w.torque), a(w.rotation);
  a(w.contact_count), a(w.wall_contact_count), a(w.external_fx), a(w.external_fy), a(w.external_torque), a(w.frozen);
  a(w.vertex_offset), a(w.orientation);
  std::uint64_t nwalls = w.walls.size();
  a(nwalls);
  check_count(a, nwalls);
  w.walls.resize(nwalls);
  for (Wall& wall : w.walls) {
    a(wall.name);
    a(wall.origin), a(wall.normal), a(wall.mode), a(wall.velocity), a(wall.servo), a(wall.mirror_of), a(wall.surface_flow);
    a(wall.force);
    a(wall.normal_force), a(wall.contact_stiffness), a(wall.contact_count), a(wall.displacement);
  }
  NeighbourList& nl = w.neighbours;
  a(nl.skin), a(nl.first), a(nl.second), a(nl.reference_x), a(nl.reference_y), a(nl.builds);
  a(nl.shift_x), a(nl.shift_y), a(nl.cell_width), a(nl.cell_height), a(nl.growth);
  a(w.cell), a(w.image_x), a(w.image_y);
  PairContacts& c = w.pairs;
  a(c.shear), a(c.normal_force), a(c.nx), a(c.ny), a(c.cx), a(c.cy), a(c.overlap), a(c.stiffness), a(c.points);
  a(c.fx), a(c.fy), a(c.torque_first), a(c.torque_second);
  a(w.internal->second_pair_offset), a(w.internal->second_pairs), a(w.internal->first_pair_offset);
  WallContacts& wc = w.wall_contacts;
  a(wc.shear), a(wc.normal_force), a(wc.tangential_force), a(wc.cx), a(wc.cy), a(wc.points), a(w.internal->wall_candidates);
  a(w.internal->wall_offset_at_build), a(w.internal->least_cell_size);
  a(w.wall_fx), a(w.wall_fy), a(w.wall_torque);
  a(w.mean_flow);
  a(w.neighbours_stale), a(w.time), a(w.step), a(w.dt), a(w.dt_stable), a(w.max_overlap_ratio);
}

}  // namespace

std::uint64_t checkpoint_checksum(std::string_view data) { return fnv1a(data.data(), data.size()); }

void save_checkpoint(const World& world, const std::filesystem::path& path) {
  Writer wr;
  wr.out.append(kMagic, 8);
  const std::int32_t version = kCheckpointVersion;
  wr.pod(version);
  visit(wr, const_cast<World&>(world));  // the writer only reads
  const std::uint64_t sum = fnv1a(wr.out.data(), wr.out.size());
  wr.pod(sum);
  write_file_atomic(path, wr.out, true);
}

World load_checkpoint(const std::filesystem::path& path) {
  const std::string data = read_file(path);
  const std::string file = path.string();
  if (data.size() < 8 + 4 + 8 || std::memcmp(data.data(), kMagic, 8) != 0)
    throw Error(file + ": expected a biax DEM checkpoint (magic BIAXDEM1)");
  std::uint64_t stored;
  std::memcpy(&stored, data.data() + data.size() - 8, 8);
  if (fnv1a(data.data(), data.size() - 8) != stored) throw Error(file + ": checkpoint checksum mismatch (corrupt or truncated)");
  std::int32_t version;
  std::memcpy(&version, data.data() + 8, 4);
  if (version != kCheckpointVersion)
    throw Error(file + ": checkpoint format version " + std::to_string(version) + ", expected " + std::to_string(kCheckpointVersion));
  const std::string body = data.substr(0, data.size() - 8);
  Reader rd{body, 12, file};
  World w;
  visit(rd, w);
  if (rd.pos != body.size()) throw Error(file + ": corrupt checkpoint (trailing data)");
  w.law = make_hertz_mindlin(w.material);
  return w;
}

StepSummary step_with_checkpoints(World& world, long long steps, const std::filesystem::path& path, long long interval) {
  if (interval <= 0) throw_field_error("checkpoint interval", "a positive number of steps");
  StepSummary total;
  long long done = 0;
  while (done < steps) {
    const StepSummary s = step(world, std::min(interval, steps - done));
    done += s.steps;
    total.steps += s.steps;
    total.wall_seconds += s.wall_seconds;
    total.neighbour_builds += s.neighbour_builds;
    total.time = s.time;
    total.dt = s.dt;
    total.dt_stable = s.dt_stable;
    total.kinetic_energy = s.kinetic_energy;
    total.max_overlap_ratio = s.max_overlap_ratio;
    if (s.status != StepStatus::Ok) {
      total.status = s.status;
      total.diagnostic = s.diagnostic + " (last good checkpoint kept: " + path.string() + ")";
      break;
    }
    save_checkpoint(world, path);
  }
  total.particle_steps_per_second = total.wall_seconds > 0 ? double(total.steps) * double(world.size()) / total.wall_seconds : 0;
  return total;
}

}  // namespace biax::dem
