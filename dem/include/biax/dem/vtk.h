#pragma once
// ParaView snapshots (VTK XML PolyData, binary): particles as their true outlines (disks as
// `disk_sides`-gons) with cell data id, size_class, corners, velocity, angular_velocity, rotation,
// contact_count; contacts as lines between centroids (walls: centroid to contact point) with
// normal_force, shear_force and a wall flag; optional field data (one value per name, e.g. the
// snapshot's eps_s and time). Written atomically.
//
// Encoding: every DataArray is format="binary", zlib-compressed (header_type="UInt64",
// compressor="vtkZLibDataCompressor", little endian): base64 of the header (block count, block
// size, last block size, each block's compressed size) followed by base64 of the compressed
// blocks, the inline form of VTK's own writer, so the file is still well-formed XML (Python's
// xml.etree, base64 and zlib read it: tests/python/test_vtk.py). Connectivity and offsets are
// Int32. A third smaller than ASCII and faster to write, at full double precision
// (bench/README.md, "Output writing and memory").
//
// A .pvd collection (write_pvd) lists the snapshots of a run with a time value each (the biaxial
// protocol uses eps_s), so ParaView opens the whole test as one time series.
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "biax/dem/world.h"

namespace biax::dem {

using VtkFieldData = std::vector<std::pair<std::string, double>>;

void write_vtk_particles(const World& world, const std::filesystem::path& path, int disk_sides = 32,
                         const VtkFieldData& field_data = {});
void write_vtk_contacts(const World& world, const std::filesystem::path& path, const VtkFieldData& field_data = {});

struct PvdEntry {
  double time = 0;   // the value ParaView's time control shows
  std::string file;  // relative to the .pvd
};
// A ParaView collection (VTKFile type="Collection"), entries in the order given. Written atomically.
void write_pvd(const std::filesystem::path& path, const std::vector<PvdEntry>& entries);

// Standard base64 (RFC 4648, with padding) of `size` bytes.
std::string base64_encode(const void* data, std::size_t size);

}  // namespace biax::dem
