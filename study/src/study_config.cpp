#include "biax/study/study_config.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <functional>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "biax/biaxial/config.h"
#include "biax/common/atomic_file.h"
#include "biax/common/config.h"
#include "biax/common/error.h"

namespace biax::study {
namespace fs = std::filesystem;
namespace {

// The keys a cell of the grid sets: a study's [simulate] table or --set may not.
const std::set<std::string>& grid_keys() {
  static const std::set<std::string> keys = {"sample.shape", "sample.corners", "loading.sigma3", "sample.boundary",
                                             "sample.seed"};
  return keys;
}

std::string node_toml(const toml::node& node) {
  std::ostringstream s;
  node.visit([&](const auto& n) { s << n; });
  return s.str();
}

void walk(const toml::table& table, const std::string& prefix,
          const std::function<void(const std::string&, const toml::node&)>& visit) {
  for (const auto& [k, node] : table) {
    const std::string dotted = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const toml::table* sub = node.as_table())
      walk(*sub, dotted, visit);
    else
      visit(dotted, node);
  }
}

std::vector<double> numbers(const toml::node& node, const std::string& source, const std::string& field) {
  const toml::array* arr = node.as_array();
  if (!arr) throw_input_error(source, field, "an array of numbers, e.g. [19.6e3, 39.2e3]");
  std::vector<double> out;
  for (const auto& v : *arr) {
    const auto x = v.value<double>();
    if (!x || !std::isfinite(*x)) throw_input_error(source, field, "an array of finite numbers");
    out.push_back(*x);
  }
  return out;
}

std::vector<std::string> strings(const toml::node& node, const std::string& source, const std::string& field) {
  const toml::array* arr = node.as_array();
  if (!arr) throw_input_error(source, field, "an array of strings");
  std::vector<std::string> out;
  for (const auto& v : *arr) {
    const auto s = v.value<std::string>();
    if (!s) throw_input_error(source, field, "an array of strings");
    out.push_back(*s);
  }
  return out;
}

double number(const toml::node& node, const std::string& source, const std::string& field) {
  const auto x = node.value<double>();
  if (!x || !std::isfinite(*x)) throw_input_error(source, field, "a finite number");
  return *x;
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

std::vector<long long> seed_list(const toml::node& node, const std::string& source, const std::string& field) {
  std::vector<long long> seeds;
  for (double s : numbers(node, source, field)) {
    if (s < 0 || s != std::floor(s) || s > 9.0e15) throw_input_error(source, field, "an array of integer seeds >= 0");
    seeds.push_back(static_cast<long long>(s));
  }
  return seeds;
}

bool same_pressure(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b)); }

// [study.replicates]: its lists, each a part of the grid's (shapes, pressures) or outside it
// (seeds), so that no replicate repeats a grid cell.
StudyReplicates read_replicates(const toml::node& node, const StudyConfig& c, const std::string& src) {
  const toml::table* table = node.as_table();
  if (!table) throw_input_error(src, "study.replicates", "a table with shapes, sigma3 and seeds");
  StudyReplicates r;
  for (const auto& [key, value] : *table) {
    const std::string k(key.str()), field = "study.replicates." + k;
    if (k == "shapes") {
      for (const auto& name : strings(value, src, field)) r.shapes.push_back(parse_shape(name, src, field));
    } else if (k == "sigma3") {
      r.sigma3 = numbers(value, src, field);
    } else if (k == "seeds") {
      r.seeds = seed_list(value, src, field);
    } else {
      throw_input_error(src, field, "a known key (shapes, sigma3, seeds)");
    }
  }
  if (r.shapes.empty() || r.sigma3.empty() || r.seeds.empty())
    throw_input_error(src, "study.replicates", "non-empty shapes, sigma3 and seeds");
  for (const auto& shape : r.shapes)
    if (std::none_of(c.shapes.begin(), c.shapes.end(), [&](const StudyShape& g) { return g.corners == shape.corners; }))
      throw_input_error(src, "study.replicates.shapes", "shapes of study.shapes, got " + shape.name);
  for (double s : r.sigma3)
    if (std::none_of(c.sigma3.begin(), c.sigma3.end(), [&](double g) { return same_pressure(g, s); }))
      throw_input_error(src, "study.replicates.sigma3", "pressures of study.sigma3, got " + fmt(s));
  for (std::size_t i = 0; i < r.seeds.size(); ++i) {
    if (std::find(c.seeds.begin(), c.seeds.end(), r.seeds[i]) != c.seeds.end())
      throw_input_error(src, "study.replicates.seeds", "seeds not in study.seeds (a duplicated cell), " + std::to_string(r.seeds[i]) + " is there");
    for (std::size_t j = 0; j < i; ++j)
      if (r.seeds[i] == r.seeds[j]) throw_input_error(src, "study.replicates.seeds", "each seed once, " + std::to_string(r.seeds[i]) + " is twice");
  }
  return r;
}

}  // namespace

