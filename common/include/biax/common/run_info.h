#pragma once
// What is written next to every output so a result can be reproduced: biax version, the
// time, the machine's thread count, the command line.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace biax {

std::string biax_version();
// {"biax_version", "created_utc", "hardware_threads", "command_line"}.
nlohmann::json run_metadata();
// Recorded once by the CLI so every module's outputs can carry it.
void set_command_line(int argc, const char* const* argv);
const std::vector<std::string>& command_line();

}  // namespace biax
