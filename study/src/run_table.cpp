#include "biax/study/run_table.h"

#include <cmath>
#include <cstdint>
#include <cstdio>

#include "biax/biaxial/config.h"
#include "biax/common/config.h"
#include "biax/common/error.h"

namespace biax::study {

std::string stable_hash(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

std::string kilopascal_label(double sigma3) {
  char b[32];
  std::snprintf(b, sizeof b, "%gkPa", std::round(sigma3 / 100.0) / 10.0);
  return b;
}

std::string cell_config_toml(const RunCell& cell, int threads, const std::string& source) {
  biaxial::BiaxialConfig config;
  ConfigSchema schema;
  biaxial::bind_biaxial_config(schema, config);
  for (const auto& o : cell.overrides) schema.apply_override(o, source + " (" + cell.id + ")");
  schema.apply_override("numerics.threads=" + std::to_string(threads), source);
  schema.validate(source + " (" + cell.id + ")");
  config.validate(source + " (" + cell.id + ")");
  return schema.to_toml();
}

std::vector<RunCell> build_run_table(const StudyConfig& c) {
  std::vector<RunCell> table;
  bool band_pressure_in_grid = false;
  for (double s : c.sigma3) band_pressure_in_grid = band_pressure_in_grid || std::abs(s - c.band_sigma3) <= 1e-6 * s;
  if (!band_pressure_in_grid)
    throw Error(c.source + ": study.band_sigma3: expected one of study.sigma3 (the bands are measured on those runs)");
  const auto add_cell = [&](const StudyShape& shape, double sigma3, const std::string& boundary, long long seed) {
    char text[32];
    RunCell cell;
    cell.shape = shape;
    cell.sigma3 = sigma3;
    cell.boundary = boundary;
    cell.seed = seed;
    cell.id = shape.name + "_" + kilopascal_label(sigma3) + "_" + boundary + "_s" + std::to_string(seed);
    std::snprintf(text, sizeof text, "%.9g", sigma3);
    cell.overrides = {"sample.shape=\"" + std::string(shape.corners == 0 ? "disk" : "polygon") + "\"",
                      "loading.sigma3=" + std::string(text), "sample.boundary=\"" + boundary + "\"",
                      "sample.seed=" + std::to_string(seed)};
    if (shape.corners > 0) cell.overrides.push_back("sample.corners=" + std::to_string(shape.corners));
    if (c.box_size > 0) {
      std::snprintf(text, sizeof text, "%.9g", c.box_size);
      cell.overrides.push_back("sample.box_width=" + std::string(text));
      cell.overrides.push_back("sample.box_height=" + std::string(text));
    }
    cell.overrides.insert(cell.overrides.end(), c.simulate_overrides.begin(), c.simulate_overrides.end());
    cell.hash = stable_hash(cell_config_toml(cell, 0, c.source));
    table.push_back(std::move(cell));
  };
  // The grid, then the replicates, each boundary's after the other's: a shape's grid runs (the
  // band is measured on its first at band_sigma3) come before its replicates.
  for (const auto& boundary : c.boundaries) {
    for (const auto& shape : c.shapes)
      for (double sigma3 : c.sigma3)
        for (long long seed : c.seeds) add_cell(shape, sigma3, boundary, seed);
    if (c.replicates.empty()) continue;
    for (const auto& shape : c.replicates.shapes)
      for (double sigma3 : c.replicates.sigma3)
        for (long long seed : c.replicates.seeds) add_cell(shape, sigma3, boundary, seed);
  }
  return table;
}

}  // namespace biax::study
