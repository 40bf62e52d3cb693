// Issue 16, mixed folders: an output folder is marked with the command that made it; another
// command refuses it unless forced, and --force never deletes a file biax did not write.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "biax/common/output_folder.h"
#include "../temp_dir.h"

namespace biax {
namespace {

namespace fs = std::filesystem;

class OutputFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = biax::testing::temp_path("output_folder");
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  static void touch(const fs::path& p) { std::ofstream(p) << "x\n"; }
  static std::string refusal(const fs::path& folder, const std::string& command, bool force) {
    try {
      (void)claim_output_folder(folder, command, force);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  fs::path root_;
};

TEST_F(OutputFolder, NewOrEmptyFoldersAreTakenAndMarked) {
  const fs::path fresh = root_ / "a" / "b";
  EXPECT_EQ(refusal(fresh, "track", false), "");
  EXPECT_FALSE(fs::exists(fresh));  // claiming creates nothing: a failed run leaves nothing behind
  mark_output_folder(fresh, "track");
  EXPECT_EQ(output_folder_command(fresh), "track");
  fs::create_directories(root_ / "empty");
  EXPECT_EQ(refusal(root_ / "empty", "simulate", false), "");
}

TEST_F(OutputFolder, TheSameCommandContinuesAnotherIsRefused) {
  const fs::path run = root_ / "run";
  mark_output_folder(run, "simulate");
  touch(run / "history.csv");
  touch(run / "summary.json");
  EXPECT_EQ(refusal(run, "simulate", false), "");
  const std::string m = refusal(run, "track", false);
  EXPECT_NE(m.find("holds the outputs of `biax simulate`, not of `biax track`"), std::string::npos) << m;
  EXPECT_NE(m.find("--force"), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos);
  EXPECT_TRUE(fs::exists(run / "history.csv"));  // refused: nothing touched
  // --force replaces the folder's contents whole: no simulate file is left beside track's.
  const OutputFolderClaim claim = claim_output_folder(run, "track", true);
  EXPECT_TRUE(claim.replaced);
  EXPECT_EQ(claim.previous_command, "simulate");
  EXPECT_TRUE(fs::is_directory(run));
  EXPECT_TRUE(fs::is_empty(run));
}

TEST_F(OutputFolder, UnmarkedFoldersKeepTheUsersFiles) {
  // Only other files: taken, and they are left alone.
  const fs::path mine = root_ / "mine";
  fs::create_directories(mine);
  touch(mine / "notes.txt");
  EXPECT_EQ(refusal(mine, "track", false), "");
  // A run of an earlier biax (no marker): refused; forced, replaced when everything is biax's.
  const fs::path old_run = root_ / "old_run";
  fs::create_directories(old_run / "checkpoint");
  touch(old_run / "history.csv");
  touch(old_run / "config.toml");
  const std::string m = refusal(old_run, "track", false);
  EXPECT_NE(m.find("history.csv of an earlier run"), std::string::npos) << m;
  EXPECT_TRUE(claim_output_folder(old_run, "track", true).replaced);
  EXPECT_TRUE(fs::is_empty(old_run));
  // An unmarked run folder with a file biax does not write: --force refuses rather than delete it.
  const fs::path mixed = root_ / "mixed";
  fs::create_directories(mixed);
  touch(mixed / "summary.json");
  touch(mixed / "thesis.tex");
  const std::string forced = refusal(mixed, "track", true);
  EXPECT_NE(forced.find("thesis.tex is not one"), std::string::npos) << forced;
  EXPECT_TRUE(fs::exists(mixed / "thesis.tex"));
  EXPECT_TRUE(fs::exists(mixed / "summary.json"));
}

TEST_F(OutputFolder, AFileOrABrokenMarkerIsNamed) {
  touch(root_ / "file");
  EXPECT_NE(refusal(root_ / "file", "track", false).find("expected a folder"), std::string::npos);
  const fs::path broken = root_ / "broken";
  fs::create_directories(broken);
  std::ofstream(broken / kOutputMarker) << "{not json";
  const std::string m = refusal(broken, "track", false);
  EXPECT_NE(m.find(kOutputMarker), std::string::npos) << m;
  EXPECT_NE(m.find("cannot be read"), std::string::npos) << m;
}

}  // namespace
}  // namespace biax
