#include "biax/biaxial/simulate.h"

#include "biax/common/error.h"

namespace biax::biaxial {

SimulateOutcome simulate(const SimulateRequest& request) {
  if (request.out_dir.empty()) throw Error("simulate: expected --out DIR (or --resume DIR)");
  SimulateOutcome outcome;
  ConfigSchema schema;
  bind_biaxial_config(schema, outcome.config);
  std::string config_path = request.config_path;
  if (request.resume && config_path.empty()) config_path = (request.out_dir / "config.toml").string();
  outcome.config.validate(schema.load(config_path, request.overrides));

  RunOptions options;
  options.out_dir = request.out_dir;
  options.resume = request.resume;
  options.progress = request.progress_bar;
  options.config_toml = schema.to_toml();
  options.config_json = schema.to_json();
  options.stop_at_eps_s = request.stop_at_eps_s;
  options.on_progress = request.on_progress;
  outcome.summary = run_biaxial(outcome.config, options);
  return outcome;
}

}  // namespace biax::biaxial
