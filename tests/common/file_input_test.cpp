// Issue 28, item 3: a folder given where a file is expected. On Linux a folder opens as a stream
// whose "size" is a huge number, and every command that read it ended in std::bad_alloc; the
// shared reader (atomic_file.h read_file) now says so in one line, and no output folder is made.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include "../cli_run.h"
#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "../temp_dir.h"

namespace biax {
namespace {

namespace fs = std::filesystem;

TEST(ReadFile, AFolderIsRefusedNamingIt) {
  const fs::path dir = biax::testing::temp_path("read_dir");
  fs::create_directories(dir);
  try {
    (void)read_file(dir);
    ADD_FAILURE() << "a folder was read as a file";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), dir.string() + ": is a directory, expected a file");
  }
  fs::remove_all(dir);
}

TEST(ReadFile, EveryCommandRefusesAFolderForAFile) {
  const fs::path dir = biax::testing::temp_path("cli_dir");
  fs::create_directories(dir / "folder");
  const std::string folder = (dir / "folder").string(), frames = std::string(BIAX_SOURCE_DIR) + "/sample_frames/disks";
  const std::vector<std::string> commands = {
      "simulate " + folder + " --out " + (dir / "o1").string(),
      "track --config " + folder + " " + frames + " --out " + (dir / "o2").string(),
      "track --loads " + folder + " " + frames + " --out " + (dir / "o3").string(),
      "study " + folder + " --out " + (dir / "o4").string(),
      "render --config " + folder + " --out " + (dir / "o5").string(),
      "evaluate " + folder + " " + frames + "/groundtruth.csv",
  };
  for (const auto& c : commands) {
    SCOPED_TRACE(c);
    biax::testing::expect_one_line_error(biax::testing::run_biax(c, dir), folder + ": is a directory, expected a file");
  }
  for (const char* o : {"o1", "o2", "o3", "o4", "o5"}) EXPECT_FALSE(fs::exists(dir / o)) << o;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace biax
