#pragma once
// Each subcommand lives in its own cli/<name>_command.cpp and registers itself here with a
// static CommandRegistration, so adding a subcommand never touches main.cpp. A command only
// parses, calls a module's functions and prints; errors are thrown as biax::Error and reported
// once by main().
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "biax/common/choice.h"
#include "biax/common/config.h"
#include "biax/common/output_folder.h"

namespace biax::cli {

using CommandSetup = std::function<void(CLI::App& app)>;

struct CommandRegistration {
  // `order` sorts the subcommands in --help (pipeline order: render, track, ..., demo).
  CommandRegistration(int order, CommandSetup setup);
};

struct RegisteredCommand {
  int order;
  CommandSetup setup;
};
std::vector<RegisteredCommand>& registered_commands();

// Number checks for options: CLI::NonNegativeNumber and CLI::PositiveNumber print their upper
// bound, DBL_MAX, as a 309-digit number ("-j -1": "not in range 0.000000 to 17976...").
CLI::Validator non_negative_number();
CLI::Validator positive_number();

// An option that takes one of an enum's names (--scenario disk|hexagon, --backend local|slurm):
// the names are the enum's table (common/choice.h), so the check, --help's default and the
// command's switch read one list.
template <class E>
CLI::Option* add_choice_option(CLI::App* sub, const std::string& flag, biax::Choice<E>* choice, const std::string& help) {
  return sub->add_option(flag, *choice->text(), help)->check(CLI::IsMember(biax::Choice<E>::names()))->capture_default_str();
}

// --config FILE (or the command's CONFIG argument), --set KEY=VALUE (repeatable) and
// --print-config, handled alike by every command that has a configuration: the file is read,
// then each override, then the schema validated; --print-config then prints the configuration in
// force (defaults, the file and --set applied) with each key's unit and meaning, and the command
// exits. --print-schema prints the schema
// itself as JSON instead (every key's type, default, range, choices, unit and meaning): what the
// documentation's configuration reference is generated from (docs/_ext/biax_config.py).
struct ConfigArgs {
  std::string path;
  std::vector<std::string> overrides;
  bool print = false;
  bool schema = false;  // --print-schema (sets `print` too)
};
// `positional`: the file is the command's first argument (biax simulate CONFIG), not --config.
void add_config_options(CLI::App* sub, ConfigArgs* args, const std::string& set_example, bool positional = false);
// Loads `args` into `schema`; returns the source named in messages (the file, or "configuration").
std::string load_config(const ConfigArgs& args, biax::ConfigSchema& schema);
// With --print-config: prints `schema` under a header naming `command`, and returns true; with
// --print-schema, the schema as JSON.
bool print_config_if_asked(const ConfigArgs& args, const biax::ConfigSchema& schema, const std::string& command);

// Output folders (biax/common/output_folder.h): every command that writes a folder marks it with
// its name and refuses a folder marked by another command unless --force.
void add_force_flag(CLI::App* sub, bool* force);
// A command's output folder for as long as the command runs: claimed (refused as
// output_folder.h says), marked (created) and locked against a second biax writing it. With
// `fresh` the command replaces its outputs: its own earlier ones are removed first, and what it
// wrote is removed again if it fails before commit() (the folder too, if it made it): only what
// it wrote, so a study's log.txt and input.toml beside a failed run stay; but for
// the entries keep_on_failure() names when the one it says is there (a checkpoint a failed run
// resumes from, and the configuration that goes with it). Without `fresh`
// (calibrate, study, demo: they continue what is there) nothing is removed.
class OutputFolder {
 public:
  OutputFolder(const std::string& folder, const std::string& command, bool force, bool fresh);
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  void keep_on_failure(std::vector<std::string> names, std::string when_present) {
    keep_ = std::move(names);
    keep_when_ = std::move(when_present);
  }
  void commit() { committed_ = true; }

 private:
  std::string folder_;
  bool fresh_ = false, created_ = false, marked_ = false, committed_ = false;  // marked_: by this command
  std::vector<std::string> keep_;
  std::string keep_when_;
  std::vector<std::string> before_;  // the folder's entries once taken: a failure removes only the others
  std::unique_ptr<biax::OutputFolderLock> lock_;
};
enum class Outputs { replace, continue_existing };
[[nodiscard]] std::unique_ptr<OutputFolder> take_output_folder(const std::string& folder, const std::string& command, bool force,
                                                               Outputs outputs = Outputs::replace);

// The exit status of a command whose result is not an error but must not pass for success: a
// study that ends with cells failed or not run exits kExitIncomplete, so that a script sees it.
// main() returns it; errors still exit 1 (internal errors 3).
inline constexpr int kExitIncomplete = 2;
void set_exit_status(int status);
int exit_status();

// Process-wide malloc policy for the image commands (track, detect): freed memory stays in the
// process for the next frame instead of going back to the kernel, which would fault it in again
// page by page. Not for every command: the DEM-heavy ones ran slower with it (bench/README.md,
// "Output writing and memory").
void keep_freed_memory();

}  // namespace biax::cli
