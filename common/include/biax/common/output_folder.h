#pragma once
// Output folders are marked with the command that made them, so that no command mixes its files
// with another command's (a `biax track --out` into a simulate run once left track's summary.json
// beside simulate's history.csv) and nothing biax did not write is ever deleted.
//
// The marker is `.biax-output.json` in the folder: {"command": "track", "biax_version": ...,
// "created_utc": ...}. claim_output_folder decides, before a command writes anything:
//   - a new or empty folder: taken;
//   - marked by the same command: taken (the command replaces its own outputs as it writes them;
//     simulate --resume, calibrate and study continue what is there);
//   - marked by another command (or an unreadable marker): refused with one line naming both
//     commands, unless `force`: then the folder's contents are removed first;
//   - not marked, but holding a file that biax writes (summary.json, history.csv, ... of a biax
//     from before the markers): refused, unless `force` and every entry is a name biax writes;
//   - not marked, holding only other files: taken; those files are left alone.
// mark_output_folder then creates the folder and writes the marker (atomically).
#include <filesystem>
#include <string>
#include <vector>

namespace biax {

inline constexpr const char* kOutputMarker = ".biax-output.json";
inline constexpr const char* kOutputLock = ".biax-output.lock";

struct OutputFolderClaim {
  bool existed = false;          // the folder existed (and was not empty) before the command
  bool replaced = false;         // force removed another command's outputs
  std::string previous_command;  // the command that marked it, "" when not marked
};

// `command` is the subcommand's name ("track", "simulate", ...). `option` names the option in
// messages ("--out"). Throws biax::Error (one line) when the folder is refused.
OutputFolderClaim claim_output_folder(const std::filesystem::path& folder, const std::string& command,
                                      bool force, const std::string& option = "--out");

// Creates the folder (and its parents) and writes the marker for `command`.
void mark_output_folder(const std::filesystem::path& folder, const std::string& command);

// The command recorded in the folder's marker; "" when the folder has none. Throws biax::Error
// naming the marker when it exists but cannot be read.
std::string output_folder_command(const std::filesystem::path& folder);

// An exclusive lock on an output folder for as long as the object lives: flock on
// <folder>/.biax-output.lock, which the kernel releases when the process ends however it ends,
// so no stale lock is ever left. A second biax writing the same folder at once (two simulate runs
// into one --out) is refused with one line instead of mixing its files with the first's. The
// folder must exist (mark_output_folder creates it).
class OutputFolderLock {
 public:
  explicit OutputFolderLock(const std::filesystem::path& folder);
  ~OutputFolderLock();
  OutputFolderLock(const OutputFolderLock&) = delete;
  OutputFolderLock& operator=(const OutputFolderLock&) = delete;

 private:
  int fd_ = -1;
};

// Removes every entry of `folder` that biax writes, but the marker and the lock: a fresh run
// replacing its command's earlier outputs, so that nothing of the old run stays beside the new
// configuration (a run stopped early would otherwise leave its config.toml beside the old
// history.csv). `keep` names entries to leave (a checkpoint a failed run can resume from).
void remove_outputs(const std::filesystem::path& folder, const std::vector<std::string>& keep = {});

}  // namespace biax
