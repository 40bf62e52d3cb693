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

namespace biax {

inline constexpr const char* kOutputMarker = ".biax-output.json";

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

}  // namespace biax
