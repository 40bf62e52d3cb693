// biax: one executable, one subcommand per pipeline stage (see cli/*_command.cpp).
#include <malloc.h>
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <exception>
#include <type_traits>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "biax/common/error.h"
#include "biax/common/output_folder.h"
#include "biax/common/run_info.h"
#include "biax_git_commit.h"  // generated: BIAX_GIT_COMMIT
#include "command.h"

namespace biax::cli {

std::vector<RegisteredCommand>& registered_commands() {
  static std::vector<RegisteredCommand> commands;
  return commands;
}

CommandRegistration::CommandRegistration(int order, CommandSetup setup) {
  registered_commands().push_back({order, std::move(setup)});
}

namespace {
CLI::Validator number_check(const std::string& name, bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& text) -> std::string {
        double value = 0;
        if (!CLI::detail::lexical_cast(text, value)) return "expected a number, got '" + text + "'";
        if (!(allow_zero ? value >= 0 : value > 0)) return std::string("expected a number ") + (allow_zero ? ">= 0" : "> 0") + ", got " + text;
        return {};
      },
      allow_zero ? "NUMBER >= 0" : "NUMBER > 0", name);
}
}  // namespace

CLI::Validator non_negative_number() { return number_check("NONNEGATIVE", true); }
CLI::Validator positive_number() { return number_check("POSITIVE", false); }

void add_config_options(CLI::App* sub, ConfigArgs* args, const std::string& set_example, bool positional) {
  const std::string keys = "TOML configuration (keys: biax " + sub->get_name() + " --print-config)";
  if (positional)
    sub->add_option("config", args->path, keys);
  else
    sub->add_option("--config", args->path, keys);
  sub->add_option("--set", args->overrides, "Override a key, e.g. --set " + set_example + " (repeatable)")->type_name("KEY=VALUE");
  sub->add_flag("--print-config", args->print,
                "Print every key with its value in force (default, file, --set), unit and meaning, then exit");
  sub->add_flag_callback(
      "--print-schema", [args] { args->print = args->schema = true; },
      "Print the configuration's schema as JSON (every key's type, default, range, choices, unit and meaning), then exit");
}

std::string load_config(const ConfigArgs& args, biax::ConfigSchema& schema) { return schema.load(args.path, args.overrides); }

namespace {
// One key of --print-schema: its type, the default (TOML text), the range (null where open) and
// the accepted values of a string key.
nlohmann::json schema_key_json(const biax::ConfigKey& k) {
  const char* type = std::visit(
      [](auto* p) -> const char* {
        using T = std::remove_pointer_t<decltype(p)>;
        if constexpr (std::is_same_v<T, double>) return "float";
        else if constexpr (std::is_same_v<T, bool>) return "bool";
        else if constexpr (std::is_same_v<T, std::string>) return "string";
        else if constexpr (std::is_same_v<T, std::vector<double>>) return "list of floats";
        else return "integer";
      },
      k.target);
  const auto bound = [](double v) { return std::isinf(v) ? nlohmann::json(nullptr) : nlohmann::json(v); };
  return {{"key", k.key},
          {"type", type},
          {"default", k.default_text},
          {"unit", k.unit.empty() ? "-" : k.unit},
          {"help", k.help},
          {"min", bound(k.min_value)},
          {"min_inclusive", k.min_inclusive},
          {"max", bound(k.max_value)},
          {"max_inclusive", k.max_inclusive},
          {"choices", k.allowed}};
}
}  // namespace

bool print_config_if_asked(const ConfigArgs& args, const biax::ConfigSchema& schema, const std::string& command) {
  if (!args.print) return false;
  if (args.schema) {
    nlohmann::json keys = nlohmann::json::array();
    for (const auto& k : schema.keys()) keys.push_back(schema_key_json(*k));
    std::printf("%s\n", nlohmann::json{{"command", command}, {"keys", keys}}.dump(1).c_str());
    return true;
  }
  std::printf("# biax %s: every key with its value in force%s, [unit] and meaning\n%s", command.c_str(),
              args.path.empty() && args.overrides.empty() ? " (the defaults)" : " (defaults, the file and --set applied)",
              schema.describe().c_str());
  return true;
}

void add_force_flag(CLI::App* sub, bool* force) {
  sub->add_flag("--force", *force,
                "Replace the contents of an --out folder that holds another command's outputs (only biax's files are "
                "ever removed)");
}

