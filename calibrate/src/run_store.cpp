#include "biax/calibrate/run_store.h"

#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"

namespace biax::calibrate {
namespace {

// FNV-1a, 64 bit: a stable file-name hash (std::hash is not stable across builds).
std::string hash_hex(const std::string& text) {
  unsigned long long h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", h);
  return buf;
}

std::string key_text(const std::vector<double>& parameters, std::size_t experiment, const std::string& context,
                     int replicate) {
  std::string text = context + "|" + std::to_string(experiment);
  if (replicate > 0) text += "|replicate " + std::to_string(replicate);
  char buf[40];
  for (double p : parameters) {
    std::snprintf(buf, sizeof buf, "|%.9g", p);
    text += buf;
  }
  return text;
}

}  // namespace

RunStore::RunStore(std::filesystem::path dir, std::string context)
    : dir_(std::move(dir)), context_(std::move(context)) {
  ensure_directory(dir_);
}

std::filesystem::path RunStore::path_for(const std::vector<double>& parameters, std::size_t experiment, int replicate) const {
  return dir_ / ("run_" + hash_hex(key_text(parameters, experiment, context_, replicate)) + ".json");
}

std::optional<GridCurves> RunStore::load(const std::vector<double>& parameters, std::size_t experiment, int replicate) const {
  const auto path = path_for(parameters, experiment, replicate);
  if (!std::filesystem::exists(path)) return std::nullopt;
  try {
    const nlohmann::json j = nlohmann::json::parse(read_file(path));
    if (j.at("key").get<std::string>() != key_text(parameters, experiment, context_, replicate)) return std::nullopt;
    GridCurves g;
    g.eps_s = j.at("eps_s").get<std::vector<double>>();
    g.q_over_p = j.at("q_over_p").get<std::vector<double>>();
    g.eps_v = j.at("eps_v").get<std::vector<double>>();
    g.r_m_deg = j.at("r_m_deg").get<std::vector<double>>();
    return g;
  } catch (const nlohmann::json::exception& e) {
    throw Error(path.string() + ": stored run is unreadable (" + e.what() + "); delete it to recompute");
  }
}

void RunStore::save(const std::vector<double>& parameters, std::size_t experiment, const GridCurves& g,
                    double seconds, int replicate) const {
  const nlohmann::json j = {{"key", key_text(parameters, experiment, context_, replicate)},
                            {"parameters", parameters},
                            {"experiment", experiment},
                            {"replicate", replicate},
                            {"seconds", seconds},
                            {"eps_s", g.eps_s},
                            {"q_over_p", g.q_over_p},
                            {"eps_v", g.eps_v},
                            {"r_m_deg", g.r_m_deg}};
  write_file_atomic(path_for(parameters, experiment, replicate), j.dump(1));
}

}  // namespace biax::calibrate
