#include "biax/common/config.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include <toml++/toml.h>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"

namespace biax {

std::string toml_number(double v, int digits) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  std::string s = buf;
  // TOML needs a '.' or exponent for a float.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string toml_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') out += "\\n";  // a basic string holds no raw newline
    else out += c;
  }
  return out + "\"";
}

namespace {

std::string value_text(const ConfigKey::Target& target) {
  return std::visit(
      [](auto* p) -> std::string {
        using T = std::remove_pointer_t<decltype(p)>;
        if constexpr (std::is_same_v<T, double>) return toml_number(*p);
        else if constexpr (std::is_same_v<T, long long> || std::is_same_v<T, int>)
          return std::to_string(*p);
        else if constexpr (std::is_same_v<T, bool>) return *p ? "true" : "false";
        else if constexpr (std::is_same_v<T, std::string>) return toml_string(*p);
        else {
          std::string s = "[";
          for (std::size_t i = 0; i < p->size(); ++i) s += (i ? ", " : "") + toml_number((*p)[i]);
          return s + "]";
        }
      },
      target);
}

const char* type_name(const ConfigKey::Target& target) {
  switch (target.index()) {
    case 0: return "a number";
    case 1: case 2: return "an integer";
    case 3: return "true or false";
    case 4: return "a string";
    default: return "an array of numbers";
  }
}

// Assigns a TOML node to the key's field, or throws naming source and key.
void assign(const ConfigKey& key, const toml::node& node, const std::string& source) {
  auto fail = [&](const std::string& expected) {
    throw Error(source + ": key '" + key.key + "': expected " + expected);
  };
  std::visit(
      [&](auto* p) {
        using T = std::remove_pointer_t<decltype(p)>;
        if constexpr (std::is_same_v<T, double>) {
          if (auto v = node.value_exact<double>()) *p = *v;
          else if (auto i = node.value_exact<int64_t>()) *p = static_cast<double>(*i);
          else fail("a number");
        } else if constexpr (std::is_same_v<T, long long> || std::is_same_v<T, int>) {
          if (auto i = node.value_exact<int64_t>()) *p = static_cast<T>(*i);
          else fail("an integer");
        } else if constexpr (std::is_same_v<T, bool>) {
          if (auto b = node.value_exact<bool>()) *p = *b;
          else fail("true or false");
        } else if constexpr (std::is_same_v<T, std::string>) {
          if (auto s = node.value_exact<std::string>()) *p = *s;
          else fail("a string");
        } else {
          const toml::array* arr = node.as_array();
          if (!arr) fail("an array of numbers");
          std::vector<double> values;
          for (const auto& element : *arr) {
            if (auto v = element.value_exact<double>()) values.push_back(*v);
            else if (auto i = element.value_exact<int64_t>()) values.push_back(static_cast<double>(*i));
            else fail("an array of numbers");
          }
          *p = std::move(values);
        }
      },
      key.target);
}

void check_key(const ConfigKey& key, const std::string& source) {
  auto in_range = [&](double v) {
    const bool lo_ok = key.min_inclusive ? v >= key.min_value : v > key.min_value;
    const bool hi_ok = key.max_inclusive ? v <= key.max_value : v < key.max_value;
    // Every number of a configuration is finite: an open range's bound is not a value to take
    // (material.friction = inf reached the engine, which named its own field).
    return lo_ok && hi_ok && !std::isnan(v);
  };
  auto range_text = [&]() {
    std::string lo = std::isinf(key.min_value) ? "" : (key.min_inclusive ? ">= " : "> ") + toml_number(key.min_value);
    std::string hi = std::isinf(key.max_value) ? "" : (key.max_inclusive ? "<= " : "< ") + toml_number(key.max_value);
    if (!lo.empty() && !hi.empty()) return "a value " + lo + " and " + hi;
    return "a value " + lo + hi;
  };
  const auto check_finite = [&](double v) {
    if (!std::isnan(v) && !std::isfinite(v))
      throw Error(source + ": key '" + key.key + "': expected a finite number, got " + toml_number(v));
  };
  std::visit(
      [&](auto* p) {
        using T = std::remove_pointer_t<decltype(p)>;
        if constexpr (std::is_same_v<T, std::string>) {
          if (!key.allowed.empty()) {
            bool ok = false;
            std::string list;
            for (const auto& a : key.allowed) {
              ok = ok || a == *p;
              list += (list.empty() ? "" : ", ") + a;
            }
            if (!ok)
              throw Error(source + ": key '" + key.key + "': expected one of " + list + ", got '" + *p + "'");
          }
        } else if constexpr (std::is_same_v<T, bool>) {
        } else if constexpr (std::is_same_v<T, std::vector<double>>) {
          for (double v : *p) check_finite(v);
          for (double v : *p)
            if (!in_range(v))
              throw Error(source + ": key '" + key.key + "': expected every element to be " + range_text() +
                          ", got " + toml_number(v));
        } else {
          const double v = static_cast<double>(*p);
          check_finite(v);
          if (!in_range(v))
            throw Error(source + ": key '" + key.key + "': expected " + range_text() + ", got " +
                        value_text(key.target));
        }
      },
      key.target);
}

void walk(const toml::table& table, const std::string& prefix,
          const std::function<void(const std::string&, const toml::node&)>& visit) {
  for (const auto& [name, node] : table) {
    const std::string dotted = prefix.empty() ? std::string(name.str()) : prefix + "." + std::string(name.str());
    if (const toml::table* sub = node.as_table()) walk(*sub, dotted, visit);
    else visit(dotted, node);
  }
}

}  // namespace

