#pragma once
// Checkpoints: the whole world in a binary file (magic "BIAXDEM1", format version, sizes, every
// array including the neighbour list and the contact history, and an FNV-1a 64 checksum), written
// atomically. A world loaded from it continues bit-identically to one that never stopped.
#include <cstdint>
#include <filesystem>
#include <string_view>

#include "biax/dem/integrator.h"
#include "biax/dem/world.h"

namespace biax::dem {

inline constexpr int kCheckpointVersion = 7;  // 2: orientation instead of world normals; 3: pair lists per particle split by side; 4: no world outlines; 5: mean flow; 6: periodic cell; 7: wall mirror and surface flow

// The 64-bit FNV-1a-style checksum the world file ends with (its own offset basis; changing it
// would orphan every checkpoint written so far), for other checkpoint files to use the same.
std::uint64_t checkpoint_checksum(std::string_view data);

void save_checkpoint(const World& world, const std::filesystem::path& path);
// Throws biax::Error naming the file for a missing file, wrong magic/version, truncation or a
// checksum mismatch.
World load_checkpoint(const std::filesystem::path& path);

// Steps `steps` steps, saving a checkpoint to `path` every `interval` steps (and at the end) only
// while the run is stable: a run that goes unstable stops with the diagnostic and leaves the last
// good checkpoint in place.
StepSummary step_with_checkpoints(World& world, long long steps, const std::filesystem::path& path,
                                  long long interval);

}  // namespace biax::dem
