// Outputs replace only regular files: a symbolic link is followed, a device
// or a FIFO is written in place, anything else is refused; a regular file is still replaced
// atomically and never left half-written.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include "biax/common/atomic_file.h"
#include "biax/common/error.h"
#include "../temp_dir.h"

namespace fs = std::filesystem;

namespace {

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = biax::testing::temp_path(std::string("atomic_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

TEST_F(AtomicFileTest, ARegularFileIsReplacedAndAnUncommittedOneLeavesNoTrace) {
  const fs::path f = dir_ / "out.csv";
  biax::write_file_atomic(f, "old\n");
  biax::write_file_atomic(f, "new\n");
  EXPECT_EQ(slurp(f), "new\n");
  {
    biax::AtomicFile half(f);
    half.stream() << "half";
  }  // no commit
  EXPECT_EQ(slurp(f), "new\n");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

TEST_F(AtomicFileTest, ASymbolicLinkIsFollowedAndStaysALink) {
  fs::create_directories(dir_ / "data");
  const fs::path target = dir_ / "data" / "table.csv";
  biax::write_file_atomic(target, "old\n");
  const fs::path link = dir_ / "link.csv";
  fs::create_symlink("data/table.csv", link);  // relative, as users make them
  biax::write_file_atomic(link, "new\n");
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(slurp(target), "new\n");
  // A link to a link, and a dangling link: the final target is created.
  const fs::path link2 = dir_ / "link2.csv";
  fs::create_symlink(link, link2);
  biax::write_file_atomic(link2, "newer\n");
  EXPECT_TRUE(fs::is_symlink(link2));
  EXPECT_EQ(slurp(target), "newer\n");
  const fs::path dangling = dir_ / "dangling.csv";
  fs::create_symlink(dir_ / "data" / "fresh.csv", dangling);
  biax::write_file_atomic(dangling, "fresh\n");
  EXPECT_TRUE(fs::is_symlink(dangling));
  EXPECT_EQ(slurp(dir_ / "data" / "fresh.csv"), "fresh\n");
}

TEST_F(AtomicFileTest, AFifoIsWrittenInPlaceAndStaysAFifo) {
  const fs::path fifo = dir_ / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  std::string received;
  std::thread reader([&] { received = slurp(fifo); });
  biax::write_file_atomic(fifo, "through the pipe\n");
  reader.join();
  EXPECT_EQ(received, "through the pipe\n");
  EXPECT_EQ(fs::status(fifo).type(), fs::file_type::fifo);
}

TEST_F(AtomicFileTest, DevicesAreWrittenInPlaceNotReplaced) {
  // /dev/null takes the output and stays a device.
  biax::write_file_atomic("/dev/null", "discarded\n");
  EXPECT_EQ(fs::status("/dev/null").type(), fs::file_type::character);
  // /dev/full refuses it: the write fails, and the device is still there (the defect replaced it
  // with a regular file when run as root).
  if (fs::exists("/dev/full")) {
    EXPECT_THROW(biax::write_file_atomic("/dev/full", std::string(1 << 16, 'x')), biax::Error);
    EXPECT_EQ(fs::status("/dev/full").type(), fs::file_type::character);
  }
}

TEST_F(AtomicFileTest, ADirectoryOrASocketIsRefusedWithTheirName) {
  try {
    biax::write_file_atomic(dir_, "x");
    FAIL() << "expected an error";
  } catch (const biax::Error& e) {
    EXPECT_NE(std::string(e.what()).find("found a directory"), std::string::npos) << e.what();
  }
  const fs::path sock = dir_ / "sock";
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", sock.c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  try {
    biax::write_file_atomic(sock, "x");
    FAIL() << "expected an error";
  } catch (const biax::Error& e) {
    EXPECT_NE(std::string(e.what()).find("socket"), std::string::npos) << e.what();
  }
  EXPECT_EQ(fs::status(sock).type(), fs::file_type::socket);
  ::close(fd);
}

TEST_F(AtomicFileTest, TheCommandsWriteToStdoutAndRefuseToDestroyADevice) {
  // The reproduction of the bug: `biax link ... --out /dev/full` replaced the device.
  {
    std::ofstream f(dir_ / "features.csv");
    f << "frame,x,y\n0,10,10\n0,50,50\n1,11,10\n1,51,50\n";
  }
  const std::string link = std::string(BIAX_BINARY) + " -q link " + (dir_ / "features.csv").string() + " --search-range 8";
  ASSERT_EQ(std::system((link + " --out /dev/stdout > " + (dir_ / "stdout.csv").string() + " 2>/dev/null").c_str()), 0);
  const std::string out = slurp(dir_ / "stdout.csv");
  EXPECT_NE(out.find("frame,x,y,particle"), std::string::npos) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 5) << out;  // header + 4 rows, nothing else
  if (fs::exists("/dev/full")) {
    EXPECT_NE(std::system((link + " --out /dev/full > /dev/null 2>&1").c_str()), 0);
    EXPECT_EQ(fs::status("/dev/full").type(), fs::file_type::character);
  }
}
