// libFuzzer target: the TOML configuration loader with --set overrides, on the schema of
// `biax simulate` (biaxial/config.h), through the functions the CLI calls: ConfigSchema::load_text
// for the file, apply_override for each --set, validate, then BiaxialConfig::validate.
//
// Input: TOML text, then optionally a NUL byte and one override "key=value" per line.
// A configuration that loads must also reload from its own to_toml() (config.toml of every run
// is such a reload), and the derived quantities simulate computes up front must not crash.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "biax/biaxial/config.h"
#include "biax/common/config.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = input.find('\0');
  const std::string toml = input.substr(0, nul);
  std::vector<std::string> overrides;
  if (nul != std::string::npos) {
    std::size_t start = nul + 1;
    while (start <= input.size()) {
      std::size_t end = input.find('\n', start);
      if (end == std::string::npos) end = input.size();
      overrides.push_back(input.substr(start, end - start));
      start = end + 1;
    }
  }
  biax::biaxial::BiaxialConfig config;
  biax::ConfigSchema schema;
  biax::biaxial::bind_biaxial_config(schema, config);
  bool loaded = false;
  biax::fuzz::expect_biax_errors_only("config load", [&] {
    schema.load_text(toml, "fuzz.toml");
    for (const auto& o : overrides) schema.apply_override(o);
    schema.validate("fuzz.toml");
    config.validate("fuzz.toml");
    loaded = true;
  });
  if (!loaded) return 0;
  biax::fuzz::expect_biax_errors_only("derived quantities", [&] {
    (void)biax::biaxial::sigma3_bounds(config);
    (void)biax::biaxial::snapshots_past_end(config);
    (void)biax::biaxial::sample_box(config);
    (void)biax::biaxial::particle_counts(config);
    (void)schema.to_json().dump();
  });
  // The run's config.toml must load again to the same configuration.
  const std::string written = schema.to_toml();
  biax::biaxial::BiaxialConfig again;
  biax::ConfigSchema schema2;
  biax::biaxial::bind_biaxial_config(schema2, again);
  try {
    schema2.load_text(written, "config.toml");
    schema2.validate("config.toml");
    again.validate("config.toml");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "FINDING: a loaded configuration's to_toml() does not load again: %s\n---\n%s\n", e.what(),
                 written.c_str());
    std::abort();
  }
  if (schema2.to_toml() != written) {
    std::fprintf(stderr, "FINDING: to_toml() of a reloaded configuration differs\n---\n%s\n---\n%s\n", written.c_str(),
                 schema2.to_toml().c_str());
    std::abort();
  }
  return 0;
}
