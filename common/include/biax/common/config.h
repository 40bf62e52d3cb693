#pragma once
// A configuration schema binds dotted TOML keys ("loading.sigma3") to fields of an Options
// struct. The field's value at registration is the documented default. The schema then
//  - loads a TOML file, rejecting unknown keys and wrong types with the file and key named,
//  - applies command-line overrides "key=value" (--set),
//  - checks declared ranges and choices,
//  - prints every key with its default, unit and meaning (--print-config), and
//  - dumps the values in force as JSON, to be written next to every output.
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

namespace biax {

// A double as a TOML float (a '.' or exponent always; inf, nan) with `digits` significant digits,
// and a string as a TOML basic string (quotes, backslashes and newlines escaped): what every
// configuration and camera file biax writes uses.
std::string toml_number(double v, int digits = 10);
std::string toml_string(const std::string& s);

struct ConfigKey {
  using Target = std::variant<double*, long long*, int*, bool*, std::string*, std::vector<double>*>;
  std::string key;   // dotted name
  std::string unit;  // "Pa", "px", "-" ...
  std::string help;
  Target target;
  std::string default_text;  // TOML text of the default, captured at registration
  double min_value = -std::numeric_limits<double>::infinity();
  double max_value = std::numeric_limits<double>::infinity();
  bool min_inclusive = true, max_inclusive = true;
  std::vector<std::string> allowed;  // for string keys: the accepted values (empty: any)

  // Declares the accepted numeric range (for vector keys: of every element).
  ConfigKey& range(double lo, double hi, bool lo_inclusive = true, bool hi_inclusive = true);
  ConfigKey& positive() { return range(0.0, std::numeric_limits<double>::infinity(), false); }
  ConfigKey& non_negative() { return range(0.0, std::numeric_limits<double>::infinity(), true); }
  ConfigKey& choices(std::vector<std::string> values);
};

class ConfigSchema {
 public:
  ConfigSchema() = default;
  ConfigSchema(const ConfigSchema&) = delete;
  ConfigSchema& operator=(const ConfigSchema&) = delete;

  ConfigKey& add(const std::string& key, double* field, std::string unit, std::string help);
  ConfigKey& add(const std::string& key, long long* field, std::string unit, std::string help);
  ConfigKey& add(const std::string& key, int* field, std::string unit, std::string help);
  ConfigKey& add(const std::string& key, bool* field, std::string unit, std::string help);
  ConfigKey& add(const std::string& key, std::string* field, std::string unit, std::string help);
  ConfigKey& add(const std::string& key, std::vector<double>* field, std::string unit,
                 std::string help);

  // Loads a TOML file onto the bound fields. Throws biax::Error naming the file and key.
  void load_file(const std::filesystem::path& path);
  // Loads TOML text (source names it in errors).
  void load_text(const std::string& text, const std::string& source);
  // Applies "key=value"; the value is read as TOML (1e3, true, "text", [1,2]) or else as a bare
  // string. Throws biax::Error naming the key.
  void apply_override(const std::string& assignment, const std::string& source = "--set");
  // The usual command-line sequence: the TOML file (if `path` is not empty), then every
  // "key=value" override, then validate(). Returns the source name used in messages (the path,
  // or "configuration").
  std::string load(const std::string& path, const std::vector<std::string>& overrides);
  // Checks every key's range and choices (defaults included).
  void validate(const std::string& source = "configuration") const;

  // Every key with its default, unit and help, as a commented TOML file.
  std::string describe() const;
  // The values in force as TOML (a config file that reproduces this run).
  std::string to_toml() const;
  nlohmann::json to_json() const;
  const std::vector<std::unique_ptr<ConfigKey>>& keys() const { return keys_; }
  const ConfigKey* find(const std::string& key) const;

 private:
  ConfigKey& insert(const std::string& key, ConfigKey::Target target, std::string unit,
                    std::string help);
  std::vector<std::unique_ptr<ConfigKey>> keys_;
};

}  // namespace biax