ConfigKey& ConfigKey::range(double lo, double hi, bool lo_inclusive, bool hi_inclusive) {
  min_value = lo;
  max_value = hi;
  min_inclusive = lo_inclusive;
  max_inclusive = hi_inclusive;
  return *this;
}

ConfigKey& ConfigKey::choices(std::vector<std::string> values) {
  allowed = std::move(values);
  return *this;
}

ConfigKey& ConfigSchema::insert(const std::string& key, ConfigKey::Target target, std::string unit,
                                std::string help) {
  if (find(key)) throw std::logic_error("config key registered twice: " + key);
  auto entry = std::make_unique<ConfigKey>();
  entry->key = key;
  entry->unit = std::move(unit);
  entry->help = std::move(help);
  entry->target = target;
  entry->default_text = value_text(target);
  keys_.push_back(std::move(entry));
  return *keys_.back();
}

ConfigKey& ConfigSchema::add(const std::string& key, double* f, std::string u, std::string h) { return insert(key, f, std::move(u), std::move(h)); }
ConfigKey& ConfigSchema::add(const std::string& key, long long* f, std::string u, std::string h) { return insert(key, f, std::move(u), std::move(h)); }
ConfigKey& ConfigSchema::add(const std::string& key, int* f, std::string u, std::string h) { return insert(key, f, std::move(u), std::move(h)); }
ConfigKey& ConfigSchema::add(const std::string& key, bool* f, std::string u, std::string h) { return insert(key, f, std::move(u), std::move(h)); }
ConfigKey& ConfigSchema::add(const std::string& key, std::string* f, std::string u, std::string h) { return insert(key, f, std::move(u), std::move(h)); }
ConfigKey& ConfigSchema::add(const std::string& key, std::vector<double>* f, std::string u, std::string h) { return insert(key, f, std::move(u), std::move(h)); }

const ConfigKey* ConfigSchema::find(const std::string& key) const {
  for (const auto& k : keys_)
    if (k->key == key) return k.get();
  return nullptr;
}

void ConfigSchema::load_text(const std::string& text, const std::string& source) {
  toml::table table;
  try {
    table = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& where = e.source().begin;
    throw Error(source + ":" + std::to_string(where.line) + ": invalid TOML: " + std::string(e.description()));
  }
  walk(table, "", [&](const std::string& dotted, const toml::node& node) {
    const ConfigKey* key = find(dotted);
    if (!key) throw Error(source + ": key '" + dotted + "': unknown (biax ... --print-config lists every key)");
    assign(*key, node, source);
    check_key(*key, source);
  });
}

