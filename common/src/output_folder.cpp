#include "biax/common/output_folder.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <string_view>

#include <nlohmann/json.hpp>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/common/run_info.h"

namespace biax {
namespace fs = std::filesystem;
namespace {

// Names biax writes at the top of an output folder (any command). The first group is what makes
// a folder recognisably a biax run: its presence in an unmarked folder refuses the folder.
constexpr std::array<std::string_view, 12> kRunFiles = {
    "summary.json", "history.csv",      "trajectories.csv", "rotation.csv", "groundtruth.csv", "calibration.json",
    "study.json",   "validation.json",  "checkpoint",       "bands.csv",    "roundness.csv",   "features.csv"};
constexpr std::array<std::string_view, 39> kOtherOutputs = {
    "config.toml",      "track_config.toml", "meta.json",       "meta.toml",        "loads.csv",
    "snapshots",        "frames",            "figures",         "overlays",         "runs",
    "runs.csv",         "report.html",       "log.txt",         "logs",             "slurm",
    "store",            "input.toml",        "study.toml",      "study.csv",        "study_run.json",
    "study_array.sbatch", "collect.sbatch",  ".study.lock",     "calibration.toml", "validation.toml",
    "camera.toml",      "camera_truth.toml", "plane.png",       "strain_map.png",   "rotation_map.png",
    "force_chains.png", "shapes.csv",        "particles.pvd",   "contacts.pvd",     "protocol.json",
    "experiments",      "tracks",            "renders",         ".biax-output.lock"};

bool is_run_file(const std::string& name) {
  return std::find(kRunFiles.begin(), kRunFiles.end(), name) != kRunFiles.end();
}
bool is_biax_output(const std::string& name) {
  if (is_run_file(name) || name == kOutputMarker) return true;
  if (std::find(kOtherOutputs.begin(), kOtherOutputs.end(), name) != kOtherOutputs.end()) return true;
  // Rendered frames and checkerboard views (frame_00012.jpg, board_03.png) and temporary files.
  for (std::string_view prefix : {"frame_", "board_"})
    if (name.rfind(prefix, 0) == 0) return true;
  return name.find(".tmp-") != std::string::npos;
}

void remove_contents(const fs::path& folder) {
  for (const auto& entry : fs::directory_iterator(folder)) fs::remove_all(entry.path());
}

}  // namespace

std::string output_folder_command(const fs::path& folder) {
  const fs::path marker = folder / kOutputMarker;
  std::error_code ec;
  if (!fs::exists(marker, ec)) return "";
  try {
    const nlohmann::json j = nlohmann::json::parse(read_file(marker));
    const std::string command = j.at("command").get<std::string>();
    if (command.empty()) throw Error("empty");
    return command;
  } catch (const std::exception&) {
    throw Error(marker.string() + ": expected the JSON marker biax writes ({\"command\": ...}); it cannot be read "
                "(remove it if the folder is yours)");
  }
}

OutputFolderClaim claim_output_folder(const fs::path& folder, const std::string& command, bool force,
                                      const std::string& option) {
  OutputFolderClaim claim;
  std::error_code ec;
  if (!fs::exists(folder, ec)) return claim;
  if (!fs::is_directory(folder, ec))
    throw Error(folder.string() + ": " + option + ": expected a folder (or a new name), it is a file");
  if (fs::is_empty(folder, ec)) return claim;
  claim.existed = true;
  const std::string where = folder.string() + ": " + option + ": ";
  std::string previous;
  try {
    previous = output_folder_command(folder);
  } catch (const Error&) {
    if (!force) throw;
    previous = "?";
  }
  claim.previous_command = previous == "?" ? "" : previous;
  if (previous == command) return claim;
  if (!previous.empty()) {
    if (!force)
      throw Error(where + "holds the outputs of `biax " + previous + "`, not of `biax " + command +
                  "`; choose another folder, or add --force to replace its contents");
    remove_contents(folder);
    claim.replaced = true;
    return claim;
  }
  // Not marked: a user's folder, or a run of a biax from before the markers.
  std::string run_file, foreign;
  for (const auto& entry : fs::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    if (run_file.empty() && is_run_file(name)) run_file = name;
    if (foreign.empty() && !is_biax_output(name)) foreign = name;
  }
  if (run_file.empty()) return claim;  // only other files: they are left alone
  if (!force)
    throw Error(where + "holds " + run_file + " of an earlier run with no " + kOutputMarker +
                " marker saying which command wrote it; choose another folder, or add --force to replace its contents");
  if (!foreign.empty())
    throw Error(where + "--force replaces only biax's outputs, and " + foreign +
                " is not one; move it away or choose another folder");
  remove_contents(folder);
  claim.replaced = true;
  return claim;
}

OutputFolderLock::OutputFolderLock(const fs::path& folder) {
  const fs::path path = folder / kOutputLock;
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(path.string() + ": cannot create the output folder's lock (" + std::strerror(errno) + ")");
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd_);
    fd_ = -1;
    throw Error(folder.string() + ": another biax is writing this folder now; expected one command at a time in a folder "
                "(wait for it, or choose another folder)");
  }
}

OutputFolderLock::~OutputFolderLock() {
  if (fd_ >= 0) ::close(fd_);
}

void remove_outputs(const fs::path& folder, const std::vector<std::string>& keep) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return;
  for (const auto& entry : fs::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    if (name == kOutputMarker || name == kOutputLock || !is_biax_output(name)) continue;
    if (std::find(keep.begin(), keep.end(), name) != keep.end()) continue;
    fs::remove_all(entry.path(), ec);
  }
}

void mark_output_folder(const fs::path& folder, const std::string& command) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw Error(folder.string() + ": cannot create the output folder (" + ec.message() + ")");
  const fs::path marker = folder / kOutputMarker;
  if (fs::exists(marker, ec) && output_folder_command(folder) == command) return;  // keep its creation time
  nlohmann::json j = run_metadata();
  j["command"] = command;
  write_file_atomic(marker, j.dump(2) + "\n");
}

}  // namespace biax
