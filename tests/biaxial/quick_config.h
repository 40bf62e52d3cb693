#pragma once
// The quick example (examples/biaxial_quick.toml, ~220 disks) with overrides, ready for
// run_biaxial: the configuration, and run options with a temporary folder of its own per process
// (ctest runs the tests in parallel processes) and the configuration text a resume compares.
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include "biax/biaxial/config.h"
#include "biax/biaxial/protocol.h"
#include "biax/common/config.h"
#include "../temp_dir.h"

namespace biax::biaxial::testing {

struct QuickSetup {
  BiaxialConfig config;
  RunOptions options;
};

inline QuickSetup quick_setup(const std::string& name, const std::vector<std::string>& overrides = {}) {
  QuickSetup q;
  ConfigSchema schema;
  bind_biaxial_config(schema, q.config);
  schema.load_file(std::string(BIAX_SOURCE_DIR) + "/examples/biaxial_quick.toml");
  for (const auto& o : overrides) schema.apply_override(o);
  q.config.validate();
  q.options.out_dir = biax::testing::temp_path(name);
  std::filesystem::remove_all(q.options.out_dir);
  q.options.progress = false;
  q.options.config_toml = schema.to_toml();
  q.options.config_json = schema.to_json();
  return q;
}

}  // namespace biax::biaxial::testing
