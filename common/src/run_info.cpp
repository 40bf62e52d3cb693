#include "biax/common/run_info.h"

#include <chrono>
#include <ctime>
#include <thread>

namespace biax {
namespace {
std::vector<std::string>& stored_command_line() {
  static std::vector<std::string> args;
  return args;
}
}  // namespace

std::string biax_version() { return BIAX_VERSION; }

void set_command_line(int argc, const char* const* argv) {
  stored_command_line().assign(argv, argv + argc);
}

const std::vector<std::string>& command_line() { return stored_command_line(); }

nlohmann::json run_metadata() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return {{"biax_version", biax_version()},
          {"created_utc", stamp},
          {"hardware_threads", std::thread::hardware_concurrency()},
          {"command_line", command_line()}};
}

}  // namespace biax