OutputFolder::OutputFolder(const std::string& folder, const std::string& command, bool force, bool fresh)
    : folder_(folder), fresh_(fresh) {
  std::error_code ec;
  created_ = !std::filesystem::exists(folder, ec);
  const biax::OutputFolderClaim claim = biax::claim_output_folder(folder, command, force);
  if (claim.replaced)
    spdlog::warn("--force: removed the earlier contents of {}{}", folder,
                 claim.previous_command.empty() ? "" : " (outputs of biax " + claim.previous_command + ")");
  marked_ = claim.previous_command != command;
  biax::mark_output_folder(folder, command);
  lock_ = std::make_unique<biax::OutputFolderLock>(folder);
  // The earlier run's outputs go before this one writes anything (a run stopped part-way would
  // otherwise leave its configuration beside the old results).
  if (fresh_ && claim.previous_command == command) biax::remove_outputs(folder);
  for (const auto& e : std::filesystem::directory_iterator(folder, ec)) before_.push_back(e.path().filename().string());
}

OutputFolder::~OutputFolder() {
  if (!fresh_ || committed_) return;
  // The command failed (an exception is unwinding through it): nothing half-written stays.
  try {
    std::error_code ec;
    const bool kept = !keep_when_.empty() && std::filesystem::exists(std::filesystem::path(folder_) / keep_when_, ec);  // e.g. checkpoint/protocol.json
    std::vector<std::string> keep = before_;  // what was there before the command: not its to remove
    if (kept) keep.insert(keep.end(), keep_.begin(), keep_.end());
    biax::remove_outputs(folder_, keep);
    lock_.reset();
    if (marked_ && !kept) {
      std::filesystem::remove(std::filesystem::path(folder_) / biax::kOutputMarker, ec);
      std::filesystem::remove(std::filesystem::path(folder_) / biax::kOutputLock, ec);
      // Only if empty: a user's file in it stays, and the folder with it.
      if (created_) std::filesystem::remove(folder_, ec);
    }
  } catch (...) {
    // Never throw from here: the command's own error is the one to report.
  }
}

namespace {
int g_exit_status = 0;
}  // namespace

void set_exit_status(int status) { g_exit_status = status; }
int exit_status() { return g_exit_status; }

std::unique_ptr<OutputFolder> take_output_folder(const std::string& folder, const std::string& command, bool force,
                                                 Outputs outputs) {
  return std::make_unique<OutputFolder>(folder, command, force, outputs == Outputs::replace);
}

void keep_freed_memory() {
  // Each 2048 x 2048 frame (12 MB decoded, plus its work images) was otherwise mapped,
  // page-faulted in and unmapped again, frame after frame; on a virtual machine the faults and the
  // TLB shootdowns of the other core cost more than a sixth of a tracking run (perf). One arena:
  // the workers' few large buffers are reused whichever thread frees them.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // the largest glibc accepts; larger blocks are mmapped
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_ARENA_MAX, 1);
}

}  // namespace biax::cli

int main(int argc, char** argv) {
  biax::set_command_line(argc, argv);
  CLI::App app{
      "biax — biaxial shear tests on rod assemblies: track rod ends in photo sequences, run a 2D "
      "polygon DEM of the test, calibrate and validate it.\nRun 'biax <command> --help' for a "
      "command's options."};
  app.set_version_flag("--version", "biax " + biax::biax_version() + " (git " BIAX_GIT_COMMIT ")");
  app.require_subcommand(1);
  // Command-line errors in one line, like every other error of biax (CLI11 adds a second one).
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("biax: ") + e.what() + " (see biax COMMAND --help)\n";
  });
  bool verbose = false, quiet = false;
  int threads = 0;
  app.add_flag("-v,--verbose", verbose, "Log debug detail");
  app.add_flag("-q,--quiet", quiet, "Log warnings and errors only");
  app.add_option("-j,--threads", threads, "OpenMP threads (default: all cores)")->check(biax::cli::non_negative_number());
  app.parse_complete_callback([&] {
    // Log lines go to stderr, so a table written to stdout (`--out /dev/stdout`, `--out -`) stays
    // clean; spdlog's default logger writes to stdout.
    spdlog::set_default_logger(spdlog::stderr_color_mt("biax"));
    spdlog::set_pattern("%^[%l]%$ %v");
    spdlog::set_level(verbose ? spdlog::level::debug : quiet ? spdlog::level::warn : spdlog::level::info);
    if (threads > 0) omp_set_num_threads(threads);
  });

  auto& commands = biax::cli::registered_commands();
  std::stable_sort(commands.begin(), commands.end(),
                   [](const auto& a, const auto& b) { return a.order < b.order; });
  for (auto& command : commands) command.setup(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const biax::Error& e) {
    std::fprintf(stderr, "biax: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "biax: internal error: %s\n", e.what());
    return 3;
  }
  return biax::cli::exit_status();
}