void ConfigSchema::load_file(const std::filesystem::path& path) {
  load_text(read_file(path), path.string());
}

void ConfigSchema::apply_override(const std::string& assignment, const std::string& source) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw Error(source + ": '" + assignment + "': expected key=value");
  std::string name = assignment.substr(0, eq);
  std::string value = assignment.substr(eq + 1);
  while (!name.empty() && name.back() == ' ') name.pop_back();
  const ConfigKey* key = find(name);
  if (!key) throw Error(source + ": key '" + name + "': unknown (--print-config lists every key)");
  toml::table parsed;
  bool ok = false;
  try {
    parsed = toml::parse("v = " + value);
    ok = true;
  } catch (const toml::parse_error&) {
  }
  if (!ok || (key->target.index() == 4 && !parsed["v"].is_string())) {
    if (key->target.index() != 4)
      throw Error(source + ": key '" + name + "': expected " + type_name(key->target) + ", got '" + value + "'");
    parsed = toml::table{{"v", value}};
  }
  assign(*key, *parsed.get("v"), source);
  check_key(*key, source);
}

std::string ConfigSchema::load(const std::string& path, const std::vector<std::string>& overrides) {
  if (!path.empty()) load_file(path);
  for (const auto& o : overrides) apply_override(o);
  const std::string source = path.empty() ? "configuration" : path;
  validate(source);
  return source;
}

void ConfigSchema::validate(const std::string& source) const {
  for (const auto& k : keys_) check_key(*k, source);
}

namespace {
std::string section_of(const std::string& key) {
  const auto dot = key.rfind('.');
  return dot == std::string::npos ? std::string() : key.substr(0, dot);
}
std::string leaf_of(const std::string& key) {
  const auto dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}
// The keys grouped by section, for describe() and to_toml(): keys keep registration order inside
// a section; sections appear in first-use order.
template <class Keys>
std::vector<std::pair<std::string, std::vector<const ConfigKey*>>> keys_by_section(const Keys& keys) {
  std::vector<std::pair<std::string, std::vector<const ConfigKey*>>> sections;
  std::map<std::string, std::size_t> index;
  for (const auto& k : keys) {
    const std::string s = section_of(k->key);
    const auto [it, added] = index.emplace(s, sections.size());
    if (added) sections.push_back({s, {}});
    sections[it->second].second.push_back(k.get());
  }
  return sections;
}
}  // namespace

std::string ConfigSchema::describe() const {
  std::ostringstream out;
  for (const auto& [s, keys] : keys_by_section(keys_)) {
    if (!s.empty()) out << "\n[" << s << "]\n";
    for (const ConfigKey* k : keys) {
      out << leaf_of(k->key) << " = " << k->default_text << "  # [" << (k->unit.empty() ? "-" : k->unit) << "] " << k->help;
      if (!k->allowed.empty()) {
        out << " (one of:";
        for (const auto& a : k->allowed) out << ' ' << a;
        out << ')';
      }
      out << '\n';
    }
  }
  return out.str();
}

std::string ConfigSchema::to_toml() const {
  std::ostringstream out;
  for (const auto& [s, keys] : keys_by_section(keys_)) {
    if (!s.empty()) out << "\n[" << s << "]\n";
    for (const ConfigKey* k : keys) out << leaf_of(k->key) << " = " << value_text(k->target) << '\n';
  }
  return out.str();
}

nlohmann::json ConfigSchema::to_json() const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& k : keys_) {
    nlohmann::json* node = &j;
    std::string rest = k->key;
    for (auto dot = rest.find('.'); dot != std::string::npos; dot = rest.find('.')) {
      node = &(*node)[rest.substr(0, dot)];
      rest = rest.substr(dot + 1);
    }
    std::visit([&](auto* p) { (*node)[rest] = *p; }, k->target);
  }
  return j;
}

}  // namespace biax
