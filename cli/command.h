#pragma once
// Each subcommand lives in its own cli/<name>_command.cpp and registers itself here with a
// static CommandRegistration, so adding a subcommand never touches main.cpp. A command only
// parses, calls a module's functions and prints; errors are thrown as biax::Error and reported
// once by main().
#include <functional>
#include <vector>

#include <CLI/CLI.hpp>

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

// Process-wide malloc policy for the image commands (track, detect): freed memory stays in the
// process for the next frame instead of going back to the kernel. Measured: a tracking run of
// sample_frames 10-16 % faster. Not for every command: the same policy made `biax demo` (mostly
// DEM runs and their outputs) 8-10 % slower, for reasons not pinned down.
void keep_freed_memory();

}  // namespace biax::cli