StudyShape parse_shape(const std::string& text, const std::string& source, const std::string& field) {
  if (text == "disk" || text == "circle") return {"disk", 0};
  if (text == "hexagon") return {"polygon_06", 6};
  if (text.rfind("polygon_", 0) == 0) {
    const std::string digits = text.substr(8);
    if (!digits.empty() && digits.size() <= 3 && std::all_of(digits.begin(), digits.end(), ::isdigit)) {
      const int corners = std::stoi(digits);
      if (corners >= 3) {
        char name[32];
        std::snprintf(name, sizeof name, "polygon_%02d", corners);
        return {name, corners};
      }
    }
  }
  throw_input_error(source, field, "a shape \"disk\" or \"polygon_NN\" (NN >= 3 corners, e.g. \"polygon_05\"), got \"" + text + "\"");
}

namespace {

toml::table parse_study_file(const fs::path& path, const std::string& src) {
  toml::table root;
  try {
    root = toml::parse(read_file(path), src);
  } catch (const toml::parse_error& e) {
    throw Error(src + ":" + std::to_string(e.source().begin.line) + ": invalid TOML: " + std::string(e.description()));
  }
  for (const auto& [k, node] : root)
    if (k.str() != "study" && k.str() != "simulate")
      throw_input_error(src, std::string(k.str()), "only the tables [study] and [simulate]");
  return root;
}

// The keys of [study] but its replicates (read once the grid's lists are known).
void read_study_table(const toml::table& study, const std::string& src, StudyConfig& c) {
  bool have_shapes = false, have_sigma3 = false;
  for (const auto& [key, node] : study) {
    const std::string k(key.str()), field = "study." + k;
    if (k == "name") {
      const auto s = node.value<std::string>();
      if (!s || s->empty()) throw_input_error(src, field, "a non-empty string");
      // The name goes into file names, the report and Slurm's scripts: one line of printable text.
      for (unsigned char ch : *s)
        if (std::iscntrl(ch)) throw_input_error(src, field, "a name on one line, without control characters");
      c.name = *s;
    } else if (k == "shapes") {
      have_shapes = true;
      for (const auto& s : strings(node, src, field)) c.shapes.push_back(parse_shape(s, src, field));
    } else if (k == "sigma3") {
      have_sigma3 = true;
      c.sigma3 = numbers(node, src, field);
    } else if (k == "boundaries") {
      c.boundaries = strings(node, src, field);
    } else if (k == "seeds") {
      c.seeds = seed_list(node, src, field);
    } else if (k == "replicates") {
      continue;
    } else if (k == "box_size") {
      c.box_size = number(node, src, field);
    } else if (k == "band_sigma3") {
      c.band_sigma3 = number(node, src, field);
    } else if (k == "band_from") {
      c.band_from = number(node, src, field);
    } else if (k == "band_to") {
      c.band_to = number(node, src, field);
    } else if (k == "band_threshold") {
      c.band_threshold = number(node, src, field);
    } else {
      throw_input_error(src, field, "a known key (name, shapes, sigma3, boundaries, seeds, replicates, box_size, band_sigma3, band_from, "
                      "band_to, band_threshold)");
    }
  }
  if (!have_shapes) throw_input_error(src, "study.shapes", "a list of shapes, e.g. [\"polygon_05\", \"disk\"]");
  if (!have_sigma3) throw_input_error(src, "study.sigma3", "a list of confining pressures in Pa, e.g. [19.6e3, 39.2e3, 58.8e3]");
}

// Every list of the grid non-empty, without repeats: a repeated entry would be a duplicated cell.
void check_grid_lists(const StudyConfig& c, const std::string& src) {
  if (c.shapes.empty()) throw_input_error(src, "study.shapes", "at least one shape");
  if (c.sigma3.empty()) throw_input_error(src, "study.sigma3", "at least one pressure");
  if (c.boundaries.empty()) throw_input_error(src, "study.boundaries", "at least one of \"walls\", \"periodic\"");
  if (c.seeds.empty()) throw_input_error(src, "study.seeds", "at least one seed");
  for (std::size_t i = 0; i < c.shapes.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (c.shapes[i].corners == c.shapes[j].corners)
        throw_input_error(src, "study.shapes", "each shape once, " + c.shapes[i].name + " is twice (a duplicated cell)");
  for (double s : c.sigma3)
    if (!(s > 0)) throw_input_error(src, "study.sigma3", "pressures > 0 Pa");
  for (std::size_t i = 0; i < c.sigma3.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (std::abs(c.sigma3[i] - c.sigma3[j]) <= 1e-9 * c.sigma3[i])
        throw_input_error(src, "study.sigma3", "each pressure once, " + fmt(c.sigma3[i]) + " is twice (a duplicated cell)");
  for (std::size_t i = 0; i < c.boundaries.size(); ++i) {
    if (!Choice<biaxial::SampleBoundary>::is_name(c.boundaries[i]))
      throw_input_error(src, "study.boundaries", "\"walls\" or \"periodic\", got \"" + c.boundaries[i] + "\"");
    for (std::size_t j = 0; j < i; ++j)
      if (c.boundaries[i] == c.boundaries[j]) throw_input_error(src, "study.boundaries", "each boundary once, " + c.boundaries[i] + " is twice");
  }
  for (std::size_t i = 0; i < c.seeds.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (c.seeds[i] == c.seeds[j]) throw_input_error(src, "study.seeds", "each seed once, " + std::to_string(c.seeds[i]) + " is twice");
}

void check_box_and_band(const StudyConfig& c, const std::string& src) {
  if (!(c.box_size >= 0)) throw_input_error(src, "study.box_size", "a side in m >= 0 (0: simulate's default)");
  if (!(c.band_sigma3 > 0)) throw_input_error(src, "study.band_sigma3", "a pressure > 0 Pa");
  if (!(c.band_from >= 0 && c.band_to > c.band_from))
    throw_input_error(src, "study.band_from, study.band_to", "0 <= band_from < band_to");
  if (!(c.band_threshold > 0)) throw_input_error(src, "study.band_threshold", "a strain > 0 (the protocol's is 0.05)");
}

// G from a biax calibrate folder, as one more override (refused when an override sets it too).
void take_calibrated_shear_modulus(const fs::path& calibration_dir, const std::string& src, StudyConfig& c) {
  const fs::path cal = calibration_dir / "calibration.json";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(cal));
  } catch (const nlohmann::json::exception& e) {
    throw Error(cal.string() + ": expected the JSON that biax calibrate writes (" + e.what() + ")");
  }
  if (!j.contains("G") || !j["G"].is_number() || !(j["G"].get<double>() > 0))
    throw Error(cal.string() + ": G: expected the calibrated shear modulus in Pa (> 0)");
  // biax calibrate writes the calibrated keys as a list; a single key as a string is read too.
  std::string first = "material.shear_modulus";
  if (j.contains("parameter_keys")) {
    const nlohmann::json& keys = j["parameter_keys"];
    if (keys.is_string()) first = keys.get<std::string>();
    else if (keys.is_array() && !keys.empty() && keys[0].is_string()) first = keys[0].get<std::string>();
    else first = keys.dump();
  }
  if (first != "material.shear_modulus")
    throw Error(cal.string() + ": parameter_keys: expected material.shear_modulus first, got " + first);
  c.shear_modulus.kind = "calibration";
  c.shear_modulus.calibration_dir = fs::absolute(calibration_dir).string();
  c.shear_modulus.sigma = j.value("G_sigma", 0.0);
  for (const auto& o : c.simulate_overrides)
    if (o.rfind("material.shear_modulus=", 0) == 0)
      throw Error(src + ": material.shear_modulus: set twice, by --calibration and by an override; expected one");
  c.simulate_overrides.push_back("material.shear_modulus=" + fmt(j["G"].get<double>()));
}

// Every override checked against simulate's schema once, with the grid's keys refused; G as
// simulate will run it.
void check_simulate_overrides(const std::string& src, StudyConfig& c) {
  biaxial::BiaxialConfig probe;
  ConfigSchema schema;
  biaxial::bind_biaxial_config(schema, probe);
  for (const auto& o : c.simulate_overrides) {
    const std::string key = o.substr(0, o.find('='));
    if (grid_keys().count(key))
      throw_input_error(src, key, "no value here: the study's grid sets it for each cell (study.shapes, sigma3, boundaries, seeds)");
    schema.apply_override(o, src + " [simulate]");
  }
  schema.validate(src + " [simulate]");
  c.shear_modulus.value = probe.shear_modulus;
}

}  // namespace

StudyConfig load_study_config(const fs::path& path, const std::vector<std::string>& cli_overrides,
                              const fs::path& calibration_dir, const std::vector<std::string>& boundaries) {
  StudyConfig c;
  c.source = path.string();
  const std::string& src = c.source;
  const toml::table root = parse_study_file(path, src);
  const toml::table* study = root["study"].as_table();
  if (!study) throw_input_error(src, "[study]", "a [study] table with shapes and sigma3");
  read_study_table(*study, src, c);
  if (!boundaries.empty()) c.boundaries = boundaries;
  check_grid_lists(c, src);
  if (const toml::node* replicates = study->get("replicates")) c.replicates = read_replicates(*replicates, c, src);
  check_box_and_band(c, src);

  // [simulate]: any biax simulate key, checked against simulate's schema now so that a typo stops
  // the study before any run starts.
  if (const toml::node* sim = root.get("simulate")) {
    const toml::table* table = sim->as_table();
    if (!table) throw_input_error(src, "simulate", "a table of biax simulate keys");
    walk(*table, "", [&](const std::string& dotted, const toml::node& node) {
      c.simulate_overrides.push_back(dotted + "=" + node_toml(node));
    });
  }
  for (const auto& o : cli_overrides) c.simulate_overrides.push_back(o);

  // G: the calibration's, else whatever the overrides or simulate's default give.
  if (!calibration_dir.empty()) {
    take_calibrated_shear_modulus(calibration_dir, src, c);
  } else {
    const std::size_t from_file = c.simulate_overrides.size() - cli_overrides.size();
    for (std::size_t i = 0; i < c.simulate_overrides.size(); ++i)
      if (c.simulate_overrides[i].rfind("material.shear_modulus=", 0) == 0) c.shear_modulus.kind = i < from_file ? "study file" : "--set";
  }
  check_simulate_overrides(src, c);
  return c;
}

nlohmann::json StudyConfig::to_json() const {
  nlohmann::json shapes = nlohmann::json::array();
  for (const auto& s : this->shapes) shapes.push_back(s.name);
  nlohmann::json replicates_json = nlohmann::json::object();
  if (!replicates.empty()) {
    nlohmann::json names = nlohmann::json::array();
    for (const auto& s : replicates.shapes) names.push_back(s.name);
    replicates_json = {{"shapes", names}, {"sigma3", replicates.sigma3}, {"seeds", replicates.seeds}};
  }
  return {{"name", name},
          {"shapes", shapes},
          {"sigma3", sigma3},
          {"boundaries", boundaries},
          {"seeds", seeds},
          {"replicates", replicates_json},
          {"box_size", box_size},
          {"band_sigma3", band_sigma3},
          {"band_from", band_from},
          {"band_to", band_to},
          {"band_threshold", band_threshold},
          {"simulate_overrides", simulate_overrides},
          {"shear_modulus",
           {{"source", shear_modulus.kind},
            {"calibration_dir", shear_modulus.calibration_dir},
            {"value", shear_modulus.value},
            {"sigma", shear_modulus.sigma}}},
          {"study_file", source}};
}

std::string StudyConfig::to_toml() const {
  std::ostringstream t;
  auto list = [&](const auto& values, auto each) {
    t << "[";
    for (std::size_t i = 0; i < values.size(); ++i) t << (i ? ", " : "") << each(values[i]);
    t << "]\n";
  };
  t << "# The study in force (the study file with --set, --calibration and --boundary applied).\n[study]\n";
  t << "name = \"" << name << "\"\nshapes = ";
  list(shapes, [](const StudyShape& s) { return "\"" + s.name + "\""; });
  t << "sigma3 = ";
  list(sigma3, [](double v) { return fmt(v); });
  t << "boundaries = ";
  list(boundaries, [](const std::string& b) { return "\"" + b + "\""; });
  t << "seeds = ";
  list(seeds, [](long long s) { return std::to_string(s); });
  t << "box_size = " << fmt(box_size) << "\nband_sigma3 = " << fmt(band_sigma3) << "\nband_from = " << fmt(band_from)
    << "\nband_to = " << fmt(band_to) << "\nband_threshold = " << fmt(band_threshold) << "\n";
  if (!replicates.empty()) {
    t << "\n[study.replicates]\nshapes = ";
    list(replicates.shapes, [](const StudyShape& s) { return "\"" + s.name + "\""; });
    t << "sigma3 = ";
    list(replicates.sigma3, [](double v) { return fmt(v); });
    t << "seeds = ";
    list(replicates.seeds, [](long long s) { return std::to_string(s); });
  }
  t << "\n[simulate]\n";
  for (const auto& o : simulate_overrides) {
    const auto eq = o.find('=');
    t << "\"" << o.substr(0, eq) << "\" = " << o.substr(eq + 1) << "\n";
  }
  return t.str();
}

}  // namespace biax::study
