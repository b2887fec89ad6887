#include "tissuetrack/recording/file_io.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

namespace tt::recording {
namespace {
namespace fs = std::filesystem;

TEST(FileIo, FullDiskIsReportedByName) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "/dev/full is not available";
  AppendFile f("/dev/full");
  try {
    f.append("1.0 rgb/1.0.png\n");
    FAIL() << "a write to /dev/full must fail";
  } catch (const RecordingError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/full: write failed: No space left on device"), std::string::npos)
        << e.what();
  }
  const int fd = ::open("/dev/full", O_WRONLY);
  ASSERT_GE(fd, 0);
  EXPECT_THROW(write_all(fd, "x", 1, "/dev/full"), RecordingError);
  ::close(fd);
}

TEST(FileIo, AppendsWholeLinesAndWritesFiles) {
  const fs::path dir = fs::temp_directory_path() / ("tt_io_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    AppendFile f(dir / "idx.txt");
    f.append("a\n");
    f.append("b\n");
    f.sync();
    f.close();
    EXPECT_FALSE(f.is_open());
    EXPECT_THROW(f.append("c\n"), RecordingError);
  }
  AppendFile again(dir / "idx.txt");  // appends, never truncates
  again.append("c\n");
  again.close();
  std::stringstream ss;
  ss << std::ifstream(dir / "idx.txt").rdbuf();
  EXPECT_EQ(ss.str(), "a\nb\nc\n");
  write_file(dir / "f.bin", "xyz", 3);
  EXPECT_EQ(fs::file_size(dir / "f.bin"), 3u);
  EXPECT_NO_THROW(sync_filesystem(dir));
  EXPECT_THROW(write_file(dir / "no" / "such" / "f.bin", "x", 1), RecordingError);
  EXPECT_THROW(AppendFile(dir / "no" / "idx.txt"), RecordingError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace tt::recording
