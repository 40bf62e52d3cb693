// biax: one executable, one subcommand per pipeline stage (see cli/*_command.cpp).
#include <malloc.h>
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <exception>

#include <spdlog/spdlog.h>

#include "biax/common/error.h"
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
  app.add_option("-j,--threads", threads, "OpenMP threads (default: all cores)")->check(CLI::NonNegativeNumber);
  app.parse_complete_callback([&] {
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
  return 0;
}
